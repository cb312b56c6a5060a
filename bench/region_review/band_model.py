"""The engine's band rule against the window's entry argument: a guard fires with its
neighbour when it is within its band of zero and falling (``sh_bag``: ``|g| <= band``,
``band = event_tol |g'| + guard_tol``), not only at zero.

The cascade model's window (bench/region_review/cascade_model.py, ``K = 0``: no jump),
and in the modes after l (mL, mKL) a guard ``e = -M (0.25 - s + w)`` to a trap mode: ``e``
is ``-M g_l``, exactly 0 where l fires and rising after, so the window proves it
``>= 0`` where the set enters those modes (exactly, on ``g_l = 0``).  A point whose l
would fire ``dt`` after k, with ``g_l = dt`` in ``(band_e / M, band_l]``, is fired by
the engine in one bag {k, l} at k's instant and enters mKL with ``e = -M dt`` below
``-band_e`` (``M guard_tol > guard_tol``): the engine fires e at once, into the trap.
"""

import casadi as ca
import numpy as np

from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models import ModelSpec, Parameter, ReturnSection, StateDefaults

NAMES = ("alpha", "gamma", "rho", "M")


def build(controller: str = "none", alpha: float = 0.02, gamma: float = 0.05,
          rho: float = 0.9, M: float = 1000.0) -> ModelSpec:
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u", 0), ca.SX.sym("p", 4)
    s, y, w, q = x[0], x[1], x[2], x[3]
    pal, pga, prho, pm = p[0], p[1], p[2], p[3]

    def flow(name, ky, kw):
        return ca.Function(name, [x, u, p], [ca.vertcat(1, ky * pal, kw * pga, 0)])

    gk = ca.Function("gk", [x, p], [0.25 - s + y])
    gl = ca.Function("gl", [x, p], [0.25 - s + w])
    ge = ca.Function("ge", [x, p], [-pm * (0.25 - s + w)])
    wrap = ca.Function("wrap", [x, p], [1 - s])
    reset = ca.Function("wrap_R", [x, p], [ca.vertcat(0 * s, prho * (y - 0.75 * pal),
                                                      prho * (w - 0.75 * pga), prho * q)])
    dom = ca.Function("dom", [x, p], [s - 0.3])
    never = ca.Function("never", [x, p], [-1 + 0 * s])
    modes = (
        Mode("mKL", flow("fKL", 1, 1), (dom,)),
        Mode("m0", flow("f0", 0, 0), ()),
        Mode("mK", flow("fK", 1, 0), ()),
        Mode("mL", flow("fL", 0, 1), ()),
        Mode("mTrap", flow("fT", 0, 1), (never,)),
    )
    guards = (
        Guard("m0:k", "m0", "mK", gk, "k"),
        Guard("m0:l", "m0", "mL", gl, "l"),
        Guard("mK:l", "mK", "mKL", gl, "l"),
        Guard("mL:k", "mL", "mKL", gk, "k"),
        Guard("mL:e", "mL", "mTrap", ge, "e"),
        Guard("mKL:e", "mKL", "mTrap", ge, "e"),
        Guard("mKL:wrap", "mKL", "m0", wrap, "wrap", reset),
    )
    values = (alpha, gamma, rho, M)
    system = HybridSystem("band", ("s", "y", "w", "q"), (), NAMES, modes=modes,
                          guards=guards, params=np.array(values))
    parameters = tuple(Parameter(n, v, "", -1e9, 1e9) for n, v in zip(NAMES, values))
    start = (0.5, alpha / 4, gamma / 4, 0.0)
    return ModelSpec("band", system, parameters, StateDefaults(("s", "y", "w", "q"), start),
                     ReturnSection("s", guess=start, value=0.5, direction="rising",
                                   modes=("mKL",)),
                     controller=controller, t_end=5.0)
