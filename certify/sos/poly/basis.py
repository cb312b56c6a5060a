"""Monomial bases of Gram matrices, pruned with the Newton polytope.

If ``p = z(x)^T Q z(x)`` with ``Q >= 0``, every monomial of ``z`` lies in half the
Newton polytope of ``p`` (Reznick 1978, "Extremal PSD forms with few terms", Thm 1):
``2 m`` is in ``conv(supp p)``.  Candidates are the monomials of total degree between
``ceil(d_min/2)`` and ``floor(d_max/2)`` whose double passes that hull test (a small LP).
A second, exact pruning drops a monomial ``m`` when the coefficient of ``x^(2m)`` is
structurally zero and no other pair of basis monomials produces ``2m``: then
``Q_mm = 0`` is forced, and a PSD matrix with a zero diagonal entry has a zero row.
"""

from __future__ import annotations

from itertools import combinations_with_replacement
from typing import Iterable, Sequence

import numpy as np
from scipy.optimize import linprog

from .polynomial import Monomial


def monomials(nvars: int, max_degree: int, min_degree: int = 0) -> list[Monomial]:
    """All monomials of total degree in ``[min_degree, max_degree]``, graded order."""
    if max_degree < 0 or min_degree < 0:
        raise ValueError(f"degrees must be >= 0, got [{min_degree}, {max_degree}]")
    out: list[Monomial] = []
    for d in range(min_degree, max_degree + 1):
        for combo in combinations_with_replacement(range(nvars), d):
            e = [0] * nvars
            for i in combo:
                e[i] += 1
            out.append(tuple(e))
    return out


def _in_hull(point: np.ndarray, vertices: np.ndarray) -> bool:
    if any(np.array_equal(point, v) for v in vertices):
        return True
    k = vertices.shape[0]
    a_eq = np.vstack([vertices.T, np.ones((1, k))])
    b_eq = np.concatenate([point, [1.0]])
    res = linprog(np.zeros(k), A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    return bool(res.status == 0)


def newton_basis(support: Iterable[Monomial], nvars: int) -> list[Monomial]:
    """A Gram basis for a polynomial with the given (structural) support.

    Returns the empty list for an empty support (the zero polynomial is the empty SOS).
    """
    supp = sorted(set(tuple(m) for m in support))
    if not supp:
        return []
    pts = np.array(supp, dtype=float)
    degs = pts.sum(axis=1)
    lo, hi = int(np.ceil(degs.min() / 2)), int(np.floor(degs.max() / 2))
    box = np.floor(pts.max(axis=0) / 2)
    low_box = np.ceil(pts.min(axis=0) / 2)
    cands = [m for m in monomials(nvars, hi, lo)
             if all(low_box[i] <= m[i] <= box[i] for i in range(nvars))]
    kept = [m for m in cands if _in_hull(2 * np.array(m, dtype=float), pts)]
    return prune_diagonal(kept, supp)


def prune_diagonal(basis: Sequence[Monomial], support: Iterable[Monomial]) -> list[Monomial]:
    """Drop basis monomials whose diagonal Gram entry is forced to zero (repeat to a fixpoint)."""
    supp = set(tuple(m) for m in support)
    current = list(basis)
    changed = True
    while changed:
        changed = False
        sums: dict[Monomial, int] = {}
        for i, a in enumerate(current):
            for b in current[i + 1:]:
                s = tuple(x + y for x, y in zip(a, b))
                sums[s] = sums.get(s, 0) + 1
        keep = []
        for m in current:
            double = tuple(2 * e for e in m)
            if double in supp or sums.get(double, 0) > 0:
                keep.append(m)
            else:
                changed = True
        current = keep
    return current
