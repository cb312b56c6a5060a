"""Exact audit of printed identities, mode by mode and branch by branch.

A model supplies an :class:`~symhop.models.identities.IdentityProblem`: claims
(:class:`Claim`: ``lhs == rhs`` or ``lhs <= 0`` built from its CasADi expressions) and
the settings they are decided in (a contact mode, a branch of a piecewise law with the
inequality that defines it, the closed-loop flow; the hopper's: the literal ``paper`` law
in each of its 16 contact modes and each branch of ``psi``, in
:mod:`symhop.models.hopper_identities`).  Derivatives are CasADi's
(``jacobian(V, x) @ F``).  :func:`decide` proceeds in order:

1. *Counterexample*: candidate states (the problem's own samples) are screened in
   floats, and the most plausible violators inside the mode's domain and the branch are
   re-evaluated in exact rational arithmetic (:func:`certify.symbolic.exact_evaluator`:
   the CasADi graph replayed on ``Fraction``, default parameters as decimal rationals,
   ``9.81 -> 981/100``).  A verified point (rational, 4 decimals) gives ``fails``: the
   residual is exactly nonzero (``==``) or positive (``<= 0``) there, at the default
   parameters.
2. *Proof* (no counterexample found): the claim is translated into sympy
   (:mod:`certify.symbolic`, parameters as symbols).  ``==``: the numerator of
   ``lhs - rhs`` over a common denominator is the zero polynomial in states *and*
   parameters (``holds``: for every parameter value).  Exact kinematics: ``sin``/``cos``
   of each angle become two variables reduced modulo ``s^2 + c^2 - 1`` (a Groebner
   basis), which is exact.  ``<= 0``: a sign certificate: the factors of ``lhs`` are
   parameter polynomials of one sign (parameters are positive), even powers,
   polynomials whose monomials are all even with coefficients of one sign, semidefinite
   quadratic forms (principal minors), or the branch's defining polynomial.
3. ``holds-if``: fails as stated, holds under the assumption printed with the claim
   (the paper's eq 27: "when t > t1, (V_T, V_T dot) = (0, 0)", read as
   ``thetadot = phidot = 0``); if it fails even under the assumption the counterexample
   satisfies the assumption.
4. ``undecided`` when neither a counterexample nor a proof is found; ``outside`` when the
   expression is not rational after the trig reduction.

A span claim (its matrix's columns, one per contact, span the space of its rows) is
decided by the exact rank, with a row vector orthogonal to every column as the
counterexample.
"""

from __future__ import annotations

from symhop.models.identities import IdentityClaim as Claim

from .decision import Audit, ClaimResult, decide, known_signs, run_audit
from .formatting import (
    CODES,
    LEGEND,
    counterexample_lines,
    format_markdown,
    format_text,
    summary_counts,
)
from .signs import sign_certificate

__all__ = [
    "CODES", "LEGEND", "Audit", "Claim", "ClaimResult", "counterexample_lines", "decide",
    "format_markdown", "format_text", "known_signs", "run_audit", "sign_certificate",
    "summary_counts",
]
