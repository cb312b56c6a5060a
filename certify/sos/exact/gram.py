"""Gram matrices: the cone constraints for the solver and the exact membership proofs.

A polynomial ``p`` is SOS (resp. SDSOS, DSOS) when ``p = z^T Q z`` for a basis ``z`` and
``Q`` positive semidefinite (resp. scaled diagonally dominant, diagonally dominant;
Ahmadi & Majumdar 2019, "DSOS and SDSOS optimization", SIAM J. Appl. Algebra Geom.).
DD implies SDD implies PSD, so each cone is an inner approximation of the next.

Exact proofs (Fractions, no tolerance):

* PSD: an LDL^T factorisation with symmetric pivoting on the diagonal; a zero pivot
  needs its whole remaining column zero; every pivot must be ``>= 0`` (``> 0`` when
  ``strict``).
* DD: ``Q_ii >= sum_{j != i} |Q_ij|`` row by row.
* SDD: ``D Q D`` is DD for a positive diagonal ``D`` found numerically, rounded, and then
  checked exactly (``Q`` is SDD iff its comparison matrix is an M-matrix).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import numpy as np

from ..poly.polynomial import Monomial, Poly

CONES: tuple[str, ...] = ("sos", "sdsos", "dsos")
Matrix = list[list[Fraction]]


def check_cone_name(cone: str) -> str:
    if cone not in CONES:
        raise ValueError(f"cone must be one of {', '.join(CONES)}, got {cone!r}")
    return cone


def pair_index(basis: Sequence[Monomial]) -> dict[Monomial, list[tuple[int, int]]]:
    """For each product monomial, the Gram positions ``(i, j)``, ``i <= j``, producing it."""
    out: dict[Monomial, list[tuple[int, int]]] = {}
    for i, a in enumerate(basis):
        for j in range(i, len(basis)):
            m = tuple(x + y for x, y in zip(a, basis[j]))
            out.setdefault(m, []).append((i, j))
    return out


def gram_poly(basis: Sequence[Monomial], q: Matrix, nvars: int) -> Poly:
    """``z^T Q z`` exactly."""
    terms: dict[Monomial, Fraction] = {}
    for m, pairs in pair_index(basis).items():
        c = Fraction(0)
        for i, j in pairs:
            c += q[i][j] if i == j else q[i][j] + q[j][i]
        if c:
            terms[m] = c
    return Poly(nvars, terms)


def is_symmetric(q: Matrix) -> tuple[bool, str]:
    n = len(q)
    for i, row in enumerate(q):
        if len(row) != n:
            return False, f"row {i} has {len(row)} entries, expected {n}"
    for i in range(n):
        for j in range(i + 1, n):
            if q[i][j] != q[j][i]:
                return False, f"not symmetric: Q[{i}][{j}] = {q[i][j]} != Q[{j}][{i}] = {q[j][i]}"
    return True, ""


def ldl_psd(q: Matrix, strict: bool = False) -> tuple[bool, str]:
    """Exact PSD (or PD) test of a symmetric rational matrix, with the LDL^T diagnostic.

    Acceptance: the characteristic polynomial ``det(t I - Q) = sum_k c_k t^k``, computed
    exactly (FLINT), has weakly alternating coefficients, ``(-1)^(n-k) c_k >= 0``, and for
    ``strict`` also ``c_0 != 0``.  A real-rooted polynomial has no negative root exactly
    then (for ``t < 0`` every term of ``(-1)^n p(t)`` is ``>= 0`` and ``t^n`` is not 0;
    conversely ``prod (t + lambda_i)`` has nonnegative coefficients), and a symmetric
    matrix's eigenvalues are real.  It takes 0.05 s on an 83 x 83 Gram matrix, where the
    rational LDL^T took 2 s.  A matrix that fails is run through the rational LDL^T
    (:func:`_ldl_psd_fractions`), whose pivot says why; both tests are exact and agree.
    """
    ok, why = is_symmetric(q)
    if not ok:
        return ok, why
    n = len(q)
    if n == 0:
        return True, ""
    import flint

    m = flint.fmpq_mat(n, n, [flint.fmpq(v.numerator, v.denominator) for row in q for v in row])
    c = m.charpoly().coeffs()  # c[k]: coefficient of t^k, c[n] = 1
    c += [flint.fmpq(0)] * (n + 1 - len(c))
    if all((c[k] if (n - k) % 2 == 0 else -c[k]) >= 0 for k in range(n + 1)) and not (
            strict and c[0] == 0):
        return True, ""
    ok, why = _ldl_psd_fractions(q, strict)
    if ok:  # both criteria are exact; a disagreement is a bug, never a proof
        raise AssertionError("characteristic polynomial and LDL^T disagree on PSD")
    return ok, why


def _ldl_psd_fractions(q: Matrix, strict: bool = False) -> tuple[bool, str]:
    """:func:`ldl_psd` in Fractions (the reference; used if the integer run declines)."""
    a = [list(row) for row in q]
    n = len(a)
    active = list(range(n))
    while active:
        p = max(active, key=lambda i: a[i][i])
        piv = a[p][p]
        if piv < 0:
            return False, f"negative pivot {float(piv):.3e} (diagonal {p}): not PSD"
        if piv == 0:
            if strict:
                return False, f"zero pivot at diagonal {p}: not positive definite"
            if any(a[p][j] != 0 for j in active):
                j = next(j for j in active if a[p][j] != 0)
                return False, f"zero pivot at {p} with nonzero entry ({p},{j}): not PSD"
            # every remaining diagonal is <= 0 here (p was the largest), so all vanish
            active.remove(p)
            continue
        active.remove(p)
        for i in active:
            if a[i][p]:
                f = a[i][p] / piv
                for j in active:
                    if a[p][j]:
                        a[i][j] -= f * a[p][j]
    return True, ""


def is_diagonally_dominant(q: Matrix, margin: Fraction = Fraction(0)) -> tuple[bool, str]:
    ok, why = is_symmetric(q)
    if not ok:
        return ok, why
    for i, row in enumerate(q):
        off = sum((abs(v) for j, v in enumerate(row) if j != i), Fraction(0))
        if row[i] - margin < off:
            return False, (f"row {i}: Q_ii = {float(row[i]):.6g} < sum_j |Q_ij| = "
                           f"{float(off):.6g}: not diagonally dominant")
    return True, ""


def sdd_scaling(q: Matrix) -> list[Fraction] | None:
    """A positive diagonal ``d`` with ``diag(d) Q diag(d)`` DD, found by an LP, or ``None``."""
    from scipy.optimize import linprog

    n = len(q)
    if n == 0:
        return []
    qf = np.array([[float(v) for v in row] for row in q])
    comp = -np.abs(qf)
    np.fill_diagonal(comp, np.diag(qf))
    # maximise t s.t. comp @ d >= t, 1 <= d <= 1e6
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_ub = np.hstack([-comp, np.ones((n, 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(n),
                  bounds=[(1.0, 1e6)] * n + [(None, 1e6)], method="highs")
    if res.status != 0 or res.x[-1] < 0:
        return None
    return [Fraction(float(v)).limit_denominator(10**6) for v in res.x[:n]]


def scaled(q: Matrix, d: Sequence[Fraction]) -> Matrix:
    return [[d[i] * q[i][j] * d[j] for j in range(len(q))] for i in range(len(q))]


def in_cone(q: Matrix, cone: str, scaling: Sequence[Fraction] | None = None
            ) -> tuple[bool, str]:
    """Exact membership of a rational Gram matrix in ``cone``."""
    check_cone_name(cone)
    if cone == "dsos":
        return is_diagonally_dominant(q)
    if cone == "sdsos":
        if scaling is None:
            return False, "no SDD scaling given"
        if len(scaling) != len(q) or any(v <= 0 for v in scaling):
            return False, "SDD scaling must be positive, one entry per row"
        ok, why = is_diagonally_dominant(scaled(q, scaling))
        return ok, ("" if ok else f"scaled matrix {why}")
    return ldl_psd(q)
