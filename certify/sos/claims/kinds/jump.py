"""``jump``: ``V_t(r(x)) <= V_s(x)`` on the guard set ``g(x) = 0`` of a guard from mode
``s`` to mode ``t`` with reset ``r`` (``base = V_s - V_t o r``; ``g`` has a free
multiplier)."""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING, Sequence

from ...hybrid.system import PolySystem
from ...poly.affine import Affine, compose
from .base import BadRecord, Factor, FunctionOf, Kind, register

if TYPE_CHECKING:
    from .base import Condition


@register
class Jump(Kind):
    """The function does not increase across a guard's reset.

    Refuted by a rational point *on* the guard surface where ``base < 0``: the common
    search of :meth:`Kind.refute`, with the free ``guard`` slot as the surface.

    The claim is on the whole guard set ``{g = 0}`` within the source mode's domain and
    constraints, not only where the guard can fire (``dg/dt < 0`` along the flow): a
    counterexample may be a state on the surface that the flow never crosses there (the
    "soft ball" case, refuted at an upward speed).  Such a refutation is exact for
    the claim as stated; it is not an event that increases ``V``.
    """

    name = "jump"
    fields = frozenset({"guard"})
    reads_flow = False

    def validate(self, cond: Condition) -> None:
        if not cond.guard:
            raise ValueError("a jump condition needs guard=")

    def where(self, cond: Condition) -> str:
        return cond.guard

    def claim(self, cond: Condition, on: str) -> str:
        f, cap = cond.function, " cap C" if cond.valid else ""
        return f"{f}(reset(x)) <= {f}(x) on the guard set of {cond.guard}{cap}"

    def column(self, cond: Condition) -> str:
        return f"jump {cond.function}"

    def merge(self, cond: Condition, previous: str | None, status: str) -> str:
        """All the guards of a mode in one cell: certified only if every one is."""
        return (previous or "certified") if status == "certified" else status

    def base(self, cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
        g = system.guard(cond.guard)
        v_t = fn(cond.function, g.target)
        after = v_t if g.reset is None else compose(v_t, g.reset)
        return fn(cond.function, g.source) - after

    def set_mode(self, cond: Condition, system: PolySystem) -> str:
        return system.guard(cond.guard).source

    def data_modes(self, cond: Condition, system: PolySystem) -> list[str]:
        g = system.guard(cond.guard)
        return list(dict.fromkeys([g.source, g.target]))

    def extra_factors(self, cond: Condition, system: PolySystem, fn: FunctionOf | None
                      ) -> list[Factor]:
        return [Factor("guard", "free", system.guard(cond.guard).function)]

    def constant_modes(self, cond: Condition, system: PolySystem) -> list[str]:
        g = system.guard(cond.guard)
        return [g.source, g.target]

    def check_references(self, cond: Condition, system: PolySystem) -> None:
        g = system.guard(cond.guard)
        if g.source != cond.mode:
            raise BadRecord(f"guard {cond.guard!r} leaves mode {g.source!r}, not {cond.mode!r}")

    def check_refutation(self, cond: Condition, cex: dict[str, object],
                         pt: Sequence[Fraction], system: PolySystem, fn: FunctionOf) -> None:
        """The point is on the guard surface exactly, then the quantity is negative there
        (the mode's sets are checked by the caller)."""
        value = system.guard(cond.guard).function.evaluate(pt)
        if value != 0:
            raise BadRecord(f"counterexample is not on the guard set of {cond.guard} "
                            f"(g = {value})")
        super().check_refutation(cond, cex, pt, system, fn)
