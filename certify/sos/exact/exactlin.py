"""Exact rational linear algebra for the face rounding, on python-flint's ``fmpq_mat``.

The face rounding's systems have a few hundred rows of rationals with 10-300 digit
entries: in Python ``Fraction`` arithmetic, ``gcd`` alone took minutes on a 4-variable
quartic program; flint does the same row reductions in C.  Inputs and outputs are
``Fraction`` (the rest of :mod:`certify.sos` is), sparse rows as ``{column: value}``.
"""

from __future__ import annotations

from fractions import Fraction
from math import gcd
from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    import flint

Form = dict[int, Fraction]


def _q(v: Fraction) -> "flint.fmpq":
    import flint

    return flint.fmpq(v.numerator, v.denominator)


def _f(v: "flint.fmpq") -> Fraction:
    return Fraction(int(v.p), int(v.q))


#: the prime of the rank computations that choose independent rows (a row set independent
#: mod p is independent over Q; one that is not only costs a failed exact post-check)
PRIME = 2**61 - 1


def _zero(v: "flint.fmpq_mat") -> bool:
    return all(v[i, 0] == 0 for i in range(v.nrows()))


def _lcm_den(values: Sequence[Fraction]) -> int:
    out = 1
    for v in values:
        out = out * v.denominator // gcd(out, v.denominator)
    return out


def integer_matrix(rows: Sequence[Form], ncols: int) -> tuple["flint.fmpz_mat", list[int]]:
    """``D M`` with integer entries, ``D`` the positive row scaling (returned)."""
    import flint

    m = flint.fmpz_mat(len(rows), ncols)
    scales = []
    for r, row in enumerate(rows):
        d = _lcm_den(list(row.values()))
        scales.append(d)
        for k, c in row.items():
            m[r, k] = c.numerator * (d // c.denominator)
    return m, scales


def independent_rows(m: "flint.fmpz_mat") -> list[int]:
    """Rows of ``m`` independent mod :data:`PRIME` (so over Q), as many as its rank mod p."""
    import flint

    t = flint.nmod_mat(m.ncols(), m.nrows(), [int(v) % PRIME for v in m.transpose().entries()],
                       PRIME)
    ref, rank = t.rref()
    pivots: list[int] = []
    for j in range(m.nrows()):
        if len(pivots) < rank and int(ref[len(pivots), j]) != 0:
            pivots.append(j)
    return pivots


def left_kernel(rows: Sequence[Form], ncols: int) -> list[list[Fraction]]:
    """A basis of ``{n : n^T M = 0}`` for ``M`` given by its sparse rows (the kernel of
    ``M^T``; scaling ``M``'s columns, the rows of ``M^T``, to integers keeps it)."""
    nrows = len(rows)
    if nrows == 0:
        return []
    cols: list[Form] = [{} for _ in range(ncols)]
    for r, row in enumerate(rows):
        for k, c in row.items():
            cols[k][r] = c
    mt, _ = integer_matrix([c for c in cols if c], nrows)
    if mt.nrows() == 0:
        return [[Fraction(int(i == r)) for i in range(nrows)] for r in range(nrows)]
    basis, nullity = mt.nullspace()
    return [[Fraction(int(basis[i, j])) for i in range(nrows)] for j in range(nullity)]


def project(forms: Sequence[Form], rhs: Sequence[Fraction], u: list[Fraction]) -> str:
    """Move ``u`` (in place) by the minimum-norm correction onto ``forms . u = rhs``:
    ``E^T y`` with ``E E^T y = defect`` on a maximal independent set of the rows, then
    every row checked exactly; '' on success, else why not."""
    import flint

    keep = [(f, r) for f, r in zip(forms, rhs) if f or r]
    for f, r in keep:
        if not f:
            return f"an equation 0 = {r} (the face leaves no room for this coefficient)"
    if not keep:
        return ""
    cols = sorted({k for f, _ in keep for k in f})
    at = {k: i for i, k in enumerate(cols)}
    e, scales = integer_matrix([{at[k]: c for k, c in f.items()} for f, _ in keep], len(cols))
    rv = flint.fmpq_mat(len(keep), 1, [_q(r * d) for (_, r), d in zip(keep, scales)])

    def defect() -> "flint.fmpq_mat":
        uv = flint.fmpq_mat(len(cols), 1, [_q(u[k]) for k in cols])
        return rv - flint.fmpq_mat(e) * uv

    d0 = defect()
    if _zero(d0):
        return ""
    piv = independent_rows(e)
    ei = flint.fmpz_mat(len(piv), len(cols), [e[r, c] for r in piv for c in range(len(cols))])
    try:
        y = flint.fmpq_mat(ei * ei.transpose()).solve(
            flint.fmpq_mat(len(piv), 1, [d0[r, 0] for r in piv]))
    except ZeroDivisionError:
        return "the equations restricted to the face are singular (rank lost mod p)"
    du = flint.fmpq_mat(ei.transpose()) * y
    for i, k in enumerate(cols):
        if du[i, 0] != 0:
            u[k] += _f(du[i, 0])
    if not _zero(defect()):
        return "the equations restricted to the face are inconsistent"
    return ""
