"""Exact counterexamples: numerical search, rational rounding, exact check.

A refutation is only reported when a *rational* point satisfies the defining
inequalities exactly (Fractions); the numerical search (random sampling in a box,
then SLSQP polishing) only proposes candidates.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Callable, Sequence

import numpy as np
from scipy.optimize import minimize

from .polynomial import Poly


class FastPoly:
    """Vectorised float evaluation of a :class:`Poly` on a batch of points."""

    def __init__(self, p: Poly) -> None:
        mons = p.support()
        self.exps = np.array(mons, dtype=float).reshape(len(mons), p.nvars)
        self.coef = np.array([float(p.terms[m]) for m in mons])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        if self.coef.size == 0:
            return np.zeros(x.shape[0])
        return np.prod(x[:, None, :] ** self.exps[None], axis=2) @ self.coef


def rationalize(x: Sequence[float] | np.ndarray, max_den: int = 10**6) -> list[Fraction]:
    return [Fraction(float(v)).limit_denominator(max_den) for v in x]


def exact_holds(point: Sequence[Fraction], objective: Poly, constraints: Sequence[Poly],
                equalities: Sequence[Poly] = ()) -> bool:
    """``objective(x) < 0``, every constraint ``>= 0``, every equality ``= 0``, exactly."""
    return (objective.evaluate(point) < 0 and all(c.evaluate(point) >= 0 for c in constraints)
            and all(e.evaluate(point) == 0 for e in equalities))


def find_violation(objective: Poly, constraints: Sequence[Poly], box: np.ndarray,
                   samples: int = 4000, polish: int = 6, seed: int = 0
                   ) -> list[Fraction] | None:
    """A rational ``x`` in the box with ``objective(x) < 0`` and ``constraints >= 0``."""
    rng = np.random.default_rng(seed)
    lo, hi = box[:, 0], box[:, 1]
    obj = FastPoly(objective)
    cons = [FastPoly(c) for c in constraints]
    x = lo + (hi - lo) * rng.random((samples, len(lo)))
    cval = np.column_stack([c(x) for c in cons]) if cons else np.zeros((samples, 0))
    viol = np.clip(-cval, 0, None).sum(axis=1) if cons else np.zeros(samples)
    scale = np.abs(obj(x)).max() + 1e-300
    merit = obj(x) / scale + 10.0 * viol
    order = np.argsort(merit)
    for k in order[:polish]:  # cheap pass: the best samples as they are
        for den in (10**3, 10**6):
            pt = rationalize(list(x[k]), den)
            if exact_holds(pt, objective, constraints):
                return pt
    # polish from the best merits and from the least infeasible samples
    starts = list(dict.fromkeys(list(order[:polish]) + list(np.lexsort((merit, viol))[:polish])))
    for k in starts:
        cand = _polish(x[k], obj, cons, lo, hi, scale)
        for den in (10**3, 10**6, 10**9):
            pt = rationalize(cand, den)
            if exact_holds(pt, objective, constraints):
                return pt
    return None


def _polish(x0: np.ndarray, obj: FastPoly, cons: list[FastPoly], lo: np.ndarray,
            hi: np.ndarray, scale: float) -> np.ndarray:
    """SLSQP: minimise the objective subject to the constraints (with a small slack)."""
    span = np.maximum(hi - lo, 1e-12)

    def f(y: np.ndarray) -> float:
        return float(obj(lo + span * y)[0]) / scale

    res = minimize(f, (x0 - lo) / span, method="SLSQP", bounds=[(0.0, 1.0)] * len(lo),
                   constraints=[{"type": "ineq", "fun": _slack(c, lo, span, 1e-6)}
                                for c in cons],
                   options={"maxiter": 200, "ftol": 1e-12})
    return lo + span * np.clip(res.x, 0, 1)


def _slack(c: FastPoly, lo: np.ndarray, span: np.ndarray, eps: float
           ) -> Callable[[np.ndarray], float]:
    return lambda y: float(c(lo + span * y)[0]) - eps


def affine_parts(field_: Sequence[Poly]) -> tuple[list[list[Fraction]], list[Fraction]] | None:
    """``(J, f0)`` with ``F(x) = J x + f0`` when every component has degree <= 1."""
    if any(f.degree() > 1 for f in field_):
        return None
    n = len(field_)
    jac, f0 = [], []
    for f in field_:
        jac.append([f.coeff(tuple(1 if k == i else 0 for k in range(f.nvars)))
                    for i in range(f.nvars)])
        f0.append(f.coeff((0,) * f.nvars))
    del n
    return jac, f0


def find_equilibrium(field_: Sequence[Poly], constraints: Sequence[Poly], box: np.ndarray,
                     samples: int = 2000, seed: int = 0) -> list[Fraction] | None:
    """A rational equilibrium ``F(x) = 0`` with every constraint ``>= 0`` (exact)."""
    from .rounding import _solve_exact

    rng = np.random.default_rng(seed)
    lo, hi = box[:, 0], box[:, 1]
    span = np.maximum(hi - lo, 1e-12)
    fs = [FastPoly(f) for f in field_]
    cons = [FastPoly(c) for c in constraints]
    parts = affine_parts(field_)

    def resid(y: np.ndarray) -> float:
        x = lo + span * y
        return float(sum(f(x)[0] ** 2 for f in fs))

    x = lo + (hi - lo) * rng.random((samples, len(lo)))
    norms = sum(f(x) ** 2 for f in fs)
    ineqs = [{"type": "ineq", "fun": _slack(c, lo, span, 1e-7)} for c in cons]
    for k in np.argsort(norms)[:4]:
        res = minimize(resid, (x[k] - lo) / span, method="SLSQP",
                       bounds=[(0.0, 1.0)] * len(lo), constraints=ineqs,
                       options={"maxiter": 100, "ftol": 1e-14})
        cand = lo + span * np.clip(res.x, 0, 1)
        for den in (10**3, 10**6, 10**9):
            pt = rationalize(cand, den)
            if parts is not None:
                jac, f0 = parts
                r = [f0[i] + sum(jac[i][j] * pt[j] for j in range(len(pt)))
                     for i in range(len(jac))]
                jjt = [[sum((a * b for a, b in zip(ri, rj)), Fraction(0)) for rj in jac]
                       for ri in jac]
                y = _solve_exact(jjt, [-v for v in r])
                if y is None:
                    continue
                pt = [pt[j] + sum(jac[i][j] * y[i] for i in range(len(jac)))
                      for j in range(len(pt))]
            if all(f.evaluate(pt) == 0 for f in field_) and all(c.evaluate(pt) >= 0
                                                                 for c in constraints):
                return pt
    return None
