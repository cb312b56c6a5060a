"""A guard that is exactly zero where a set enters its mode, by an identity sympy does
not simplify (``log(a b) - log(a) - log(b)`` at a = 2, b = 3).

States (s, y, q); s' = 1 is a phase wrapped 1 -> 0 by a contracting reset, y' = alpha
in mode mB, q' = 0.  Mode mA: guard k = 0.25 - s + y (to mB).  Mode mB: guard e =
s - 0.25 - y + log(a b) - log(a) - log(b) (to a trap mode), zero where k fires and
rising after (so it never fires), and the wrap at s = 1.  Section: s = 0.5 in mB.
"""

import casadi as ca
import numpy as np

from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models import ModelSpec, Parameter, ReturnSection, StateDefaults

NAMES = ("alpha", "rho", "a", "b")


def build(controller: str = "none", alpha: float = 0.02, rho: float = 0.5, a: float = 2.0,
          b: float = 3.0) -> ModelSpec:
    x, u, p = ca.SX.sym("x", 3), ca.SX.sym("u", 0), ca.SX.sym("p", 4)
    s, y, q = x[0], x[1], x[2]
    pal, prho, pa, pb = p[0], p[1], p[2], p[3]

    def flow(name, ky):
        return ca.Function(name, [x, u, p], [ca.vertcat(1, ky * pal, 0 * q)])

    gk = ca.Function("gk", [x, p], [0.25 - s + y])
    ge = ca.Function("ge", [x, p], [s - 0.25 - y + ca.log(pa * pb) - ca.log(pa) - ca.log(pb)])
    wrap = ca.Function("wrap", [x, p], [1 - s])
    reset = ca.Function("wrap_R", [x, p], [ca.vertcat(0 * s, prho * (y - 0.75 * pal),
                                                      prho * q)])
    dom = ca.Function("dom", [x, p], [s - 0.3])
    never = ca.Function("never", [x, p], [-1 + 0 * s])
    modes = (Mode("mB", flow("fB", 1), (dom,)), Mode("mA", flow("fA", 0), ()),
             Mode("mTrap", flow("fT", 0), (never,)))
    guards = (Guard("mA:k", "mA", "mB", gk, "k"), Guard("mB:e", "mB", "mTrap", ge, "e"),
              Guard("mB:wrap", "mB", "mA", wrap, "wrap", reset))
    values = (alpha, rho, a, b)
    system = HybridSystem("logzero", ("s", "y", "q"), (), NAMES, modes=modes, guards=guards,
                          params=np.array(values))
    parameters = tuple(Parameter(n, v, "", -1e9, 1e9) for n, v in zip(NAMES, values))
    start = (0.5, alpha / 4, 0.0)
    return ModelSpec("logzero", system, parameters, StateDefaults(("s", "y", "q"), start),
                     ReturnSection("s", guess=start, value=0.5, direction="rising",
                                   modes=("mB",)),
                     controller=controller, t_end=5.0)
