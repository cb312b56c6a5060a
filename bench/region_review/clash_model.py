"""Two models in one whose ball-arithmetic tapes share names (certify/region/system_tapes.py
names a guard's tape ``<mode>_<guard>_g`` with ``:`` turned into ``_`` and a trailing
``_`` dropped): the guard ``t`` of mode ``m0_m0`` and the guard ``m0:t`` of mode ``m0``
both become ``m0_m0_t_g``, and the guard ``t:`` of ``mK_mK`` and ``mK:t`` of ``mK`` both
``mK_mK_t_g``.

The cycle crosses two event windows.  First a decoy window at s = 0.1 (labels dk, dl;
modes ``m0_m0``, ``mK_mK``, ``mL_mL``) whose guards labelled ``t`` are ``1`` in both
``m0_m0`` and ``mK_mK`` (one expression: no jump).  Then the trap model of
bench/region_review/cascade_model.py at s = 0.25 (labels k, l; modes ``m0``, ``mK``,
``mL``, ``mKL``): the guard labelled ``t`` is ``1`` in ``m0`` and, in ``mK``,
``s - 0.25 - y - 1e4 q^2``, which is ``-1e4 q^2 < 0`` where a point enters ``mK`` (k
first): the engine fires it at once and the point ends in ``mTrap``, never to return.

States (s, y, w, y2, w2, q): s' = 1 (wrapped 1 -> 0 by a contracting reset in mKL),
y' = alpha once k has fired, w' = gamma once l has, y2' = alpha once dk has, w2' = gamma
once dl has, q' = 0.  Section: s = 0.5 rising, in mKL.
"""

import casadi as ca
import numpy as np

from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models import ModelSpec, Parameter, ReturnSection, StateDefaults

NAMES = ("alpha", "gamma", "rho")


def build(controller: str = "none", alpha: float = 0.02, gamma: float = 0.05,
          rho: float = 0.9, decoy: bool = True) -> ModelSpec:
    x, u, p = ca.SX.sym("x", 6), ca.SX.sym("u", 0), ca.SX.sym("p", 3)
    s, y, w, y2, w2, q = (x[i] for i in range(6))
    pal, pga, prho = p[0], p[1], p[2]

    def flow(name, k, l, dk, dl):
        return ca.Function(name, [x, u, p], [ca.vertcat(1, k * pal, l * pga, dk * pal,
                                                         dl * pga, 0)])

    def fn(name, expr):
        return ca.Function(name, [x, p], [expr])

    one = fn("one", 1 + 0 * s)
    wrap = fn("wrap", 1 - s)
    reset = fn("wrap_R", ca.vertcat(0 * s, prho * (y - 0.75 * pal), prho * (w - 0.75 * pga),
                                    prho * (y2 - 0.9 * pal), prho * (w2 - 0.9 * pga),
                                    prho * q))
    dom = fn("dom", s - 0.3)
    never = fn("never", -1 + 0 * s)
    modes = (
        Mode("mKL", flow("fKL", 1, 1, 1, 1), (dom,)),
        Mode("m0_m0", flow("fd0", 0, 0, 0, 0), ()),
        Mode("mK_mK", flow("fdK", 0, 0, 1, 0), ()),
        Mode("mL_mL", flow("fdL", 0, 0, 0, 1), ()),
        Mode("m0", flow("f0", 0, 0, 1, 1), ()),
        Mode("mK", flow("fK", 1, 0, 1, 1), ()),
        Mode("mL", flow("fL", 0, 1, 1, 1), ()),
        Mode("mTrap", flow("fT", 0, 1, 1, 1), (never,)),
    )
    gdk, gdl = fn("gdk", 0.1 - s + y2), fn("gdl", 0.1 - s + w2)
    gk, gl = fn("gk", 0.25 - s + y), fn("gl", 0.25 - s + w)
    trap = fn("trap", s - 0.25 - y - 1e4 * q**2)
    guards: tuple[Guard, ...] = (
        Guard("m0::dk", "m0_m0", "mK_mK", gdk, "dk"),
        Guard("m0::dl", "m0_m0", "mL_mL", gdl, "dl"),
        Guard("mK::dl", "mK_mK", "m0", gdl, "dl"),
        Guard("mL::dk", "mL_mL", "m0", gdk, "dk"),
        Guard("t", "m0_m0", "mTrap", one, "t"),  # tape m0_m0_t_g
        Guard("t:", "mK_mK", "mTrap", one, "t"),  # tape mK_mK_t_g
        Guard("m0:k", "m0", "mK", gk, "k"),
        Guard("m0:l", "m0", "mL", gl, "l"),
        Guard("mK:l", "mK", "mKL", gl, "l"),
        Guard("mL:k", "mL", "mKL", gk, "k"),
        Guard("m0:t", "m0", "mTrap", one, "t"),  # tape m0_m0_t_g
        Guard("mK:t", "mK", "mTrap", trap, "t"),  # tape mK_mK_t_g: the trap
        Guard("mKL:wrap", "mKL", "m0_m0", wrap, "wrap", reset),
    )
    if not decoy:
        guards = tuple(g for g in guards if g.name not in ("t", "t:"))
    values = (alpha, gamma, rho)
    states = ("s", "y", "w", "y2", "w2", "q")
    system = HybridSystem("clash", states, (), NAMES, modes=modes, guards=guards,
                          params=np.array(values))
    parameters = tuple(Parameter(n, v, "", -1e9, 1e9) for n, v in zip(NAMES, values))
    start = (0.5, alpha / 4, gamma / 4, 0.4 * alpha, 0.4 * gamma, 0.0)
    return ModelSpec("clash", system, parameters, StateDefaults(states, start),
                     ReturnSection("s", guess=start, value=0.5, direction="rising",
                                   modes=("mKL",)),
                     controller=controller, t_end=5.0)


def build_plain(controller: str = "none") -> ModelSpec:
    """The same model without the decoy's ``t`` guards: nothing to clash with."""
    return build(controller, decoy=False)
