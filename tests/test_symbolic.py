"""CasADi SX -> sympy translation: exactness, coverage of ops, derivatives."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy

from certify.symbolic import (
    ConversionError,
    as_poly,
    exact_evaluator,
    exact_rational,
    function_to_sympy,
    is_identically_zero,
    numpy_evaluator,
    poly_coefficients,
    to_sympy,
)
from symhop.hopper.model import INPUT_NAMES, STATE_NAMES, HopperModel, all_contacts
from symhop.hopper.params import PARAM_NAMES, HopperParams

X = sympy.symbols(STATE_NAMES)
U = sympy.symbols(INPUT_NAMES)
P = sympy.symbols(PARAM_NAMES)


def _point(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, 6), rng.uniform(-0.1, 0.1, 4), HopperParams().vector()


def _subs(x, u, p) -> dict:
    return {**dict(zip(X, x)), **dict(zip(U, u)), **dict(zip(P, p))}


def test_constants_are_the_exact_binary_fractions():
    assert exact_rational(0.5) == sympy.Rational(1, 2)
    assert exact_rational(0.1) == sympy.Rational(3602879701896397, 2**55)
    assert exact_rational(0.1, "decimal") == sympy.Rational(1, 10)
    assert exact_rational(9.81, "decimal") == sympy.Rational(981, 100)
    a = ca.SX.sym("a")
    assert to_sympy(0.5 * a, [a])[0] == sympy.Symbol("a") / 2


def test_invalid_constant_mode_and_nonfinite_raise():
    with pytest.raises(ConversionError, match="constants must be one of"):
        exact_rational(1.0, "float")
    with pytest.raises(ConversionError, match="not finite"):
        exact_rational(float("inf"))


def test_free_symbol_not_in_inputs_is_named():
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    with pytest.raises(ConversionError, match="free symbols not in inputs: b"):
        to_sympy(a + b, [a])


def test_symbols_length_is_checked():
    a = ca.SX.sym("a", 2)
    f = ca.Function("f", [a], [a[0] * a[1]])
    with pytest.raises(ConversionError, match=r"symbols\[0\] must have 2 entries"):
        function_to_sympy(f, [[sympy.Symbol("a")]])
    with pytest.raises(ConversionError, match="one sequence per input"):
        function_to_sympy(f, [])


def test_every_supported_op_matches_casadi_numerically():
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    exprs = [a + b, a - b, a * b, a / b, -a, a**2, 2 * a, 1 / a, a**b, a**3, ca.sqrt(a),
             ca.sin(a), ca.cos(a), ca.tan(a), ca.asin(b), ca.acos(b), ca.atan(a),
             ca.sinh(a), ca.cosh(a), ca.tanh(a), ca.exp(a), ca.log(a), ca.fabs(b),
             ca.sign(b), ca.fmin(a, b), ca.fmax(a, b), ca.atan2(a, b), ca.floor(a),
             ca.ceil(a), a < b, a <= b, a == b, a != b, ca.if_else(a > b, a, b),
             ca.logic_and(a > 0, b > 0), ca.logic_or(a < 0, b > 0), ca.hypot(a, b)]
    sa, sb = sympy.symbols("a b")
    for av, bv in [(0.7, 0.3), (1.3, -0.4), (0.2, 0.2)]:
        for e in exprs:
            ref = float(ca.Function("f", [a, b], [e])(av, bv))
            got = float(to_sympy(e, [a, b])[0].subs({sa: av, sb: bv}).evalf())
            assert got == pytest.approx(ref, rel=1e-12, abs=1e-12), str(e)


@pytest.mark.parametrize("kinematics", ["small", "exact"])
def test_hopper_flows_match_casadi_in_every_mode(kinematics):
    model = HopperModel(kinematics)
    x, u, p = _point(1)
    for contact in all_contacts():
        flow = model.flow(contact)
        sym = to_sympy(flow, [model.x, model.u, model.p], [X, U, P])
        ref = np.array(ca.Function("f", [model.x, model.u, model.p], [flow])(x, u, p)).ravel()
        got = np.array(sym.subs(_subs(x, u, p)).evalf(), dtype=float).ravel()
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)


def test_casadi_jacobian_equals_sympy_derivative_and_finite_differences():
    """CasADi's AD, sympy's differentiation and central differences agree."""
    model = HopperModel("exact")
    contact = frozenset({"l1", "r2", "r1"})
    flow = model.flow(contact)
    jac = ca.jacobian(flow, model.x)
    sym_flow = to_sympy(flow, [model.x, model.u, model.p], [X, U, P])
    sym_jac_ad = to_sympy(jac, [model.x, model.u, model.p], [X, U, P])
    sym_jac = sym_flow.jacobian(list(X))
    x, u, p = _point(2)
    at = _subs(x, u, p)
    a = np.array(sym_jac_ad.subs(at).evalf(), dtype=float)
    b = np.array(sym_jac.subs(at).evalf(), dtype=float)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    f = ca.Function("f", [model.x, model.u, model.p], [flow])
    h = 1e-6
    fd = np.column_stack([
        (np.array(f(x + h * e, u, p)) - np.array(f(x - h * e, u, p))).ravel() / (2 * h)
        for e in np.eye(6)
    ])
    np.testing.assert_allclose(a, fd, rtol=1e-6, atol=1e-6)


def test_energy_is_an_exact_polynomial_with_rational_coefficients():
    model = HopperModel("small")
    v = to_sympy(model.V_LC(), [model.x, model.p], [X, P])[0]
    z, zdot, g = sympy.Symbol("z"), sympy.Symbol("zdot"), sympy.Symbol("g")
    coeffs = poly_coefficients(v, X)
    assert coeffs == {(0, 0, 0, 2, 0, 0): sympy.Rational(1, 2), (1, 0, 0, 0, 0, 0): g}
    assert as_poly(v.subs(g, sympy.Rational(981, 100)), X).domain == sympy.QQ
    assert is_identically_zero(v - (zdot**2 / 2 + g * z))
    assert not is_identically_zero(v - (zdot**2 / 2 + g * z) + sympy.Rational(1, 10**30))


def test_non_polynomial_is_refused_by_as_poly_and_zero_test():
    th = sympy.Symbol("theta")
    with pytest.raises(ConversionError, match="not a polynomial"):
        as_poly(sympy.sin(th), [th])
    with pytest.raises(ConversionError, match="not a rational expression"):
        is_identically_zero(sympy.sign(th) - 1)


def test_structural_zeros_keep_the_shape():
    a = ca.SX.sym("a")
    e = ca.vertcat(a, 0, a * 0.25)
    m = to_sympy(e, [a])
    assert m.shape == (3, 1)
    assert list(m) == [sympy.Symbol("a"), 0, sympy.Symbol("a") / 4]


def test_numpy_replay_agrees_with_casadi_on_many_points():
    model = HopperModel("exact")
    flow = model.flow(frozenset({"l1", "r1", "r2"}))
    f = ca.Function("f", [model.x, model.u, model.p], [flow, ca.fmin(model.x[0], model.x[1])])
    rng = np.random.default_rng(3)
    xs, us = rng.uniform(-1, 1, (6, 50)), rng.uniform(-0.1, 0.1, (4, 50))
    p = HopperParams().vector()
    got = numpy_evaluator(f)(xs, us, p)
    ref = f.map(50)(xs, us, p)
    for a, b in zip(got, ref):
        np.testing.assert_allclose(a, np.asarray(b), rtol=1e-13, atol=1e-13)
    with pytest.raises(ConversionError, match="SX Function"):
        a = ca.MX.sym("a")
        numpy_evaluator(ca.Function("g", [a], [a * 2]))


def test_exact_evaluator_is_rational_where_the_graph_is():
    from fractions import Fraction

    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    f = ca.Function("f", [a, b], [0.5 * a + b**2 / 3, ca.sin(a) + b, ca.fmin(a, b)])
    poly, trig, low = exact_evaluator(f)([Fraction(1, 3)], [Fraction(2)])
    assert poly == [Fraction(1, 6) + Fraction(4, 3)]
    assert abs(float(trig[0]) - (np.sin(1 / 3) + 2)) < 1e-15
    assert low == [Fraction(1, 3)]
    # a decimal constant is the double CasADi stores, not the decimal
    g = ca.Function("g", [a], [0.1 * a])
    assert exact_evaluator(g)([Fraction(1)])[0] == [Fraction(0.1)]
