"""Witness points: a rational point of a claim's set, found numerically, checked exactly.

A certified claim on a set must show the set is not empty (:mod:`.vacuity`): this module
finds such a point, inside inequalities ``t_k >= 0`` and, for a guard, on the surface
``g = 0`` (solved for a variable it is affine or quadratic in, so met exactly).  Where
to look is :func:`.falsify.search_boxes`'s rule, shared with the counterexample search.
Within one run, :func:`witness` keeps the points found per set (:data:`WitnessCache`) and
offers the points known in a mode as hints for its other sets.
"""

from __future__ import annotations

from fractions import Fraction
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
from scipy.optimize import minimize

from ..claims.vacuity import claim_set
from ..poly.fastpoly import FastPoly, PolyBatch
from ..poly.polynomial import Poly
from .falsify import exact_holds, rationalize, search_boxes

if TYPE_CHECKING:
    from ..claims.conditions import Condition, FunctionOf
    from ..hybrid.system import PolySystem


def find_point(constraints: Sequence[Poly], nvars: int, box: np.ndarray | None,
               equality: Poly | None = None, samples: int = 800, seed: int = 0,
               hints: Sequence[Sequence[Fraction]] = ()) -> list[Fraction] | None:
    """A rational point with every constraint ``>= 0`` (and ``equality = 0``), exactly.

    The witness that a claim's set is not empty.  An equality is met exactly by solving
    it for a variable it is affine in (``g = a(x') x_i + b(x')``, ``x_i = -b/a``) at a
    rational point of the others.  Candidates are samples (moved onto the surface), then
    minimisers of the squared constraint violation.
    """
    cons = [FastPoly(c) for c in constraints]
    if hints:  # e.g. a ball's centre: often in the set, and exact already
        pt = _exact_candidates(np.array([[float(v) for v in h] for h in hints]),
                               constraints, cons, equality)
        if pt is not None:
            return pt
    for k, b in enumerate(search_boxes(constraints, nvars, box)):
        rng = np.random.default_rng(seed + k)
        lo, hi = b[:, 0], b[:, 1]
        x = lo + (hi - lo) * rng.random((samples, nvars))
        for _ in range(2):  # the samples, then the samples pulled towards the set
            pt = _exact_candidates(x, constraints, cons, equality)
            if pt is not None:
                return pt
            viol = _violation(x, cons, equality)
            batch = PolyBatch(constraints, nvars)
            x = np.array([_feasible(x[j], batch, equality, lo, hi)
                          for j in np.argsort(viol)[:4]])
    return None


def _violation(x: np.ndarray, cons: list[FastPoly], equality: Poly | None) -> np.ndarray:
    total = np.zeros(len(x))
    for c in cons:
        total += np.clip(-c(x), 0, None) ** 2
    if equality is not None:
        total += FastPoly(equality)(x) ** 2
    return total


def _feasible(x0: np.ndarray, cons: PolyBatch, equality: Poly | None, lo: np.ndarray,
              hi: np.ndarray) -> np.ndarray:
    """A local minimiser of the squared violation (with a small inward slack)."""
    span = np.maximum(hi - lo, 1e-12)
    eq = FastPoly(equality) if equality is not None else None

    def f(y: np.ndarray) -> tuple[float, np.ndarray]:
        xx = lo + span * y
        vals, jac = cons.value_jac(xx)
        short = np.minimum(vals - 1e-6, 0.0)
        total = float(short @ short)
        grad = 2 * (short @ jac) * span
        if eq is not None:
            v, g = eq.value_grad(xx)
            total += v * v
            grad = grad + 2 * v * g * span
        return total, grad

    res = minimize(f, (x0 - lo) / span, jac=True, method="L-BFGS-B",
                   bounds=[(0.0, 1.0)] * len(lo), options={"maxiter": 200})
    return lo + span * np.clip(res.x, 0, 1)


def _margin(x: np.ndarray, cons: list[FastPoly]) -> np.ndarray:
    """The smallest constraint value at each sample (``0`` without constraints)."""
    return np.column_stack([c(x) for c in cons]).min(axis=1) if cons else np.zeros(len(x))


