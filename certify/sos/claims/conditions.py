"""The conditions of a multiple-Lyapunov-function certificate on a hybrid system.

Each condition is one polynomial identity ``base(x) - sum_k m_k(x) t_k(x) = s(x)``
with ``s`` and the ``m_k`` of sign-definite kind (SOS in the program's cone, or free
for equality constraints) and the ``t_k`` the set descriptions (S-procedure, Putinar
form).  ``base`` and the ``t_k`` follow from the condition and the system alone; the
certificate supplies the multipliers and ``s``'s Gram matrix; so the *same* two
functions below define a condition for the builder and for the exact verifier.

=========== ================================================== =========================
kind        base(x)                                            t_k(x)
=========== ================================================== =========================
positivity  ``V_m - eps |x|^2``                                ``h_j`` of ``D_m``
decrease    ``-grad V_m . F_m - rate V_m - eps |x|^2``          ``h_j`` of ``D_m``
jump        ``V_s(x) - V_t(r(x))``                             ``h_j`` of ``D_s``; ``g``
leave       ``-grad W . F_m - eps``                            ``h_j``; ball ``B``
bound       ``c(x)``                                           ``h_j``; ``level - V_m``
=========== ================================================== =========================

Each kind is a small registered class in :mod:`.kinds` (its claim, ``base``, slots,
refutation), next to the condition's data (:class:`Condition`, :class:`Ball`, in
:mod:`.kinds.base`, re-exported here); this module holds the two functions.

What an identity proves (for ``x`` where every ``t_k >= 0``, and ``g = 0``):
``base >= 0``.  So *decrease* gives ``Vdot <= -rate V - eps |x|^2`` on the domain;
*jump* gives ``V_t(r(x)) <= V_s(x)`` on the guard set; *leave* gives ``Wdot <= -eps``
on ``D_m cap B``, so no trajectory stays in ``D_m cap B`` longer than
``(max_B W - min_B W) / eps``; *bound* gives ``c >= 0`` on ``D_m cap {V_m <= level}``.
"""

from __future__ import annotations

from ..hybrid.system import PolySystem
from ..poly.affine import Affine
from .kinds import (
    KINDS,
    Ball,
    Condition,
    Factor,
    FunctionOf,
    bound_constraint,
    mode_sets,
    squared_norm,
)


def base_expression(cond: Condition, system: PolySystem, fn: FunctionOf) -> Affine:
    """The polynomial that the condition claims is ``>= 0`` (its kind's ``base``)."""
    return cond.rule.base(cond, system, fn)


def factors(cond: Condition, system: PolySystem, fn: FunctionOf | None = None
            ) -> list[Factor]:
    """The multiplier slots of a condition, in a fixed order: the mode's sets, then its
    kind's own (guard, ball, sublevel set)."""
    return mode_sets(cond, system) + cond.rule.extra_factors(cond, system, fn)


__all__ = ["Ball", "Condition", "Factor", "FunctionOf", "KINDS", "base_expression",
           "bound_constraint", "factors", "squared_norm"]
