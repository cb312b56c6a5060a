"""Sign symmetries of an SOS program: a smaller, equivalent program for the solver.

A sign vector ``s in {0, 1}^n`` acts on the state by ``x_i -> (-1)^(s_i) x_i`` and on each
unknown ``w_v`` by ``w_v -> (-1)^(s . m_v) w_v``, where ``m_v`` is the monomial the unknown
multiplies: its own monomial for a free coefficient, ``b_i + b_j`` for the Gram entry
``(i, j)`` of a block over the basis ``b``.  The program is invariant under ``s`` when every
term of every identity, ``x^a`` times ``w_v`` (or a constant), has ``s . (a + m_v)`` even
(``s . a`` even for a constant): then ``w`` feasible implies ``s . w`` feasible (the
identity holds at ``(-1)^s x``; a Gram matrix becomes ``D Q D``, ``D`` diagonal of signs,
which keeps it PSD, scaled-DD or DD and keeps ``Q - margin I`` in the cone).

The invariant ``s`` form a subgroup ``G`` of ``GF(2)^n``: the null space of the parity
vectors ``(a + m_v) mod 2`` (one Gaussian elimination over GF(2)).  Averaging a feasible
point over ``G`` gives a feasible point whose non-invariant unknowns are zero, so the solver
may fix them at zero without losing feasibility (Gatermann & Parrilo 2004, "Symmetry
groups, semidefinite programs, and sums of squares", J. Pure Appl. Algebra 192; the
sign-symmetry case is Loefberg 2009, "Pre- and post-processing sum-of-squares programs in
practice", IEEE TAC 54).  A Gram block then splits into one block per class of basis
monomials (``z`` and ``z'`` are in one class when ``s . z = s . z' mod 2`` for all
``s in G``): the cross-class entries are the zero ones.

Nothing here is trusted by a proof: the solver's point is lifted back to the full program
(zeros in the dropped unknowns) and rounded and checked exactly as any other point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..poly.affine import CONST
from ..poly.polynomial import Monomial

if TYPE_CHECKING:
    from .program import GramBlock, SOSProgram


@dataclass(frozen=True)
class Reduction:
    """The invariant subspace of a program's unknowns under its sign symmetries.

    Attributes
    ----------
    group : tuple of int
        A basis of the symmetry group, each sign vector as a bit mask (bit ``i``: ``x_i``).
    keep : tuple of bool
        Per unknown: ``True`` when it is invariant (the solver keeps it).
    classes : dict
        Per Gram block name, its basis positions grouped by class (in basis order).
    """

    group: tuple[int, ...]
    keep: tuple[bool, ...]
    classes: dict[str, tuple[tuple[int, ...], ...]]

    @property
    def trivial(self) -> bool:
        return not self.group


def _mask(m: Monomial) -> int:
    """The parity vector ``m mod 2`` as a bit mask."""
    out = 0
    for i, e in enumerate(m):
        if e & 1:
            out |= 1 << i
    return out


def _null_space(rows: set[int], nbits: int) -> list[int]:
    """A basis of ``{s : popcount(r & s) even for every r in rows}`` over GF(2)."""
    pivots: dict[int, int] = {}  # pivot bit -> reduced row having it as lowest set bit
    for r in rows:
        for bit, p in pivots.items():
            if r >> bit & 1:
                r ^= p
        if r:
            low = (r & -r).bit_length() - 1
            for bit in list(pivots):
                if pivots[bit] >> low & 1:
                    pivots[bit] ^= r
            pivots[low] = r
    basis = []
    for free in range(nbits):
        if free in pivots:
            continue
        s = 1 << free
        for bit, p in pivots.items():  # fully reduced: row p = bit + (free bits only)
            if p >> free & 1:
                s |= 1 << bit
        basis.append(s)
    return basis


def _parity(s: int, m: int) -> int:
    return (s & m).bit_count() & 1


def _signature(group: list[int], m: int) -> tuple[int, ...]:
    return tuple(_parity(s, m) for s in group)


def unknown_monomials(prog: "SOSProgram") -> list[int | None]:
    """Per unknown, the parity mask of the monomial it multiplies (``None``: unknown role)."""
    out: list[int | None] = [None] * prog.n
    for v, m in prog.monomial_of.items():
        out[v] = _mask(m)
    for b in prog.blocks:
        masks = [_mask(m) for m in b.basis]
        for i in range(b.size):
            for j in range(i, b.size):
                out[b.index(i, j)] = masks[i] ^ masks[j]
    return out


def reduce(prog: "SOSProgram") -> Reduction:
    """The sign-symmetry reduction of ``prog`` (trivial when it has no sign symmetry)."""
    mono = unknown_monomials(prog)
    if any(m is None for m in mono):  # an unknown of no known monomial: no symmetry claimed
        return Reduction((), tuple(True for _ in mono), {})
    rows: set[int] = set()
    for ident in prog.identities:
        for a, lin in ident.expr.terms.items():
            am = _mask(a)
            for v in lin:
                r = am if v == CONST else am ^ mono[v]  # type: ignore[operator]
                if r:
                    rows.add(r)
    group = _null_space(rows, prog.nvars)
    if not group:
        return Reduction((), tuple(True for _ in mono), {})
    keep = tuple(not any(_parity(s, m) for s in group) for m in mono)  # type: ignore[arg-type]
    return Reduction(tuple(group), keep, {b.name: _classes(b, group) for b in prog.blocks})


def _classes(block: "GramBlock", group: list[int]) -> tuple[tuple[int, ...], ...]:
    by: dict[tuple[int, ...], list[int]] = {}
    for i, m in enumerate(block.basis):
        by.setdefault(_signature(group, _mask(m)), []).append(i)
    return tuple(tuple(v) for v in by.values())
