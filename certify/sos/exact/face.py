"""The face of its cone that a Gram matrix of the solver's point lies on, made exact.

Peyrl & Parrilo's rounding (:mod:`certify.sos.exact.rounding`) needs a strictly feasible
point: rounding moves every entry by ~1/denominator, so a matrix that is singular at
every feasible point (it lies on a proper face of the cone) comes back with eigenvalues
of the size of the rounding error below zero, however accurate the solve.  A face is
forced, for instance, by the two jumps across one guard: ``V1 - V2 - l g`` and
``V2 - V1 - l' g`` both SOS make both vanish on the real zero set of ``g``, so the jump
Gram matrices have in their kernel ``z(x)`` for every ``x`` with ``g(x) = 0``.

Each block is therefore written as ``Q = L(g)``, linear in fewer coordinates ``g``,
with rational ``L`` fixed from the solver's point (the face):

* PSD: ``Q = B G B^T`` where the columns of ``B`` span the orthogonal complement of the
  numerical kernel of ``Q``, recovered as small rationals (reduced row echelon form
  ``K = [I; R]`` with ``R`` rounded to denominators <= :data:`KERNEL_DENOMINATOR`);
  ``B^T K = 0`` exactly, so ``Q K = 0`` for every ``G``, and ``Q`` is PSD iff ``G`` is.
* DD: the entries the solve left at ~0 are fixed at 0, and each tight row
  (``Q_ii ~ sum_j |Q_ij|``) keeps its equality with the signs of the solve,
  ``Q_ii = sum_j sign(Q_ij) Q_ij`` (the active set of the LP).
* SDD: the same for ``D Q D`` with the diagonal scaling ``D`` (rational) of the solve.

Nothing here is trusted: a wrong face only makes the exact projection inconsistent or
the exact cone check fail (:mod:`certify.sos.exact.face_rounding`).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..solve.program import GramBlock

Form = dict[int, Fraction]  # a linear form over the face coordinates g

#: denominators of the rational kernel basis (faces of our programs are 0/+-1 vectors)
KERNEL_DENOMINATOR = 1000


@dataclass(frozen=True)
class Face:
    """``Q = L(g)``: each upper-triangle entry ``p`` of the block (its local variable
    index, as :meth:`GramBlock.index` minus the offset) as a linear form over ``g``.

    ``g0`` is the solver's point in these coordinates, ``scaling`` the SDD diagonal
    (``None`` for other cones), ``dim_kernel`` how many directions the face removed.
    """

    block: GramBlock
    entries: tuple[Form, ...]
    g0: tuple[float, ...]
    scaling: tuple[Fraction, ...] | None = None
    dim_kernel: int = 0

    @property
    def ncoords(self) -> int:
        return len(self.g0)


def numeric_gram(block: GramBlock, w: np.ndarray) -> np.ndarray:
    n = block.size
    return np.array([[float(w[block.index(i, j)]) for j in range(n)] for i in range(n)])


def identity_face(block: GramBlock, w: np.ndarray) -> Face:
    """No reduction: ``g`` is the upper triangle itself."""
    entries = tuple({p: Fraction(1)} for p in range(block.nvar))
    g0 = tuple(float(w[block.offset + p]) for p in range(block.nvar))
    return Face(block, entries, g0, None, 0)


def find_face(block: GramBlock, w: np.ndarray, tol: float, floor: float = 0.0) -> Face | None:
    """The face of ``block``'s cone the solver's point lies on (``None``: not recovered).

    Sizes below ``tol`` times the block's largest (eigenvalue, entry), or times
    ``floor`` if that is larger, count as zero: with ``floor`` the program's scale, a
    block the solve left at ~0 altogether (a Gram matrix forced to vanish) is all kernel.
    """
    q = numeric_gram(block, w)
    if block.size == 0:
        return identity_face(block, w)
    if block.cone == "sos":
        return _psd_face(block, q, tol, floor)
    if block.cone == "dsos":
        return _dd_face(block, q, tol, None, floor)
    d = _sdd_scaling_float(q)
    if d is None:
        return None
    return _dd_face(block, q, tol, d, floor)


def _psd_face(block: GramBlock, q: np.ndarray, tol: float, floor: float) -> Face | None:
    n = block.size
    evals, evecs = np.linalg.eigh(q)
    top = max(float(evals[-1]), floor, 1e-300)
    k = int(np.sum(evals <= tol * top))
    if k == 0:
        basis = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
    else:
        # the rounded kernel must annihilate Q about as well as the numerical one does
        found = _rational_kernel(evecs[:, :k], q, max(float(np.abs(evals[:k]).max()),
                                                      1e-12 * top))
        if found is None:
            return None
        basis = _complement(*found)
    r = len(basis[0]) if basis else 0
    bf = np.array([[float(v) for v in row] for row in basis]).reshape(n, r)
    pinv = np.linalg.pinv(bf)
    g_num = pinv @ q @ pinv.T
    coords = [(a, c) for a in range(r) for c in range(a, r)]
    # Q = sum_{a <= c} G_ac (B_a B_c^T + B_c B_a^T) / (1 + [a = c]); the columns of B are
    # sparse (a unit vector and the kernel's pivot rows), so loop over their supports
    support = [{i: basis[i][a] for i in range(n) if basis[i][a]} for a in range(r)]
    entries: list[Form] = [{} for _ in range(block.nvar)]
    for kk, (a, c) in enumerate(coords):
        for i, bi in support[a].items():
            for j, bj in support[c].items():
                if a == c and i > j:
                    continue
                v = bi * bj * (2 if a != c and i == j else 1)
                form = entries[block.index(i, j) - block.offset]
                form[kk] = form.get(kk, Fraction(0)) + v
    entries = [{kk: v for kk, v in f.items() if v} for f in entries]
    g0 = tuple(float(g_num[a, c]) for a, c in coords)
    return Face(block, tuple(entries), g0, None, k)


def _rational_kernel(k_num: np.ndarray, q: np.ndarray, atol: float
                     ) -> tuple[list[list[Fraction]], list[int]] | None:
    """A rational basis ``[I; R]`` (rows permuted; the pivot rows) of the numerical kernel
    ``k_num``, if one with denominators <= :data:`KERNEL_DENOMINATOR` satisfies
    ``|Q K| <= 100 atol`` (``atol``: the size of the kernel's eigenvalues)."""
    import scipy.linalg

    n, k = k_num.shape
    _, _, piv = scipy.linalg.qr(k_num.T, pivoting=True)
    rows = [int(i) for i in piv[:k]]
    kr = k_num @ np.linalg.inv(k_num[rows, :])
    kern = [[Fraction(float(kr[i, a])).limit_denominator(KERNEL_DENOMINATOR) for a in range(k)]
            for i in range(n)]
    for a, i in enumerate(rows):
        for b in range(k):
            kern[i][b] = Fraction(int(a == b))
    kf = np.array([[float(v) for v in row] for row in kern])
    # a kernel that rounding moved (an irrational one) is not the face: no guess
    scale = max(1.0, float(np.abs(kf).max()))
    if float(np.abs(q @ kf).max()) > 100 * atol * scale:
        return None
    return kern, rows


def _complement(kern: list[list[Fraction]], pivots: list[int]) -> list[list[Fraction]]:
    """An exact basis (the columns of an ``n x (n-k)`` matrix) of the orthogonal complement
    of ``kern`` (``n x k``, row ``pivots[a]`` the unit vector ``e_a``): column ``j``, for
    each non-pivot row ``j``, is ``e_j - sum_a kern[j][a] e_{pivots[a]}``."""
    n, k = len(kern), len(pivots)
    free = [i for i in range(n) if i not in set(pivots)]
    out = [[Fraction(0)] * len(free) for _ in range(n)]
    for col, j in enumerate(free):
        out[j][col] = Fraction(1)
        for a in range(k):
            out[pivots[a]][col] = -kern[j][a]
    return out


def _dd_face(block: GramBlock, q: np.ndarray, tol: float, d: list[Fraction] | None,
             floor: float) -> Face:
    """The active set of ``D Q D`` DD (``D = I`` without scaling), as a parametrisation."""
    n = block.size
    df = np.ones(n) if d is None else np.array([float(v) for v in d])
    qs = q * np.outer(df, df)
    top = max(float(np.abs(qs).max()), floor, 1e-300)
    coords: list[tuple[int, int]] = []
    index: dict[tuple[int, int], int] = {}
    for i in range(n):
        for j in range(i + 1, n):
            if abs(qs[i, j]) > tol * top:
                index[(i, j)] = len(coords)
                coords.append((i, j))
    diag: dict[int, Form] = {}
    for i in range(n):
        off = sum(abs(qs[i, j]) for j in range(n) if j != i)
        if qs[i, i] - off > tol * top:
            index[(i, i)] = len(coords)
            coords.append((i, i))
            diag[i] = {index[(i, i)]: Fraction(1)}
        else:  # tight row: Q'_ii = sum_j sign(Q'_ij) Q'_ij
            form: Form = {}
            for j in range(n):
                key = (min(i, j), max(i, j))
                if j != i and key in index:
                    form[index[key]] = Fraction(1 if qs[i, j] > 0 else -1)
            diag[i] = form
    scale = [Fraction(1)] * n if d is None else d
    entries: list[Form] = []
    for i in range(n):
        for j in range(i, n):
            base = diag[i] if i == j else ({index[(i, j)]: Fraction(1)} if (i, j) in index
                                            else {})
            f = 1 / (scale[i] * scale[j])  # Q = D^-1 Q' D^-1
            entries.append({kk: v * f for kk, v in base.items()})
    g0 = tuple(float(qs[i, j]) for i, j in coords)
    return Face(block, tuple(entries), g0, None if d is None else tuple(d),
                n - len([c for c in coords if c[0] == c[1]]))


def _sdd_scaling_float(q: np.ndarray) -> list[Fraction] | None:
    """A rational positive ``d`` with ``diag(d) Q diag(d)`` as nearly DD as an LP finds
    (a tight row is allowed: the face keeps it tight exactly)."""
    from scipy.optimize import linprog

    n = len(q)
    comp = -np.abs(q)
    np.fill_diagonal(comp, np.diag(q))
    c = np.zeros(n + 1)
    c[-1] = -1.0
    a_ub = np.hstack([-comp, np.ones((n, 1))])
    res = linprog(c, A_ub=a_ub, b_ub=np.zeros(n), bounds=[(1.0, 1e6)] * n + [(None, 1e6)],
                  method="highs")
    if res.status != 0:
        return None
    top = max(float(np.abs(q).max()), 1e-300)
    if res.x[-1] < -1e-6 * top:
        return None
    return [Fraction(float(v)).limit_denominator(10**6) for v in res.x[:n]]
