"""``bound``: a mode constraint ``c(x) >= 0`` on ``D_m cap {V_m <= level}`` (``base = c``;
the sublevel set ``level - V_m >= 0`` has an SOS multiplier; ``V_m`` must be given)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ...hybrid.system import PolySystem
from ...poly.affine import Affine
from ...poly.polynomial import Poly, to_fraction
from .base import Factor, FunctionOf, Kind, register

if TYPE_CHECKING:
    from .base import Condition


def bound_constraint(cond: Condition, system: PolySystem) -> Poly:
    """The mode's constraint that a bound condition names, which must equal the one it holds.

    The polynomial travels with the condition (so a claim reads on its own), but only the
    system's definition counts: a condition naming ``stroke_upper_l1`` while holding another
    polynomial (say ``1``) is rejected, not proven.
    """
    mode = system.mode(cond.mode)
    if cond.constraint_name not in mode.constraint_names:
        known = ", ".join(mode.constraint_names) or "none"
        raise ValueError(f"mode {cond.mode!r} has no constraint {cond.constraint_name!r} "
                         f"(it has: {known})")
    defined = mode.constraints[mode.constraint_names.index(cond.constraint_name)]
    if cond.constraint != defined:
        raise ValueError(f"the polynomial of bound {cond.constraint_name!r} differs from the "
                         f"constraint of that name in mode {cond.mode!r}")
    return defined


@register
class Bound(Kind):
    """A physical-validity constraint holds on a certified sublevel set."""

    name = "bound"
    fields = frozenset({"level", "constraint", "constraint_name"})
    reads_flow = False

    def validate(self, cond: Condition) -> None:
        if cond.constraint is None or cond.level is None:
            raise ValueError("a bound condition needs constraint= and level=")
        object.__setattr__(cond, "level", to_fraction(cond.level))

    def id(self, cond: Condition) -> str:
        return f"{super().id(cond)}:{cond.constraint_name}"

    def claim(self, cond: Condition, on: str) -> str:
        cap = " cap C" if cond.valid else ""
        f, m = cond.function, cond.mode
        return f"{cond.constraint_name} >= 0 on D[{m}]{cap} cap {{{f}_{m} <= {cond.level}}}"

    def column(self, cond: Condition) -> str:
        return "bounds"

    def merge(self, cond: Condition, previous: str | None, status: str) -> str:
        """All the bounds of a mode in one cell, ``name:status`` each."""
        return (f"{previous} " if previous else "") + f"{cond.constraint_name}:{status}"

    def base(self, cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
        return Affine.from_poly(bound_constraint(cond, system))

    def own_constraint(self, cond: Condition) -> str:
        return cond.constraint_name

    def extra_factors(self, cond: Condition, system: PolySystem, fn: FunctionOf | None
                      ) -> list[Factor]:
        if fn is None:
            raise ValueError("bound factors need the Lyapunov function")
        assert cond.level is not None  # validate() required it
        v = fn(cond.function, cond.mode)
        if v.variables():
            raise ValueError("a bound condition needs a given (not searched) function")
        return [Factor("level", "sos", Poly.const(system.nx, cond.level) - v.evaluate({}))]

    def check_references(self, cond: Condition, system: PolySystem) -> None:
        system.mode(cond.mode)
        bound_constraint(cond, system)
