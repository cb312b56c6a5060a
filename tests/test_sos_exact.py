"""Exact building blocks of the SOS certifier: polynomials, Gram proofs, Newton bases."""

from fractions import Fraction as F

import pytest

from certify.sos.claims.conditions import Condition
from certify.sos.exact.gram import gram_poly, in_cone, is_diagonally_dominant, ldl_psd, sdd_scaling
from certify.sos.files.verify import verify_data
from certify.sos.poly.basis import monomials, newton_basis, prune_diagonal
from certify.sos.poly.polynomial import Poly, to_fraction

x, y = Poly.variables(2)


def test_polynomial_algebra_is_exact():
    p = (x + y.scale(F(1, 3))) ** 2
    assert p.coeff((1, 1)) == F(2, 3) and p.coeff((0, 2)) == F(1, 9)
    assert (p - p).is_zero()
    assert p.diff(0) == (x + y.scale(F(1, 3))).scale(2)
    # Lie derivative of x^2 + y^2 along the rotation (y, -x) vanishes identically
    assert (x * x + y * y).lie([y, -x]).is_zero()
    # composition with a reset x -> -x/2
    assert (x * x).compose([x.scale(F(-1, 2)), y]) == (x * x).scale(F(1, 4))
    assert p.evaluate([F(1), F(3)]) == 4


def test_decimal_floats_become_the_decimal_a_human_wrote():
    assert to_fraction(9.81) == F(981, 100)
    assert to_fraction("-3/7") == F(-3, 7)


@pytest.mark.parametrize("bad,match", [
    (float("nan"), "must be finite"),
    ("1/0", "not an exact rational"),
    ("abc", "not an exact rational"),
    (True, "bool"),
])
def test_to_fraction_rejects_non_numbers(bad, match):
    with pytest.raises(ValueError, match=match):
        to_fraction(bad)


def test_poly_validation_names_the_problem():
    with pytest.raises(ValueError, match="has 1 exponents, expected 2"):
        Poly(2, {(1,): F(1)})
    with pytest.raises(ValueError, match="negative exponent"):
        Poly(1, {(-1,): F(1)})
    with pytest.raises(ValueError, match="exact 'p/q' string"):
        Poly.from_json(1, [[[1], 0.5]])


def test_poly_json_round_trip_is_exact():
    p = x.scale(F(1, 3)) * y - y ** 3
    assert Poly.from_json(2, p.to_json()) == p


def test_ldl_accepts_a_singular_psd_matrix_and_rejects_an_indefinite_one():
    # [[2, 4], [4, 8]] = 2 [1 2]^T [1 2]: PSD, rank 1; a -1e-30 perturbation breaks it
    assert ldl_psd([[F(2), F(4)], [F(4), F(8)]])[0]
    ok, why = ldl_psd([[F(2), F(4)], [F(4), F(8) - F(1, 10**30)]])
    assert not ok and "not PSD" in why
    assert not ldl_psd([[F(2), F(4)], [F(4), F(8)]], strict=True)[0]
    ok, why = ldl_psd([[F(0), F(1)], [F(1), F(0)]])
    assert not ok


def test_ldl_rejects_an_asymmetric_matrix():
    ok, why = ldl_psd([[F(1), F(0)], [F(1, 10**9), F(1)]])
    assert not ok and "not symmetric" in why


def test_dd_sdd_psd_are_nested_cones():
    dd = [[F(2), F(-1)], [F(-1), F(2)]]
    sdd_not_dd = [[F(1), F(2)], [F(2), F(5)]]  # PSD 2x2 = SDD, not DD
    assert is_diagonally_dominant(dd)[0]
    assert not is_diagonally_dominant(sdd_not_dd)[0]
    scale = sdd_scaling(sdd_not_dd)
    assert scale is not None and in_cone(sdd_not_dd, "sdsos", scale)[0]
    assert in_cone(sdd_not_dd, "sos")[0] and not in_cone(sdd_not_dd, "dsos")[0]
    with pytest.raises(ValueError, match="cone must be one of"):
        in_cone(dd, "psd")


def test_gram_poly_reproduces_the_square():
    basis = [(1, 0), (0, 1)]
    q = [[F(1), F(1, 2)], [F(1, 2), F(1, 4)]]  # (x + y/2)^2
    assert gram_poly(basis, q, 2) == (x + y.scale(F(1, 2))) ** 2