def _exact_candidates(x: np.ndarray, constraints: Sequence[Poly], cons: list[FastPoly],
                      equality: Poly | None) -> list[Fraction] | None:
    """The first candidate (best float margin first) that is exactly in the set."""
    one = Poly.const(equality.nvars if equality is not None else x.shape[1], -1)
    if equality is None:
        margin = _margin(x, cons)
        for j in np.argsort(-margin)[:6]:
            for den in (10**3, 10**6):
                pt = rationalize(x[j], den)
                if exact_holds(pt, one, constraints):
                    return pt
        return None
    g = equality
    n = g.nvars
    for i in [i for i in range(n) if max((m[i] for m in g.terms), default=0) == 1]:
        a = Poly(n, {m[:i] + (0,) + m[i + 1:]: c for m, c in g.terms.items() if m[i] == 1})
        b = Poly(n, {m: c for m, c in g.terms.items() if m[i] == 0})
        av, bv = FastPoly(a)(x), FastPoly(b)(x)
        ok = np.abs(av) > 1e-9
        y = x.copy()
        y[ok, i] = -bv[ok] / av[ok]
        margin = _margin(y, cons)
        margin[~ok] = -np.inf
        for j in np.argsort(-margin)[:6]:
            if margin[j] == -np.inf:
                break
            for den in (10**3, 10**6):
                pt = rationalize(y[j], den)
                a_exact = a.evaluate(pt)
                if a_exact == 0:
                    continue
                pt[i] = -b.evaluate(pt) / a_exact
                if g.evaluate(pt) == 0 and all(c.evaluate(pt) >= 0 for c in constraints):
                    return pt
    return _on_quadric(g, constraints, x, cons)


def _on_quadric(g: Poly, constraints: Sequence[Poly], x: np.ndarray, cons: list[FastPoly]
                ) -> list[Fraction] | None:
    """A rational point of ``g = 0`` where ``g`` is quadratic in some ``x_i``: at rational
    values of the others, ``a x_i^2 + b x_i + c = 0`` has a rational root exactly when
    its discriminant is the square of a rational (``x1^2 = x2^2`` at ``x2 = r``)."""
    from math import isqrt

    n = g.nvars
    margin = _margin(x, cons)
    for i in [i for i in range(n) if max((m[i] for m in g.terms), default=0) == 2]:
        coef = [Poly(n, {m[:i] + (0,) + m[i + 1:]: c for m, c in g.terms.items() if m[i] == k})
                for k in range(3)]
        for j in np.argsort(-margin)[:30]:
            base = rationalize(x[j], 10)
            c0, b, a = (p.evaluate(base) for p in coef)
            disc = b * b - 4 * a * c0
            if a == 0 or disc < 0:
                continue
            num, den = isqrt(disc.numerator), isqrt(disc.denominator)
            if num * num != disc.numerator or den * den != disc.denominator:
                continue
            for sign in (1, -1):
                pt = list(base)
                pt[i] = (-b + sign * Fraction(num, den)) / (2 * a)
                if g.evaluate(pt) == 0 and all(c.evaluate(pt) >= 0 for c in constraints):
                    return pt
    return None


#: set key -> witness (or None), and ("seeds", mode) -> points known in that mode's sets
WitnessCache = dict[tuple[object, ...], Any]


def _key(p: Poly) -> tuple[object, ...]:
    return tuple(sorted(p.terms.items()))


def witness(cond: Condition, system: PolySystem, fn: FunctionOf, box: np.ndarray | None,
            cache: WitnessCache) -> list[Fraction] | None:
    """A rational point of the claim's set (``None``: the set is all of ``R^n``, or none found)."""
    ineqs, eq = claim_set(cond, system, fn)
    if not ineqs and eq is None:
        return None
    key = (tuple(_key(h) for h in ineqs), None if eq is None else _key(eq))
    if key not in cache:
        # points already known in this mode's sets (counterexamples, other witnesses)
        # and a ball's centre are often in this set too: exact checks cost little
        seeds = list(cache.get(("seeds", cond.mode), []))
        hints = seeds + ([list(cond.ball.center)] if cond.ball is not None else [])
        cache[key] = find_point(ineqs, system.nx, box, eq, hints=hints)
        remember(cache, cond.mode, cache[key])
    return cache[key]


def remember(cache: WitnessCache, mode: str, point: Sequence[Fraction] | None) -> None:
    """Keep ``point`` (a point of some set of ``mode``) as a seed for later witnesses."""
    if point is not None:
        seeds = cache.setdefault(("seeds", mode), [])
        if len(seeds) < 16:
            seeds.append(list(point))


__all__ = ["WitnessCache", "find_point", "remember", "witness"]
