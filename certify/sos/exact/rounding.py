"""From a floating-point solve to exact rational data (Peyrl & Parrilo 2008).

Peyrl & Parrilo, "Computing sum of squares decompositions with rational
coefficients", Theor. Comput. Sci. 409 (2008): round the numerical Gram matrix to
rationals, project it orthogonally onto the affine space of the coefficient-matching
equations *in exact arithmetic*, and prove the projected matrix PSD exactly.  Because
the equations of one Gram matrix involve disjoint sets of entries (one set per
monomial), the projection has a closed form: the defect of monomial ``a`` is spread
equally over the ``n_a`` positions ``(i, j)`` with ``z_i z_j = x^a``.

Unknowns that are not the Gram matrix of an identity (free polynomial coefficients,
multiplier Gram matrices) are rounded first and then projected exactly onto the rows
no main Gram entry touches ("pure" rows); those rows are usually few.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Sequence

import numpy as np

from ..poly.affine import CONST
from ..poly.polynomial import Monomial
from ..solve.program import GramBlock, SOSProgram
from .gram import Matrix, in_cone, pair_index, sdd_scaling

MAX_PURE_ROWS = 80


@dataclass
class ExactSolution:
    """Rational values of every unknown, or the reason the rounding failed."""

    ok: bool
    reason: str = ""
    values: dict[int, Fraction] = field(default_factory=dict)
    grams: dict[str, Matrix] = field(default_factory=dict)
    scalings: dict[str, list[Fraction]] = field(default_factory=dict)
    denominator: int = 0
    bases: dict[str, list[Monomial]] = field(default_factory=dict)


def round_value(x: float, denominator: int) -> Fraction:
    """``x`` rounded to a rational: to the nearest ``k/denominator`` when ``denominator``
    is positive, to the closest fraction with denominator at most ``-denominator`` when it
    is negative (small-denominator recovery of an exact solution that has one)."""
    if denominator < 0:
        return Fraction(x).limit_denominator(-denominator)
    return Fraction(int(round(x * denominator)), denominator)


#: Rounding attempts, coarse (rational recovery) to fine.
DENOMINATORS: tuple[int, ...] = (-1, -12, -1000, 2**20, 2**36)


def block_matrix(block: GramBlock, values: dict[int, Fraction]) -> Matrix:
    n = block.size
    return [[values[block.index(i, j)] for j in range(n)] for i in range(n)]


def _solve_exact(m: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction] | None:
    """A solution of ``m y = rhs`` (Gauss-Jordan in Fractions), ``None`` if inconsistent."""
    n, k = len(m), len(m[0]) if m else 0
    a = [row[:] + [r] for row, r in zip(m, rhs)]
    piv_cols, r = [], 0
    for col in range(k):
        p = next((i for i in range(r, n) if a[i][col] != 0), None)
        if p is None:
            continue
        a[r], a[p] = a[p], a[r]
        inv = 1 / a[r][col]
        a[r] = [v * inv for v in a[r]]
        for i in range(n):
            if i != r and a[i][col] != 0:
                f = a[i][col]
                a[i] = [vi - f * vr for vi, vr in zip(a[i], a[r])]
        piv_cols.append(col)
        r += 1
        if r == n:
            break
    if any(all(v == 0 for v in row[:-1]) and row[-1] != 0 for row in a):
        return None
    y = [Fraction(0)] * k
    for i, col in enumerate(piv_cols):
        y[col] = a[i][-1]
    return y


def _project_free(prog: SOSProgram, values: dict[int, Fraction],
                  bases: dict[str, list[Monomial]]) -> str:
    """Project the non-main unknowns onto the pure rows exactly (in place); '' on success."""
    main_vars: set[int] = set()
    for b in prog.blocks:
        if b.main:
            main_vars.update(range(b.offset, b.offset + b.nvar))
    rows: list[tuple[dict[int, Fraction], Fraction]] = []
    for ident in prog.identities:
        covered = set(pair_index(bases[ident.block.name]))
        for m, lin in ident.expr.terms.items():
            if m in covered:
                continue
            coeffs = {v: c for v, c in lin.items() if v != CONST}
            const = lin.get(CONST, Fraction(0))
            if any(v in main_vars for v in coeffs):
                continue
            if not coeffs:
                if const != 0:
                    return (f"{ident.name}: monomial {m} has coefficient {const} that no "
                            "Gram matrix entry can match")
                continue
            rows.append((coeffs, -const))
    if not rows:
        return ""
    if len(rows) > MAX_PURE_ROWS:
        return f"{len(rows)} pure coefficient constraints: too many for the exact projection"
    defects = [rhs - sum(c * values[v] for v, c in co.items()) for co, rhs in rows]
    if all(d == 0 for d in defects):
        return ""
    # minimum-norm correction dv = E^T y with (E E^T) y = defect
    gram = [[sum((c * cj.get(v, 0) for v, c in ci.items()), Fraction(0)) for cj, _ in rows]
            for ci, _ in rows]
    y = _solve_exact(gram, defects)
    if y is None:
        return "the pure coefficient constraints are inconsistent after rounding"
    for (co, _), yi in zip(rows, y):
        if yi:
            for v, c in co.items():
                values[v] += c * yi
    return ""


def cone_failure(name: str, cone: str, q: Matrix, scale: list[Fraction] | None,
                 matrix: str = "rounded Gram matrix", where: str = "") -> str:
    """Why the exact Gram matrix ``q`` of block ``name`` is not in its ``cone`` (``""``
    if it is): a float eigenvalue screen for SOS, which only ever *rejects*, then the
    exact test (:func:`.gram.in_cone`, after the SDSOS ``scale``).  ``matrix`` and
    ``where`` word the message (the face rounding says "on the face")."""
    if cone == "sos" and len(q) > 1:
        qf = np.array([[float(v) for v in row] for row in q])
        low = float(np.linalg.eigvalsh(qf)[0])
        if low < -1e-9 * max(1.0, float(np.abs(qf).max())):
            return f"{name}: {matrix} has eigenvalue {low:.3e} < 0"
    ok, why = in_cone(q, cone, scale)
    return "" if ok else f"{name}{where}: {why}"


def exact_solution(prog: SOSProgram, w: np.ndarray | None,
                   denominators: Sequence[int] = DENOMINATORS) -> ExactSolution:
    """Round ``w``, project exactly, and prove every block in its cone; try finer roundings.

    Returns the first attempt that passes every exact check, else the last failure.
    :func:`certify.sos.exact.face_rounding.exact_rounding` retries a failure on the face of
    the cone the solver's point lies on.
    """
    if w is None:
        return ExactSolution(False, "the solver returned no point")
    last = ExactSolution(False, "no rounding tried")
    full = {b.name: list(b.basis) for b in prog.blocks if b.main}
    reduced = _facial_reduction(prog, w)
    for bases in ([full, reduced] if reduced != full else [full]):
        for den in denominators:
            attempt = _try(prog, w, den, bases)
            if attempt.ok:
                return attempt
            if bases is full or not last.reason:
                last = attempt
    return last


def _facial_reduction(prog: SOSProgram, w: np.ndarray, tol: float = 1e-6
                      ) -> dict[str, list[Monomial]]:
    """Bases without the monomials whose diagonal Gram entry the solve left at ~0.

    A PSD matrix with a zero diagonal entry has a zero row, so a numerically zero
    diagonal usually marks a face the exact solution lies on; the coefficients those
    monomials carried become "pure" rows that the free unknowns must meet exactly.
    """
    out = {}
    for b in prog.blocks:
        if not b.main:
            continue
        diag = [float(w[b.index(i, i)]) for i in range(b.size)]
        top = max([abs(v) for v in diag] + [1.0])
        out[b.name] = [m for m, v in zip(b.basis, diag) if v > tol * top]
    return out


def _try(prog: SOSProgram, w: np.ndarray, den: int, bases: dict[str, list[Monomial]]
         ) -> ExactSolution:
    values: dict[int, Fraction] = {}
    main_blocks = [b for b in prog.blocks if b.main]
    main_vars = {v for b in main_blocks for v in range(b.offset, b.offset + b.nvar)}
    for v in range(prog.n):
        if v not in main_vars:
            values[v] = round_value(float(w[v]), den)
    why = _project_free(prog, values, bases)
    if why:
        return ExactSolution(False, why, denominator=den)
    grams: dict[str, Matrix] = {}
    scalings: dict[str, list[Fraction]] = {}
    for ident in prog.identities:
        b = ident.block
        target = ident.expr.evaluate(values)
        keep = [i for i, m in enumerate(b.basis) if m in set(bases[b.name])]
        q = [[round_value(float(w[b.index(i, j)]), den) for j in keep] for i in keep]
        index = pair_index([b.basis[i] for i in keep])
        for m in target.terms:
            if m not in index:
                return ExactSolution(False, f"{ident.name}: monomial {m} of the residual is "
                                     "outside the Gram basis", denominator=den)
        for m, pairs in index.items():
            cur = sum((q[i][j] if i == j else 2 * q[i][j] for i, j in pairs), Fraction(0))
            npos = sum(1 if i == j else 2 for i, j in pairs)
            delta = (target.coeff(m) - cur) / npos
            if delta:
                for i, j in pairs:
                    q[i][j] += delta
                    if i != j:
                        q[j][i] = q[i][j]
        grams[b.name] = q
    for b in prog.blocks:
        q = grams[b.name] if b.main else block_matrix(b, values)
        if not b.main:
            grams[b.name] = q
        scale = None
        if b.cone == "sdsos":
            scale = sdd_scaling(q)
            if scale is None:
                return ExactSolution(False, f"{b.name}: no diagonal scaling makes the rounded "
                                     "Gram matrix diagonally dominant", denominator=den)
            scalings[b.name] = scale
        why = cone_failure(b.name, b.cone, q, scale)
        if why:
            return ExactSolution(False, why, denominator=den)
    return ExactSolution(True, "", values, grams, scalings, den,
                         {k: list(v) for k, v in bases.items()})