def test_newton_basis_of_the_motzkin_polynomial():
    # Motzkin x^4 y^2 + x^2 y^4 - 3 x^2 y^2 + 1 (Reznick 1978): half its Newton polytope
    # holds exactly 1, x y, x^2 y, x y^2 (and the x y term forces nothing away)
    motzkin = [(4, 2), (2, 4), (2, 2), (0, 0)]
    assert sorted(newton_basis(motzkin, 2)) == sorted([(0, 0), (1, 1), (2, 1), (1, 2)])
    assert newton_basis([], 2) == []
    assert len(monomials(3, 2)) == 10


def test_diagonal_pruning_drops_a_forced_zero_row():
    # x^2 y^2 only: y^2... candidate 1 has 2*0 = 0 not in the support and nothing else
    # produces it, so it goes
    assert prune_diagonal([(0, 0), (1, 1)], [(2, 2), (1, 1)]) == [(1, 1)]


def test_a_certified_verdict_is_rechecked_by_the_file_verifier():
    """If the rounding code ever produced a wrong proof, the verdict must not survive."""
    from certify.sos.claims.conditions import Condition
    from certify.sos.decide.run import _recheck, decide_conditions
    from certify.sos.hybrid.system import PolyMode, PolySystem

    system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
    funcs = {"V": {"m": x * x * F(3, 2) + x * y + y * y}}
    res = decide_conditions(system, [Condition("decrease", "V", "m", on_domain=False)],
                            funcs).results[0]
    assert res.passed
    res.record["proof"]["sos"]["gram"][0][0] = "1000"  # type: ignore[index]
    bad = _recheck(res, system, funcs)
    assert bad.status == "undecided" and "exact re-check failed" in bad.reason


def test_a_leave_condition_needs_a_bounded_set():
    """Wdot <= -eps proves finite time only where W is bounded below: x' = 1 with W = -x
    never leaves R, so a leave claim without a ball B must be impossible to state."""
    with pytest.raises(ValueError, match="a leave condition needs ball="):
        Condition("leave", "W", "m", eps=F(1, 100))


def test_verifier_reports_malformed_entries_instead_of_raising():
    ver = verify_data({"format": "symhop-sos-certificate/3", "system": {}, "conditions": []})
    assert not ver.ok
    assert "certificate.conditions: must not be empty" in ver.errors
    assert "certificate: missing key 'functions'" in ver.errors


def test_an_exponent_is_an_integer_never_cast():
    with pytest.raises(ValueError, match="exponent must be a non-negative integer, got 2.5"):
        Poly.from_json(1, [[[2.5], "1"]])
    with pytest.raises(ValueError, match="got True"):
        Poly(1, {(True,): F(1)})
    with pytest.raises(ValueError, match="got 2.0"):
        Poly(1, {(2.0,): F(1)})


def test_names_that_conditions_refer_to_are_unique():
    from certify.sos.hybrid.system import PolyGuard, PolyMode, PolySystem

    m = PolyMode("m", (-x, -y), (x, y), ("h", "h2"))
    g = PolyGuard("g", "m", "m", x)
    with pytest.raises(ValueError, match="duplicate guard name 'g'"):
        PolySystem("s", ("x", "y"), (m,), (g, g))
    with pytest.raises(ValueError, match="domain name 'h' is used twice"):
        PolyMode("m", (-x, -y), (x, y), ("h", "h"))


def test_a_bound_must_hold_the_polynomial_of_the_constraint_it_names():
    from certify.sos.claims.conditions import base_expression
    from certify.sos.hybrid.system import PolyMode, PolySystem

    system = PolySystem("s", ("x", "y"), (PolyMode("m", (-x, -y), (), (), (1 - x,), ("c",)),))
    fn = None
    for cons, name, match in [(Poly.const(2, 1), "c", "differs from the constraint"),
                              (1 - x, "d", "has no constraint 'd'")]:
        cond = Condition("bound", "V", "m", level=F(1), constraint=cons, constraint_name=name)
        with pytest.raises(ValueError, match=match):
            base_expression(cond, system, fn)  # type: ignore[arg-type]


def test_a_flag_is_a_boolean_not_a_string():
    cond = Condition("decrease", "V", "m").to_json()
    cond["on_domain"] = "false"
    with pytest.raises(ValueError, match="on_domain must be a boolean, got 'false'"):
        Condition.from_json(cond, 2)
