"""A hostile model for the event windows: two pending guards that cascade *together*
(one bag) where a third event fires, with an interaction between the two in the flow.

States (s, y, w, v, z, q); s' = 1 is a phase, wrapped 1 -> 0 by a contracting reset;
y' = alpha once k has fired, w' = gamma once l has, v' = beta once j has, z' = c once
both l and j have fired, q' = 0.  Guards (falling through 0): g_k = 0.25 - s + y,
g_l = 0.25 - s + w, g_j = 0.25 - s + v; in the mode mK (k fired, neither l nor j) the
guards of l and j are lower by ``K q^2``.  On the cycle y = w = v = z = q = 0 at
s = 0.25 and all three fire together.

Off the cycle, a point that fires k first with y0 < w0, v0 < y0 + K q0^2 enters mK with
both guards l and j below zero: the engine fires them in one bag (sh_transition), to
mKLJ, where z starts to grow at k's time.  So dz'/dy = -c rho there (the window's
cascade terms take l and j each from mK but pair each with the *other's* jump where it
fires second: neither l's guard in mKJ nor j's in mKL is below zero, so the pairing
that the bag takes is never formed).
"""

import casadi as ca
import numpy as np

from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models import ModelSpec, Parameter, ReturnSection, StateDefaults

NAMES = ("alpha", "gamma", "beta", "c", "rho", "K")
LABELS = ("k", "l", "j")


def build(controller: str = "none", alpha: float = 0.02, gamma: float = 0.05,
          beta: float = 0.03, c: float = 0.5, rho: float = 0.9, K: float = 5e4,
          dl: float = 0.0, dj: float = 0.0, twin: bool = False, chain: bool = False
          ) -> ModelSpec:
    """``dl``, ``dj``: l and j fire that much later than k on the cycle (their guards are
    ``0.25 + dl - s + w`` and ``0.25 + dj - s + v``), so the float analysis sees three
    separate events there (a differentiable fixed point) while the box still meets
    them in every order and, for ``K q0^2 > dl, dj``, in one bag.  ``twin``: j's guard is
    l's in every mode (``0.25 - s + w``, lower by ``K q^2`` in mK), so l and j always fire
    together and every order of the cycle's bag gives one saltation product (the float
    analysis sees a differentiable fixed point).  ``chain``: j's guard is lower by
    ``K q^2`` in mKL instead of mK, so j cascades only after l has (a chain k -> l -> j,
    which the window's terms do follow)."""
    x, u, p = ca.SX.sym("x", 6), ca.SX.sym("u", 0), ca.SX.sym("p", 6)
    s, y, w, v, z, q = (x[i] for i in range(6))
    pal, pga, pbe, pc, prho, pk = (p[i] for i in range(6))

    def name(fired):
        return "m" + ("".join(lab.upper() for lab in LABELS if lab in fired) or "0")

    def flow(fired):
        ky, kw, kv = ("k" in fired), ("l" in fired), ("j" in fired)
        return ca.Function("f" + name(fired), [x, u, p], [ca.vertcat(
            1, ky * pal, kw * pga, kv * pbe, (kw and kv) * pc, 0)])

    base = {"k": 0.25 - s + y, "l": 0.25 + dl - s + w, "j": 0.25 + dj - s + v}

    if twin:
        base["j"] = base["l"]

    def guard_fn(fired, lab):
        expr = base[lab]
        lowered = {"l": frozenset("k"), "j": frozenset(("k", "l")) if chain else frozenset("k")}
        if lab in lowered and fired == lowered[lab]:
            expr = expr - pk * q**2
        return ca.Function(f"g{lab}_{name(fired)}", [x, p], [expr])

    wrap = ca.Function("wrap", [x, p], [1 - s])
    reset = ca.Function("wrap_R", [x, p], [ca.vertcat(
        0 * s, prho * (y - 0.75 * pal), prho * (w - 0.75 * pga), prho * (v - 0.75 * pbe),
        prho * (z - 0.75 * pc), prho * q)])
    past = ca.Function("past", [x, p], [s - 0.3])
    subsets = [frozenset(c_) for c_ in
               ((), ("k",), ("l",), ("j",), ("k", "l"), ("k", "j"), ("l", "j"),
                ("k", "l", "j"))]
    full = frozenset(LABELS)
    modes = [Mode(name(full), flow(full), (past, wrap))]
    modes += [Mode(name(f), flow(f), ()) for f in subsets if f != full]
    guards = [Guard(f"{name(f)}:{lab}", name(f), name(f | {lab}), guard_fn(f, lab), lab)
              for f in subsets if f != full for lab in LABELS if lab not in f]
    guards.append(Guard("mKLJ:wrap", name(full), "m0", wrap, "wrap", reset))
    values = (alpha, gamma, beta, c, rho, K)
    states = ("s", "y", "w", "v", "z", "q")
    system = HybridSystem("bag", states, (), NAMES, modes=tuple(modes), guards=tuple(guards),
                          params=np.array(values))
    parameters = tuple(Parameter(n, val, "", -1e9, 1e9) for n, val in zip(NAMES, values))
    start = (0.5, alpha / 4, gamma / 4, beta / 4, c / 4, 0.0)
    return ModelSpec("bag", system, parameters, StateDefaults(states, start),
                     ReturnSection("s", guess=start, value=0.5, direction="rising",
                                   modes=("mKLJ",)),
                     controller=controller, t_end=5.0)


def build_apart(controller: str = "none") -> ModelSpec:
    """:func:`build` with l and j 3e-7 s and 6e-7 s after k on the cycle, and ``K`` large
    enough for the bag in a box of half-width 1e-6 (module docstring)."""
    return build(controller, c=0.05, rho=0.5, K=1e7, dl=3e-7, dj=6e-7)


def build_twin(controller: str = "none") -> ModelSpec:
    """:func:`build` with j's guard l's (``twin``): the cycle's fixed point is
    differentiable, so ``symhop orbit --certify-region`` runs the region proof."""
    return build(controller, gamma=0.0, c=0.2, rho=0.5, K=1e4, twin=True)


def build_chain(controller: str = "none") -> ModelSpec:
    """:func:`build` with ``chain``: k -> l -> j in three cascades (the terms hold)."""
    return build(controller, chain=True)
