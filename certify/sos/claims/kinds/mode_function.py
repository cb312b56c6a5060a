"""The two claims about one mode's function ``V_m``, a Lyapunov function's pair.

``positivity``: ``V_m(x) >= eps |x|^2`` on the mode's sets
(``base = V_m - eps |x|^2``).

``decrease``: ``d/dt V_m <= -rate V_m - eps |x|^2`` along the mode's flow ``F_m``
(``base = -grad V_m . F_m - rate V_m - eps |x|^2``).

They share everything but their polynomial: the claim is a sentence about ``V_m``
(:attr:`ModeFunctionKind.text`), made on the mode's sets, and a constant ``V_m`` makes
it vacuous in that mode.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from ...hybrid.system import PolySystem
from ...poly.affine import Affine, lie
from .base import FunctionOf, Kind, register, squared_norm

if TYPE_CHECKING:
    from .base import Condition


class ModeFunctionKind(Kind):
    """A claim about one mode's function ``V_m``, stated by its :attr:`text`; it says
    nothing when ``V_m`` is constant in that mode."""

    #: the claim in words, with the fields ``{f}`` (the function), ``{m}`` (the mode),
    #: ``{eps}``, ``{rate}`` of the condition and ``{on}``, the set phrase
    text: ClassVar[str] = ""

    def claim(self, cond: Condition, on: str) -> str:
        return self.text.format(f=cond.function, m=cond.mode, eps=cond.eps, rate=cond.rate,
                                on=on)

    def constant_modes(self, cond: Condition, system: PolySystem) -> list[str]:
        return [cond.mode]


@register
class Positivity(ModeFunctionKind):
    """The function is positive definite on the mode's sets."""

    name = "positivity"
    fields = frozenset({"eps"})
    reads_flow = False
    text = "{f}_{m}(x) >= {eps} |x|^2 {on}"

    def base(self, cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
        return fn(cond.function, cond.mode) - squared_norm(system.nx).scale(cond.eps)


@register
class Decrease(ModeFunctionKind):
    """The function decreases at a rate along the mode's flow, on the mode's sets."""

    name = "decrease"
    fields = frozenset({"rate", "eps"})
    text = "d/dt {f}_{m} <= -{rate} {f}_{m} - {eps} |x|^2 {on}"

    def base(self, cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
        v = fn(cond.function, cond.mode)
        flow = system.mode(cond.mode).flow
        return -lie(v, flow) - v.scale(cond.rate) - squared_norm(system.nx).scale(cond.eps)
