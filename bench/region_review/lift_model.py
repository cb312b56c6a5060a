"""Hostile models for the variational lift of the region proof
(:mod:`certify.region.variational`): a loop whose every event changes the flow.

States (s, y, w); ``s`` is a phase (``s' > 0`` in every mode, but depending on ``y``
and ``w``, so every crossing time moves with the state).  The cycle, from the Poincare
section ``s = 0.2`` rising, counted in mode A only:

- A: a parameterised law ``u = -k1 y - k2 w^2`` drives ``y``; guard ``near`` at
  ``s = 0.2 + delta + e y`` (identity, A -> A2; with a small ``delta`` it fires just
  after the section in the same mode, and the section fires just before it on the
  way back);
- A2: guard ``hit`` at ``s = 0.3 + 0.2 y w + 0.1 y - 0.5 (s - 0.2) y`` (it depends on
  the section's eliminated state ``s`` nonlinearly) with a nonlinear reset that changes
  the flow (``f_B != DR f_A2``) and moves ``s`` back to about 0.1, so mode B crosses
  ``s = 0.2`` rising where the section is not counted;
- B: guard ``switch`` at ``s = 0.45 - 0.05 sin(3 w) - 0.1 y`` (identity, a different flow
  after it);
- C: guard ``wrap`` at ``s = 1`` with the contracting nonlinear reset
  ``(0, rho y + c w^2 + y0, rho sin(w) + 0.1 y^2 + w0)`` back to A.

A's domain is ``s <= 0.25`` and it is the first mode, so a point on the section starts
in A (the engine's ``mode_of``).
"""

import casadi as ca
import numpy as np

from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models import ModelSpec, Parameter, ReturnSection, StateDefaults

NAMES = ("k1", "k2", "rho", "c", "y0", "w0", "delta", "e")


def build(controller: str = "none", k1: float = 0.8, k2: float = 0.5, rho: float = 0.5,
          c: float = 0.3, y0: float = 0.1, w0: float = -0.2, delta: float = 0.02,
          e: float = 0.01, hit: str = "hit", mode_c: str = "C",
          late: bool = False) -> ModelSpec:
    x, u, p = ca.SX.sym("x", 3), ca.SX.sym("u", 1), ca.SX.sym("p", 8)
    s, y, w = x[0], x[1], x[2]
    pk1, pk2, prho, pc, py0, pw0, pdelta, pe = (p[i] for i in range(8))

    f_a = ca.Function("fA", [x, u, p], [ca.vertcat(1 + 0.3 * y + 0.1 * w**2,
                                                   w + 0.5 * u[0],
                                                   -y + 0.5 * ca.sin(w) + u[0])])
    law = ca.Function("kA", [x, p], [-pk1 * y - pk2 * w**2])
    f_a2 = ca.Function("fA2", [x, u, p], [ca.vertcat(1.2 - 0.2 * y + 0.1 * w,
                                                     0.5 * w - y * w,
                                                     -0.8 * y + 0.3 * ca.cos(y))])
    f_b = ca.Function("fB", [x, u, p], [ca.vertcat(1.5 + 0.5 * w + y**2,
                                                   -0.7 * y + w**2,
                                                   0.6 * y - 0.2 * w + 0.3 * y * w)])
    f_c = ca.Function("fC", [x, u, p], [ca.vertcat(2.0 + 0.2 * y - 0.1 * w,
                                                   w * (1 + y),
                                                   -2 * y + 0.1 * w**2)])
    g_near = ca.Function("g_near", [x, p], [0.2 + pdelta + pe * y - s])
    g_hit = ca.Function("g_hit", [x, p], [0.3 + 0.2 * y * w + 0.1 * y - 0.5 * (s - 0.2) * y - s])
    r_hit = ca.Function("r_hit", [x, p], [ca.vertcat(s - 0.2 + 0.05 * y**2,
                                                     y * ca.cos(w) + 0.3 * w**2,
                                                     w + 0.4 * ca.sin(y) + 0.2 * y * w)])
    g_switch = ca.Function("g_switch", [x, p], [0.45 - 0.05 * ca.sin(3 * w) - 0.1 * y - s])
    g_wrap = ca.Function("g_wrap", [x, p], [1 - s])
    r_wrap = ca.Function("r_wrap", [x, p], [ca.vertcat(0 * s, prho * y + pc * w**2 + py0,
                                                       prho * ca.sin(w) + 0.1 * y**2 + pw0)])
    dom_a = ca.Function("dom_A", [x, p], [0.25 - s])
    modes = (
        Mode("A", f_a, (dom_a,), feedback=law),
        Mode("A2", f_a2),
        Mode("B", f_b),
        Mode(mode_c, f_c),
    )
    guards = (
        Guard("near", "A", "A2", g_near, "near"),
        Guard(hit, "A2", "B", g_hit, "hit", r_hit),
        Guard("switch", "B", mode_c, g_switch, "switch"),
        Guard("wrap", mode_c, "A", g_wrap, "wrap", r_wrap),
    )
    if late:  # in A2 a guard 1e-7 (1 + w^2) above 0 where near fires, rising after it
        g_late = ca.Function("g_late", [x, p], [s - 0.2 - pdelta - pe * y + 1e-7 * (1 + w**2)])
        guards += (Guard("late", "A2", "B", g_late, "late"),)
    values = (k1, k2, rho, c, y0, w0, delta, e)
    system = HybridSystem("lift_review", ("s", "y", "w"), ("u",), NAMES, modes=modes,
                          guards=guards, params=np.array(values))
    parameters = tuple(Parameter(n, v, "", -1e9, 1e9) for n, v in zip(NAMES, values))
    start = (0.2, 0.1, -0.2)
    return ModelSpec("lift_review", system, parameters, StateDefaults(("s", "y", "w"), start),
                     ReturnSection("s", guess=start, value=0.2, direction="rising",
                                   modes=("A",)),
                     controller=controller, t_end=5.0)


def build_close(controller: str = "none") -> ModelSpec:
    """:func:`build` with ``near`` at ``s = 0.2 + 1e-6 + 1e-4 y`` (about 1.2e-5 past the
    section on the cycle): the section and an identity event of the same mode that close
    in the phase."""
    return build(controller, delta=1e-6, e=1e-4)


def build_names(controller: str = "none") -> ModelSpec:
    """:func:`build` with a guard and a mode named as users name them, ``heel-strike`` and
    ``swing leg``: names that are no valid CasADi function names."""
    return build(controller, hit="heel-strike", mode_c="swing leg")


def build_late(controller: str = "none") -> ModelSpec:
    """:func:`build` with a guard ``late`` in A2, ``-g_near + 1e-7 (1 + w^2)``: 1e-7 above
    zero where the identity event ``near`` enters A2 (then rising, so it never fires).
    Plain evaluation on the entering set does not prove it ``>= 0``; its mean-value form
    on ``g_near = 0`` does, and its exact restriction there is no constant."""
    return build(controller, late=True)
