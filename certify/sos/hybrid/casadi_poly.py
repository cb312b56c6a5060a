"""CasADi SX expressions replayed directly as exact polynomials (:class:`Poly`).

The extraction of a mode's closed loop used to translate each expression into sympy,
substitute the parameters and ``expand`` (0.1 s a mode, most of ``symhop certify``'s
extraction).  Here the same instruction tape (:class:`certify.symbolic.Tape`) is
replayed with :class:`Poly` values: inputs ``x_i`` are the variables, parameters and
CasADi constants the exact binary fractions their doubles are (:data:`NUMBERS`, the one
reading of every certificate: :func:`parameter_values`).  Exact rational arithmetic in
a polynomial ring has one normal form, so the result is the polynomial the sympy route
gives (tested on every hopper mode).

Only polynomial operations are in the table (``+ - *``, negation, squares, division by
a constant, integer powers).  Anything else, a division by a non-constant or ``sin``,
raises :class:`NotPolynomial` and the caller falls back to the sympy route, which
decides (and names what is not polynomial) as before.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any, Sequence

from ..poly.polynomial import Poly


class NotPolynomial(ValueError):
    """An operation this table does not evaluate exactly as a polynomial."""


def _const(a: Poly) -> Fraction:
    c = a.constant_value()
    if c is None:
        raise NotPolynomial("operand is not a constant")
    return c


def _div(a: Poly, b: Poly) -> Poly:
    c = _const(b)
    if c == 0:
        raise NotPolynomial("division by zero")
    return a.scale(1 / c)


def _pow(a: Poly, b: Poly) -> Poly:
    e = _const(b)
    if e.denominator != 1 or e < 0:
        raise NotPolynomial(f"power {e} is not a non-negative integer")
    return a ** int(e)


def _table() -> Any:
    import casadi as ca

    from ...symbolic.tape import OpTable

    unary = {ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a * a,
             ca.OP_TWICE: lambda a: a + a, ca.OP_ASSIGN: lambda a: a,
             ca.OP_INV: lambda a: _div(Poly.const(a.nvars, 1), a)}
    binary = {ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b,
              ca.OP_MUL: lambda a, b: a * b, ca.OP_DIV: _div, ca.OP_POW: _pow,
              ca.OP_CONSTPOW: _pow}
    return OpTable("polynomial", unary, binary)


_TABLE: list[Any] = []


def casadi_to_polys(expr: Any, x: Any, p: Any, param_values: Sequence[Fraction]
                    ) -> list[Poly]:
    """The nonzeros of the SX expression ``expr(x, p)`` as polynomials in ``x``, with
    ``p`` replaced by the exact ``param_values`` (column-major order, as CasADi).

    Raises
    ------
    NotPolynomial
        An operation outside the polynomial table (the caller uses the sympy route).
    """
    import casadi as ca

    from ...symbolic.tape import ConversionError, Tape

    if not _TABLE:
        _TABLE.append(_table())
    nx = int(ca.SX(x).numel())
    expr = ca.SX(expr) if not isinstance(expr, ca.SX) else expr
    try:
        tape = Tape.of(ca.Function("to_poly", [x, p], [expr]), _TABLE[0])
    except (ConversionError, RuntimeError) as exc:
        raise NotPolynomial(str(exc)) from None
    xs = Poly.variables(nx)
    ps = [Poly.const(nx, v) for v in param_values]
    out: dict[int, Poly] = {}

    def store(i: int, j: int, value: Poly) -> None:
        out[j] = value

    try:
        tape.run(lambda c: Poly.const(nx, Fraction(c)),
                 lambda i, j: xs[j] if i == 0 else ps[j], store)
    except (ValueError, OverflowError, ZeroDivisionError) as exc:  # inf/NaN constants
        raise NotPolynomial(str(exc)) from None
    rows, cols = expr.sparsity().get_triplet()
    nonzero = {(r, c): k for k, (r, c) in enumerate(zip(rows, cols))}
    zero = Poly.zero(nx)
    # row-major with structural zeros as 0: the order in which a sympy Matrix iterates
    return [out.get(nonzero[(r, c)], zero) if (r, c) in nonzero else zero
            for r in range(expr.size1()) for c in range(expr.size2())]


def check_state_ops(expr: Any, x: Any, p: Any, what: str) -> None:
    """Raise ``ValueError`` naming ``what`` if an operation outside the polynomial table
    (``log``, ``sqrt``, a comparison, a division by or a power of a state-dependent
    value) is applied to a value that depends on the state ``x``.

    The sympy route, run when this module's table does not evaluate an expression,
    simplifies as algebra does: ``exp(log(x0))`` becomes ``x0`` and ``x0 / x0`` becomes
    ``1``, where CasADi computes NaN (``x0 < 0``, ``x0 = 0``).  A certificate about such a
    polynomial would be about another function; so such an expression is refused, and
    non-polynomial operations are allowed on parameters and constants only.
    """
    import casadi as ca

    from ...symbolic.tape import OpTable, Tape, op_name
    from ...symbolic.translate import SYMPY_OPS

    poly_unary = {ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_ASSIGN}
    poly_binary = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL}

    def refuse(op: int) -> Any:
        def apply(*args: bool) -> bool:
            if op == ca.OP_CONSTPOW and not args[1]:  # x**k with a constant k
                return args[0]
            if op == ca.OP_DIV and not args[1]:  # a division by a constant
                return args[0]
            if any(args):
                raise ValueError(f"{what} is not polynomial in the state: {op_name(op)} of "
                                 "a state-dependent value (refused: CasADi's value may be "
                                 "undefined where a simplified polynomial is not)")
            return False
        return apply

    unary = {op: (lambda a: a) if op in poly_unary else refuse(op) for op in SYMPY_OPS.unary}
    binary = {op: (lambda a, b: a or b) if op in poly_binary else refuse(op)
              for op in SYMPY_OPS.binary}
    expr = ca.SX(expr) if not isinstance(expr, ca.SX) else expr
    tape = Tape.of(ca.Function("state_ops", [x, p], [expr]),
                   OpTable("state dependence", unary, binary))
    tape.run(lambda c: False, lambda i, j: i == 0, lambda i, j, v: None)


#: How a certificate reads the numbers of a model (its ``"numbers"`` field): every
#: parameter and every constant of the CasADi graph is the IEEE 754 binary64 double that
#: CasADi and the exported C compute with, converted exactly to a rational (``0.1`` is
#: ``3602879701896397/36028797018963968``, not ``1/10``); the arithmetic on them is then
#: exact.  A claim's own numbers (margins, levels, balls) are the rationals it states.
NUMBERS = "binary64 exact"


def parameter_values(values: Sequence[float]) -> list[Fraction] | None:
    """The parameters as :data:`NUMBERS` reads them (the exact rational of each double),
    or ``None`` if one is not finite (the sympy route then raises its named error)."""
    import math

    if not all(math.isfinite(float(v)) for v in values):
        return None
    return [Fraction(float(v)) for v in values]
