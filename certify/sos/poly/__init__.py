"""Exact polynomials: the algebra every other part of the certifier computes in.

:class:`~.polynomial.Poly` (rational coefficients, one normal form, JSON round trip),
:class:`~.affine.Affine` (polynomials whose coefficients are affine in a program's
unknowns), the monomial bases of Gram matrices (:mod:`.basis`, Newton polytope pruning)
and fast float evaluation for the numerical searches (:mod:`.fastpoly`).  Nothing here
knows of claims, solvers or files.
"""

__all__: list[str] = []  # its modules are imported by name
