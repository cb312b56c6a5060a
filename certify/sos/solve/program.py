"""Sum-of-squares programs: the unknowns, Gram blocks and identities (solved by
:mod:`.solvers`).

All unknowns live in one vector ``w``: free polynomial coefficients and the upper
triangles of the Gram matrices.  A constraint ``expr is SOS`` adds a Gram block ``Q``
over a Newton-pruned basis ``z`` and the coefficient-matching rows
``coeff_a(expr) - coeff_a(z^T Q z) = 0``; all rows form one sparse system
``A w = b`` handed to the solver as a single constraint, which is what keeps the build
fast.  Cone membership of each block (PSD / SDD / DD) is imposed with a small margin
``Q - margin I in cone`` so that the rounded matrix stays inside the cone; the
margin only shrinks the feasible set, it never makes a false claim provable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from ..exact.gram import check_cone_name, pair_index
from ..poly.affine import CONST, Affine
from ..poly.basis import monomials, newton_basis
from ..poly.polynomial import Monomial


@dataclass(frozen=True)
class GramBlock:
    """A Gram matrix: its basis, cone, first variable index and role."""

    name: str
    basis: tuple[Monomial, ...]
    cone: str
    offset: int
    main: bool  # True: the Gram of an ``add_sos`` identity; False: an SOS multiplier

    @property
    def size(self) -> int:
        return len(self.basis)

    def index(self, i: int, j: int) -> int:
        """Variable index of entry ``(i, j)`` (symmetric)."""
        if i > j:
            i, j = j, i
        n = self.size
        return self.offset + i * n - i * (i - 1) // 2 + (j - i)

    @property
    def nvar(self) -> int:
        return self.size * (self.size + 1) // 2

    def poly(self, nvars: int) -> Affine:
        """``z^T Q z`` as an affine polynomial in the block's variables."""
        terms = {}
        for m, pairs in pair_index(self.basis).items():
            lin: dict[int, Fraction] = {}
            for i, j in pairs:
                lin[self.index(i, j)] = Fraction(1 if i == j else 2)
            terms[m] = lin
        return Affine(nvars, terms)


@dataclass(frozen=True)
class Identity:
    """``expr = z^T Q z`` with ``Q`` the main block ``block``."""

    name: str
    expr: Affine
    block: GramBlock


@dataclass
class SOSProgram:
    """A feasibility SOS program in ``nvars`` polynomial variables.

    Parameters
    ----------
    nvars : int
    cone : {"sos", "sdsos", "dsos"}
        Default cone of every Gram block (SDP, SOCP or LP).
    margin : float
        Interior margin of each block, ``Q - margin I`` in the cone.
    """

    nvars: int
    cone: str = "sos"
    margin: float = 1e-7
    nfree: int = 0
    n: int = 0
    blocks: list[GramBlock] = field(default_factory=list)
    identities: list[Identity] = field(default_factory=list)
    free: list[int] = field(default_factory=list)
    #: the monomial each free coefficient multiplies (sign symmetries, ``symmetry.py``)
    monomial_of: dict[int, Monomial] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_cone_name(self.cone)
        if self.margin < 0:
            raise ValueError(f"margin must be >= 0, got {self.margin}")

    # -- unknowns ---------------------------------------------------------------------
    def free_poly(self, basis: Sequence[Monomial]) -> Affine:
        """A polynomial with free coefficients on ``basis``."""
        terms = {}
        for m in basis:
            terms[tuple(m)] = {self.n: Fraction(1)}
            self.free.append(self.n)
            self.monomial_of[self.n] = tuple(m)
            self.n += 1
        return Affine(self.nvars, terms)

    def free_poly_degree(self, degree: int, min_degree: int = 0) -> Affine:
        return self.free_poly(monomials(self.nvars, degree, min_degree))

    def _block(self, name: str, basis: Sequence[Monomial], cone: str | None, main: bool
               ) -> GramBlock:
        b = GramBlock(name, tuple(tuple(m) for m in basis), check_cone_name(cone or self.cone),
                      self.n, main)
        self.n += b.nvar
        self.blocks.append(b)
        return b

    def sos_poly(self, basis: Sequence[Monomial], name: str = "multiplier",
                 cone: str | None = None) -> tuple[Affine, GramBlock]:
        """An SOS multiplier ``z^T Q z`` over ``basis`` (a new Gram block)."""
        b = self._block(name, basis, cone, main=False)
        return b.poly(self.nvars), b

    def sos_poly_degree(self, degree: int, name: str = "multiplier",
                        cone: str | None = None) -> tuple[Affine, GramBlock]:
        """An SOS multiplier of degree ``2 * (degree // 2)``."""
        return self.sos_poly(monomials(self.nvars, degree // 2), name, cone)

    # -- constraints ------------------------------------------------------------------
    def add_sos(self, expr: Affine, name: str, cone: str | None = None) -> Identity:
        """Require ``expr`` to be SOS (in the block's cone) through its own Gram block."""
        basis = newton_basis(expr.support(), self.nvars)
        ident = Identity(name, expr, self._block(name, basis, cone, main=True))
        self.identities.append(ident)
        return ident

    @property
    def n_gram_variables(self) -> int:
        return sum(b.nvar for b in self.blocks)

    def rows(self) -> tuple[sp.csr_matrix, np.ndarray]:
        """The coefficient-matching system ``A w = b`` of every identity."""
        r, c, v, rhs = [], [], [], []
        row = 0
        for ident in self.identities:
            diff = ident.expr - ident.block.poly(self.nvars)
            for m in sorted(set(diff.terms) | set(pair_index(ident.block.basis))):
                lin = diff.terms.get(m, {})
                const = Fraction(0)
                for var, coef in lin.items():
                    if var == CONST:
                        const = coef
                    else:
                        r.append(row)
                        c.append(var)
                        v.append(float(coef))
                rhs.append(-float(const))
                row += 1
        a = sp.csr_matrix((v, (r, c)), shape=(row, self.n))
        return a, np.array(rhs)
