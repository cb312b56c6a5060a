"""Exact squares (certify/sos/exact/squares.py): a polynomial c q^2 gets its rank-one Gram matrix
in rationals where rounding the solver's point fails; nothing else is certified by it."""

from __future__ import annotations

from fractions import Fraction as F

import pytest

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.exact.squares import square_root, square_solution
from certify.sos.hybrid.system import PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly
from certify.sos.solve.program import SOSProgram

X, Y, Z = Poly.variables(3)
# coefficients like the model's (decimals in ratios no rounding of ~1e-8 recovers)
Q = X * X.scale(F(11000, 13)) - Y * Y.scale(F(1087247, 2600)) + Z * F(3, 7) - F(460729, 2600)


@pytest.mark.parametrize("c", [F(1, 2), F(7), F(-3)])
def test_the_square_root_is_exact(c):
    got = square_root((Q * Q).scale(c))
    assert got is not None
    c2, q = got
    assert c2 * q * q == (Q * Q).scale(c)
    assert q.terms[max(q.terms, key=lambda m: (sum(m), m))] == 1  # q normalised


@pytest.mark.parametrize("p", [Q * Q + Poly.const(3, F(1, 10**9)), Q * Q + X * Y * Z, X,
                               Q * Q * Q, Poly.zero(3)])
def test_a_non_square_has_no_root(p):
    assert square_root(p) is None


def _program(p: Poly) -> SOSProgram:
    from certify.sos.poly.affine import Affine

    prog = SOSProgram(3, "sos")
    prog.add_sos(Affine.from_poly(p), "p")
    return prog


def test_a_negative_multiple_of_a_square_is_not_certified():
    sol = square_solution(_program((Q * Q).scale(-1)))
    assert not sol.ok and "not >= 0" in sol.reason


def test_the_rank_one_gram_matrix_proves_the_claim_where_rounding_fails():
    """Positivity of c q^2 with such coefficients: certified (exactly, re-checked by the
    file verifier in decide_conditions); a perturbed polynomial is not a square and is
    not certified by this route."""
    system = PolySystem("s", ("x", "y", "z"), (PolyMode("m", (Y, -X, -Z)),))
    cond = [Condition("positivity", "V", "m", on_domain=False)]
    res = decide_conditions(system, cond, {"V": {"m": (Q * Q).scale(F(1, 2))}}).results[0]
    assert res.status == "certified", res.reason
    gram = res.record["proof"]["sos"]["gram"]  # type: ignore[index]
    assert any("/2600" in v or "/13" in v for row in gram for v in row)  # not a rounding
    assert square_solution(_program(Q * Q - X ** 4)).ok is False


def test_the_four_leg_energy_error_is_certified_positive():
    """symhop-poly on four legs: E = e^2/2 >= 0 was undecided (rank-one Gram matrix); it is
    certified now, and the file verifier accepts its record."""
    from certify.sos.claims.proofs import recheck_record
    from certify.sos.models.claims import claims_polysystem
    from symhop.hopper import HopperParams, build_hopper, make_controller
    from symhop.models.hopper_claims import BOX

    four = "l1+l2+r1+r2"
    hopper = build_hopper(HopperParams(), make_controller("symhop-poly"))
    ps, functions = claims_polysystem(hopper, [four])
    cond = Condition("positivity", "E", four, on_domain=False)
    res = decide_conditions(ps, [cond], functions, box=BOX).results[0]
    assert res.status == "certified", res.reason
    assert recheck_record(dict(res.record), cond, ps, functions) == ""
