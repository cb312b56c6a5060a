"""Polynomials whose coefficients are affine in the decision variables of a program.

``Affine`` maps each monomial to a sparse linear form ``{var_index: Fraction}``, with
the key ``CONST`` (``-1``) for the constant part.  Products are only with exact
:class:`~certify.sos.poly.polynomial.Poly` data (the programs are linear in the unknowns).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Mapping, Sequence

from .polynomial import Monomial, Poly, to_fraction

CONST = -1
Linear = dict[int, Fraction]


@dataclass(frozen=True)
class Affine:
    nvars: int
    terms: Mapping[Monomial, Linear] = field(default_factory=dict)

    @staticmethod
    def from_poly(p: Poly) -> "Affine":
        return Affine(p.nvars, {m: {CONST: c} for m, c in p.terms.items()})

    def _coerce(self, other: object) -> "Affine":
        if isinstance(other, Affine):
            return other
        if isinstance(other, Poly):
            return Affine.from_poly(other)
        return Affine.from_poly(Poly.const(self.nvars, other))

    def __add__(self, other: object) -> "Affine":
        o = self._coerce(other)
        out = {m: dict(lin) for m, lin in self.terms.items()}
        for m, lin in o.terms.items():
            tgt = out.setdefault(m, {})
            for v, c in lin.items():
                tgt[v] = tgt.get(v, Fraction(0)) + c
        return Affine(self.nvars, _clean(out))

    def __neg__(self) -> "Affine":
        return Affine(self.nvars, {m: {v: -c for v, c in lin.items()}
                                   for m, lin in self.terms.items()})

    def __sub__(self, other: object) -> "Affine":
        return self + (-self._coerce(other))

    def times(self, p: Poly) -> "Affine":
        """The product with an exact polynomial."""
        out: dict[Monomial, Linear] = {}
        for m1, lin in self.terms.items():
            for m2, c2 in p.terms.items():
                m = tuple(a + b for a, b in zip(m1, m2))
                tgt = out.setdefault(m, {})
                for v, c in lin.items():
                    tgt[v] = tgt.get(v, Fraction(0)) + c * c2
        return Affine(self.nvars, _clean(out))

    def scale(self, q: object) -> "Affine":
        f = to_fraction(q)
        return Affine(self.nvars, _clean({m: {v: c * f for v, c in lin.items()}
                                          for m, lin in self.terms.items()}))

    def support(self) -> list[Monomial]:
        return sorted(self.terms)

    def variables(self) -> set[int]:
        return {v for lin in self.terms.values() for v in lin if v != CONST}

    def evaluate(self, values: Mapping[int, Fraction] | Sequence[Fraction]) -> Poly:
        """The exact polynomial at given decision-variable values."""
        out: dict[Monomial, Fraction] = {}
        for m, lin in self.terms.items():
            c = Fraction(0)
            for v, a in lin.items():
                c += a if v == CONST else a * values[v]
            out[m] = c
        return Poly(self.nvars, out)


def _clean(terms: dict[Monomial, Linear]) -> dict[Monomial, Linear]:
    out = {}
    for m, lin in terms.items():
        lin2 = {v: c for v, c in lin.items() if c}
        if lin2:
            out[m] = lin2
    return out


def diff(a: Affine, index: int) -> Affine:
    """``d/dx_index`` of an affine polynomial."""
    out: dict[Monomial, Linear] = {}
    for m, lin in a.terms.items():
        if m[index]:
            mm = list(m)
            mm[index] -= 1
            out[tuple(mm)] = {v: c * m[index] for v, c in lin.items()}
    return Affine(a.nvars, out)


def lie(a: Affine, field_: Sequence[Poly]) -> Affine:
    """``grad(a) . F`` for an exact vector field ``F``."""
    total = Affine(a.nvars, {})
    for i, fi in enumerate(field_):
        d = diff(a, i)
        if d.terms and not fi.is_zero():
            total = total + d.times(fi)
    return total


def compose(a: Affine, subs: Sequence[Poly]) -> Affine:
    """``a(subs(x))`` for exact polynomials ``subs`` (a reset map)."""
    total = Affine(a.nvars, {})
    for m, lin in a.terms.items():
        term = Poly.const(subs[0].nvars, 1)
        for i, e in enumerate(m):
            if e:
                term = term * subs[i] ** e
        total = total + Affine(a.nvars, {(0,) * a.nvars: lin}).times(term)
    return total
