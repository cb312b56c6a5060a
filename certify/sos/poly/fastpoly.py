"""Float evaluation of :class:`~.polynomial.Poly` for the numerical searches: many points
at once (sampling), or values and exact gradients at one point (SLSQP).

Only the searches use these; every point they propose is re-checked in exact
rational arithmetic before it counts (:mod:`.falsify`, :mod:`.witnesses`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .polynomial import Poly


def _terms(coef: np.ndarray, exps: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The monomials ``x^a`` at one point ``x`` and the gradients of the terms
    ``c_a x^a`` (rows: monomials), differentiated exactly.

    ``d/dx_i x^a = a_i x_i^(a_i - 1) prod_{j != i} x_j^(a_j)``, the product over
    ``j != i`` by prefix and suffix products (no division by ``x_i = 0``).
    """
    pw = x[None, :] ** exps
    d = np.where(exps > 0, exps * x[None, :] ** np.maximum(exps - 1, 0), 0.0)
    ones = np.ones((exps.shape[0], 1))
    pre = np.cumprod(np.hstack([ones, pw[:, :-1]]), axis=1)
    suf = np.cumprod(np.hstack([ones, pw[:, :0:-1]]), axis=1)[:, ::-1]
    return np.prod(pw, axis=1), coef[:, None] * d * pre * suf


class FastPoly:
    """Vectorised float evaluation of a :class:`Poly` and of its gradient."""

    def __init__(self, p: Poly) -> None:
        mons = p.support()
        self.n = p.nvars
        self.exps = np.array(mons, dtype=float).reshape(len(mons), p.nvars)
        self.coef = np.array([float(p.terms[m]) for m in mons])

        self.iexps = self.exps.astype(int)
        self.top = int(self.iexps.max()) if self.iexps.size else 0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        x = np.atleast_2d(x)
        if self.coef.size == 0:
            return np.zeros(x.shape[0])
        # integer powers by repeated products, gathered per monomial (a float ``**`` on
        # the (samples, terms, vars) array costs several times more)
        pw = np.empty((self.top + 1, x.shape[0], self.n))
        pw[0] = 1.0
        for k in range(1, self.top + 1):
            pw[k] = pw[k - 1] * x
        mono = np.ones((x.shape[0], self.coef.size))
        for v in range(self.n):
            col = self.iexps[:, v]
            if col.any():
                mono *= pw[col, :, v].T
        return mono @ self.coef

    def value_grad(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        """``p(x)`` and ``grad p(x)`` at one point, exactly differentiated."""
        if self.coef.size == 0:
            return 0.0, np.zeros(self.n)
        mono, grads = _terms(self.coef, self.exps, x)
        return float(self.coef @ mono), grads.sum(axis=0)


class PolyBatch:
    """Values and Jacobian of several polynomials at one point, in one vectorised pass
    (SLSQP asks for every constraint at every iterate: one call instead of one per
    polynomial, each paying numpy's fixed cost)."""

    def __init__(self, polys: Sequence[Poly], n: int) -> None:
        exps, coef, owner = [], [], []
        for k, p in enumerate(polys):
            for m in p.support():
                exps.append(m)
                coef.append(float(p.terms[m]))
                owner.append(k)
        self.k, self.n = len(polys), n
        self.exps = np.array(exps, dtype=float).reshape(len(exps), n)
        self.coef = np.array(coef)
        self.owner = np.array(owner, dtype=int)

    def value_jac(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The values ``p_k(x)`` and the Jacobian ``d p_k / d x_i`` at one point."""
        if self.coef.size == 0:
            return np.zeros(self.k), np.zeros((self.k, self.n))
        mono, grads = _terms(self.coef, self.exps, x)
        vals = np.bincount(self.owner, weights=self.coef * mono, minlength=self.k)
        jac = np.zeros((self.k, self.n))
        np.add.at(jac, self.owner, grads)
        return vals, jac


__all__ = ["FastPoly", "PolyBatch"]
