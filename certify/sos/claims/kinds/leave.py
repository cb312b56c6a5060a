"""``leave``: ``d/dt W <= -eps`` on ``D_m cap B`` for an exit function ``W`` and a ball
``B`` (``base = -grad W . F_m - eps``): no trajectory stays in ``D_m cap B`` longer than
``(max_B W - min_B W) / eps``.  Refuted by an equilibrium in the set (it never leaves)."""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING, Sequence

from ...hybrid.system import PolySystem
from ...poly.affine import Affine, lie
from ...poly.polynomial import Poly
from .base import BadRecord, Factor, FunctionOf, Kind, mode_sets, register

if TYPE_CHECKING:
    import numpy as np

    from .base import Condition


@register
class Leave(Kind):
    """Every trajectory leaves the mode's part of a ball in finite time."""

    name = "leave"
    fields = frozenset({"eps", "ball"})
    own_function = True
    falsify_first = False  # its refutation (an equilibrium) is searched last

    def validate(self, cond: Condition) -> None:
        if cond.eps <= 0:
            raise ValueError(f"a leave condition needs eps > 0, got {cond.eps}")
        if cond.ball is None:
            # Wdot <= -eps proves finite time only while W is bounded below: on a ball
            raise ValueError("a leave condition needs ball= (a bounded set B)")

    def claim(self, cond: Condition, on: str) -> str:
        where = f"D[{cond.mode}]" + (" cap C" if cond.valid else "") + " cap B"
        return (f"d/dt {cond.function} <= -{cond.eps} on {where}: every trajectory leaves "
                f"{where} in finite time (the mode ends, or a constraint or B is left)")

    def column(self, cond: Condition) -> str:
        return "mode left"

    def base(self, cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
        w = fn(cond.function, cond.mode)
        return -lie(w, system.mode(cond.mode).flow) - Poly.const(system.nx, cond.eps)

    def extra_factors(self, cond: Condition, system: PolySystem, fn: FunctionOf | None
                      ) -> list[Factor]:
        if cond.ball is None:
            return []
        if len(cond.ball.center) != system.nx:
            raise ValueError(f"ball has {len(cond.ball.center)} coordinates, expected "
                             f"{system.nx}")
        return [Factor("ball", "sos", cond.ball.poly())]

    def refute(self, cond: Condition, system: PolySystem, base: Affine, fn: FunctionOf,
               box: np.ndarray | None, polish: int) -> dict[str, object] | None:
        """An exact equilibrium of ``F_m`` in the mode's sets and the ball."""
        from ...search.falsify import find_equilibrium

        sets = [f.times for f in mode_sets(cond, system)]
        sets += [cond.ball.poly()] if cond.ball is not None else []
        pt = find_equilibrium(system.mode(cond.mode).flow, sets, box)
        if pt is None:
            return None
        return {"kind": "equilibrium", "point": [str(v) for v in pt]}

    def check_refutation(self, cond: Condition, cex: dict[str, object],
                         pt: Sequence[Fraction], system: PolySystem, fn: FunctionOf) -> None:
        if cex.get("kind") != "equilibrium":
            raise BadRecord("a leave condition is refuted by an equilibrium")
        if "value" in cex:
            raise BadRecord("counterexample.value: an equilibrium carries no value (the flow "
                            "is zero there)")
        if cond.ball is not None and cond.ball.poly().evaluate(pt) < 0:
            raise BadRecord("equilibrium outside the ball B")
        for i, f in enumerate(system.mode(cond.mode).flow):
            if f.evaluate(pt) != 0:
                raise BadRecord(f"not an equilibrium: component {i} of the flow is "
                                f"{f.evaluate(pt)}")
