"""Extraction of exact polynomials from CasADi without sympy (certify/sos/hybrid/casadi_poly.py)."""

from __future__ import annotations

from fractions import Fraction

import casadi as ca
import pytest

from certify.sos.hybrid import system as system_module
from certify.sos.hybrid.casadi_poly import NotPolynomial, casadi_to_polys
from certify.sos.hybrid.system import poly_of_casadi
from certify.sos.models.claims import claims_polysystem
from certify.sos.poly.polynomial import Poly


def test_polynomial_ops_constants_and_decimal_parameters() -> None:
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    e = ca.vertcat((x[0] * x[1] - 2 * x[0]) / 4 + p[0] * x[1] ** 3,
                   ca.constpow(x[0] - 0.1, 2), -x[1] / p[0])
    got = casadi_to_polys(e, x, p, [Fraction("9.81")])
    a, b = Poly.variables(2)
    g = Fraction("9.81")
    assert got[0] == (a * b - a.scale(2)).scale(Fraction(1, 4)) + (b ** 3).scale(g)
    assert got[1] == (a - Fraction(0.1)) ** 2  # a CasADi double is its binary fraction
    assert got[2] == b.scale(-1 / g)


def test_row_major_order_with_structural_zeros() -> None:
    x = ca.SX.sym("x", 2)
    m = ca.SX(2, 2)
    m[0, 1] = x[0]
    m[1, 0] = x[1] * x[1]
    a, b = Poly.variables(2)
    zero = Poly.zero(2)
    assert casadi_to_polys(m, x, ca.SX.sym("p", 0), []) == [zero, a, b * b, zero]


@pytest.mark.parametrize("make", [lambda x: ca.sin(x[0]), lambda x: 1 / x[0],
                                  lambda x: x[0] ** 0.5, lambda x: ca.if_else(x[0] > 0, x[1], 0)])
def test_non_polynomial_operations_are_left_to_the_sympy_route(make: object) -> None:
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 0)
    with pytest.raises(NotPolynomial):
        casadi_to_polys(make(x), x, p, [])  # type: ignore[operator]
    with pytest.raises(ValueError, match="not polynomial in the state"):
        poly_of_casadi(make(x), x, p, [])  # type: ignore[operator]


def test_a_cancelling_division_is_refused_not_simplified() -> None:
    """x^2 / x is x in algebra, NaN at x = 0 in CasADi: not the same function."""
    x, p = ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    with pytest.raises(ValueError, match="OP_DIV of a state-dependent value"):
        poly_of_casadi(x[0] * x[0] / x[0], x, p, [])


def test_hopper_modes_equal_the_sympy_route(monkeypatch: pytest.MonkeyPatch) -> None:
    from symhop.hopper import HopperParams, build_hopper, make_controller

    hopper_paper = build_hopper(HopperParams(), make_controller("paper", "sign"))
    fast, funcs = claims_polysystem(hopper_paper)

    def off(*args: object, **kwargs: object) -> list[Poly]:
        raise NotPolynomial("sympy route forced")

    monkeypatch.setattr(system_module, "casadi_to_polys", off)
    slow, funcs_slow = claims_polysystem(hopper_paper)
    assert fast.to_json() == slow.to_json() and funcs == funcs_slow


@pytest.mark.parametrize("make,op", [
    (lambda x: ca.exp(ca.log(x)), "OP_LOG"),
    (lambda x: ca.sqrt(x) * ca.sqrt(x + 1), "OP_SQRT"),
    (lambda x: ca.fabs(x), "OP_FABS"),
    (lambda x: x * ca.if_else(x > 0, 1, 2), "OP_LT"),
])
def test_an_operation_undefined_or_not_polynomial_on_the_state_is_refused(make, op) -> None:
    """sympy's algebra turns exp(log(x0)) into x0, where CasADi gives NaN for x0 < 0: a
    non-polynomial operation on the state is refused, never simplified away."""
    x, p = ca.SX.sym("x", 1), ca.SX.sym("p", 0)
    with pytest.raises(ValueError, match=f"not polynomial in the state: {op} of a state"):
        poly_of_casadi(make(x[0]), x, p, [])


def test_a_non_polynomial_operation_on_parameters_is_a_double_constant() -> None:
    """sqrt(p) is a constant: CasADi's double of it would be the reading, and the sympy
    route, which cannot give that, names the irrational instead of certifying it."""
    x, p = ca.SX.sym("x", 1), ca.SX.sym("p", 1)
    assert poly_of_casadi(ca.sqrt(2.0) * x[0], x, p, [1.0]) == Poly(
        1, {(1,): Fraction(2 ** 0.5)})
    with pytest.raises(ValueError):
        poly_of_casadi(ca.sqrt(p[0]) * x[0], x, p, [2.0])
