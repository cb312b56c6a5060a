"""Exact squares: an identity whose polynomial is exactly ``c q(x)^2`` gets its rank-one
Gram matrix ``c v v^T`` computed in rationals, not rounded from the solver's point; one
that is a sum of such squares of parts in disjoint variables (:func:`squares_of_parts`)
gets the sum of their rank-one matrices.

A Gram matrix of one square is rank one, and rank one is on the boundary of the PSD cone
in every direction but one: the rounding of :mod:`.rounding` moves it off by the rounding
error (a negative pivot), and its kernel, the complement of the square's coefficient
vector, has no small rational basis for :mod:`.face` to find when the coefficients are
the model's parameters (``E = e^2 / 2`` of the ``symhop-poly`` law on four legs: ratios
such as ``460729/2200000``).  The square root itself is exact: in a monomial order the
leading term of ``q^2`` is that of ``q`` squared, so ``q`` follows term by term from
``p / c`` (:func:`square_root`), or ``p`` is not ``c`` times a square.

:func:`square_solution` sets every unknown of the program to 0 (zero multipliers: an
SOS multiplier's Gram matrix 0 is in every cone; a free multiplier 0) and asks that each
identity's polynomial be 0 or ``c q^2`` with ``c > 0`` and the monomials of ``q`` in its
block's basis.  Nothing is trusted: the exact cone checks run as for any rounding, and
the certificate goes through :func:`certify.sos.claims.proofs.judge` like every other.
"""

from __future__ import annotations

from fractions import Fraction

from ..poly.polynomial import Monomial, Poly
from ..solve.program import SOSProgram
from .rounding import ExactSolution, Matrix, cone_failure


def _order(m: Monomial) -> tuple[int, Monomial]:
    """Graded lexicographic order (a monomial order: ``a < b`` implies ``ac < bc``)."""
    return sum(m), m


def square_root(p: Poly) -> tuple[Fraction, Poly] | None:
    """``(c, q)`` with ``p == c q^2`` exactly and ``q``'s leading coefficient 1, or ``None``.

    ``q`` is built from its leading term down: with ``q_k`` its first ``k`` terms, the
    leading term of ``p / c - q_k^2`` is ``2 lt(q) t`` for the next term ``t`` (smaller
    than ``lt(q)``), else ``p`` is not ``c`` times a square.
    """
    if not p.terms:
        return None
    lead = max(p.terms, key=_order)
    if any(e % 2 for e in lead):
        return None
    c = p.terms[lead]
    s = p.scale(1 / c)
    root: Monomial = tuple(e // 2 for e in lead)
    q = Poly(p.nvars, {root: Fraction(1)})
    for _ in range(len(p.terms) + 1):  # each step adds a term of q below the last one
        r = s - q * q
        if r.is_zero():
            return c, q
        top = max(r.terms, key=_order)
        t = tuple(a - b for a, b in zip(top, root))
        if min(t) < 0 or _order(t) >= _order(root):
            return None
        q = q + Poly(p.nvars, {t: r.terms[top] / 2})
    return None


def _components(p: Poly) -> list[set[int]]:
    """The variables of ``p`` grouped by the monomials they share (connected parts)."""
    parts: list[set[int]] = []
    for m in p.terms:
        used = {i for i, e in enumerate(m) if e}
        if not used:
            continue
        touching = [c for c in parts if c & used]
        for c in touching:
            parts.remove(c)
            used |= c
        parts.append(used)
    return parts


def squares_of_parts(p: Poly) -> list[tuple[Fraction, Poly]] | None:
    """``[(c_k, q_k)]`` with ``p == sum_k c_k q_k^2`` exactly, or ``None``: one square
    (:func:`square_root`), or one per part of ``p`` in its own variables (``V2 = V_T^2/2 +
    (V_LC - V_LC*)^2/2``: angular rates, and height with its rate), the constant term in
    the one part whose square it completes."""
    one = square_root(p)
    if one is not None:
        return [one]
    parts = _components(p)
    if len(parts) < 2:
        return None
    zero: Monomial = (0,) * p.nvars
    const = p.terms.get(zero, Fraction(0))
    pieces = [Poly(p.nvars, {m: c for m, c in p.terms.items()
                             if any(m[i] for i in part)}) for part in parts]
    for with_const in range(len(pieces)) if const else [-1]:
        out = []
        for k, piece in enumerate(pieces):
            found = square_root(piece + Poly.const(p.nvars, const) if k == with_const
                                else piece)
            if found is None:
                break
            out.append(found)
        else:
            return out
    return None


def square_solution(prog: SOSProgram) -> ExactSolution:
    """Every unknown 0 and each main Gram matrix ``c v v^T`` of its identity's exact
    square root (module docstring), proven in its cone; else why not."""
    if any(b.cone != "sos" for b in prog.blocks):
        return ExactSolution(False, "exact squares are tried in the SOS cone only")
    main = {v for b in prog.blocks if b.main for v in range(b.offset, b.offset + b.nvar)}
    values = {v: Fraction(0) for v in range(prog.n) if v not in main}
    grams: dict[str, Matrix] = {}
    for ident in prog.identities:
        b = ident.block
        p = ident.expr.evaluate(values)
        if p.is_zero():
            grams[b.name] = [[Fraction(0)] * b.size for _ in range(b.size)]
            continue
        found = squares_of_parts(p)
        if found is None:
            return ExactSolution(False, f"{ident.name}: not a sum of constants times "
                                 "squares of its parts")
        gram = [[Fraction(0)] * b.size for _ in range(b.size)]
        where = {m: i for i, m in enumerate(b.basis)}
        for c, q in found:
            if c <= 0:
                return ExactSolution(False, f"{ident.name}: {c} times a square, not >= 0")
            if any(m not in where for m in q.terms):
                return ExactSolution(False, f"{ident.name}: its square root has monomials "
                                     "outside the Gram basis")
            v = [q.terms.get(m, Fraction(0)) for m in b.basis]
            gram = [[g + c * vi * vj for g, vj in zip(row, v)] for row, vi in zip(gram, v)]
        grams[b.name] = gram
    for b in prog.blocks:
        if not b.main:
            grams[b.name] = [[Fraction(0)] * b.size for _ in range(b.size)]
        why = cone_failure(b.name, b.cone, grams[b.name], None, "Gram matrix of the square")
        if why:
            return ExactSolution(False, why)
    bases = {b.name: list(b.basis) for b in prog.blocks if b.main}
    return ExactSolution(True, "", values, grams, {}, 0, bases)


__all__ = ["square_root", "square_solution", "squares_of_parts"]
