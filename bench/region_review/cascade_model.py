"""A hostile model for the event windows: two guards k, l without resets, met in either
order near the cycle, and the guard of l in the mode after k lower by ``K q^2``.

States (s, y, w, q); s' = 1 is a phase, wrapped 1 -> 0 by a contracting reset outside
the windows; y' = alpha once k has fired, w' = gamma once l has fired, q' = 0.  Guards
(falling through 0): g_k = 0.25 - s + y, g_l = 0.25 - s + w, and in mode mK (after k)
g_l - K q^2.  Reset at s = 1: (0, rho (y - 0.75 alpha), rho (w - 0.75 gamma), rho q), so
the cycle has y = w = q = 0 at s = 0.25 and both guards fire together there.

Off the cycle a point that fires k first with 0 < w - y < K q^2 enters mK with its guard
of l already negative: the engine (symhop/engine) fires l at once (a cascade), so w's
drift starts at the k crossing.  At q = 0 the shift and its gradient vanish, so the float
orbit analysis sees a differentiable fixed point (both orders give one saltation
product).  Section: s = 0.5 rising, in mKL.

``trap=True`` adds, in mK, a guard to a mode mTrap that never returns (w' = gamma, no
guards): g = s - 0.25 - y - 1e4 q^2, which is -1e4 q^2 < 0 where a point enters mK and
rising there.  The proof calls it quiet (L_f g > 0); the engine fires a row that is
already below zero on entry (docs/engine.md, step 5).

The return map in closed form, with (y0, w0, q0) = rho (y - alpha/4, w - gamma/4, q):
y' = (1 - alpha) y0 + alpha/4, q' = q0, and w' = (1 - gamma) w0 + gamma/4 except for a
cascade (y0 < w0 < y0 + K q0^2), where w' = w0 - gamma y0 + gamma/4.
"""

import casadi as ca
import numpy as np

from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models import ModelSpec, Parameter, ReturnSection, StateDefaults

NAMES = ("alpha", "gamma", "rho", "K")


def build(controller: str = "none", alpha: float = 0.5, gamma: float = 1.5,
          rho: float = 0.5, K: float = 1e4,
          twist: float = 0.0, trap: bool = False, s0: float = 0.0) -> ModelSpec:
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u", 0), ca.SX.sym("p", 4)
    s, y, w, q = x[0], x[1], x[2], x[3]
    pal, pga, prho, pk = p[0], p[1], p[2], p[3]

    def flow(name, ky, kw):  # twist: a structural change of mKL's flow (not a parameter)
        extra = twist if (ky, kw) == (1, 1) else 0.0
        return ca.Function(name, [x, u, p], [ca.vertcat(1, ky * pal, kw * pga + extra, 0)])

    gk = ca.Function("gk", [x, p], [0.25 - s + y])
    gl = ca.Function("gl", [x, p], [0.25 - s + w])
    gl_k = ca.Function("gl_K", [x, p], [0.25 - s + w - pk * q**2])
    wrap = ca.Function("wrap", [x, p], [1 - s])
    reset = ca.Function("wrap_R", [x, p], [ca.vertcat(0 * s + s0, prho * (y - 0.75 * pal),
                                                      prho * (w - 0.75 * pga), prho * q)])
    past_k = ca.Function("past_k", [x, p], [s - 0.25 - y])
    modes = (  # mKL first: the section's points are taken as in mKL (mode_of)
        Mode("mKL", flow("fKL", 1, 1), (past_k, wrap)),
        Mode("m0", flow("f0", 0, 0), (gk, gl)),
        Mode("mK", flow("fK", 1, 0), (past_k, gl_k)),
        Mode("mL", flow("fL", 0, 1), (gk,)),
    )
    trap_guards = ()
    if trap:  # in mK a guard that is negative at entry (q != 0) and rising
        gt = ca.Function("gt", [x, p], [s - 0.25 - y - 1e4 * q**2])
        never = ca.Function("never", [x, p], [-1 + 0 * s])
        modes += (Mode("mTrap", flow("fT", 0, 1), (never,)),)
        trap_guards = (Guard("mK:trap", "mK", "mTrap", gt, "trap"),)
    guards = (
        Guard("m0:k", "m0", "mK", gk, "k"),
        Guard("m0:l", "m0", "mL", gl, "l"),
        Guard("mK:l", "mK", "mKL", gl_k, "l"),
        Guard("mL:k", "mL", "mKL", gk, "k"),
        Guard("mKL:wrap", "mKL", "m0", wrap, "wrap", reset),
    ) + trap_guards
    values = (alpha, gamma, rho, K)
    system = HybridSystem("cascade", ("s", "y", "w", "q"), (), NAMES, modes=modes,
                          guards=guards, params=np.array(values))
    parameters = tuple(Parameter(n, v, "", -1e9, 1e9) for n, v in zip(NAMES, values))
    start = (0.5, alpha / 4, gamma / 4, 0.0)
    return ModelSpec("cascade", system, parameters, StateDefaults(("s", "y", "w", "q"), start),
                     ReturnSection("s", guess=start, value=0.5, direction="rising",
                                   modes=("mKL",)),
                     controller=controller, t_end=5.0)


def build_late_reset(controller: str = "none") -> ModelSpec:
    """:func:`build` whose wrap resets the phase to ``s0 = 0.3`` instead of 0: past
    ``g_k = 0.25 - s + y``'s zero, so the engine fires k at once where the wrap lands."""
    return build(controller, alpha=0.02, gamma=0.05, rho=0.9, K=0.0, s0=0.3)


def build_trap(controller: str = "none") -> ModelSpec:
    """:func:`build` with the trap guard in mK (module docstring) and no jump of l."""
    return build(controller, alpha=0.02, gamma=0.05, rho=0.9, K=0.0, trap=True)
