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
#: :data:`NUMBERS` in a few words, for the summary lines of ``certify`` and ``verify``
NUMBERS_READING = ("numbers: exact real arithmetic on the model's doubles, not their "
                   "floating-point evaluation")


def parameter_values(values: Sequence[float]) -> list[Fraction] | None:
    """The parameters as :data:`NUMBERS` reads them (the exact rational of each double),
    or ``None`` if one is not finite (the sympy route then raises its named error)."""
    import math

    if not all(math.isfinite(float(v)) for v in values):
        return None
    return [Fraction(float(v)) for v in values]


#: How far a parameter-only value through a non-polynomial operation may differ from
#: CasADi's double (relative): a correctly rounded library is within a few ulps.
FLOAT_AGREEMENT = 1e-9

_POLY_UNARY = ("OP_NEG", "OP_SQ", "OP_TWICE", "OP_ASSIGN")
_POLY_BINARY = ("OP_ADD", "OP_SUB", "OP_MUL")


def _sign(v: float) -> int:
    return (v > 0) - (v < 0)


def _exact_sign(v: Any) -> int | None:
    if isinstance(v, Fraction):
        return (v > 0) - (v < 0)
    if v.is_zero:
        return 0
    if v.is_positive:
        return 1
    if v.is_negative:
        return -1
    return None


def _fraction_op(op: int, args: Sequence[Fraction]) -> Fraction | None:
    """``op`` on exact rationals where it is a field operation (``None``: it is not, or
    it is undefined there)."""
    import casadi as ca

    try:
        if op == ca.OP_NEG:
            return -args[0]
        if op == ca.OP_SQ:
            return args[0] * args[0]
        if op == ca.OP_TWICE:
            return args[0] + args[0]
        if op == ca.OP_ASSIGN:
            return args[0]
        if op == ca.OP_ADD:
            return args[0] + args[1]
        if op == ca.OP_SUB:
            return args[0] - args[1]
        if op == ca.OP_MUL:
            return args[0] * args[1]
        if op == ca.OP_DIV and args[1] != 0:
            return args[0] / args[1]
        if op == ca.OP_INV and args[0] != 0:
            return 1 / args[0]
        if (op in (ca.OP_POW, ca.OP_CONSTPOW) and args[1].denominator == 1
                and 0 <= args[1] <= 64):
            return args[0] ** int(args[1])
    except (ZeroDivisionError, OverflowError):
        return None
    return None


def _disagreement(d: float, e: Any, polynomial: bool) -> str | None:
    """Why the double ``d`` and the exact value ``e`` (a ``Fraction`` or a sympy number)
    of one parameter-only node are not one reading of the same number, or ``None``."""
    import math

    import sympy

    shown = e if isinstance(e, Fraction) else e.evalf(17)
    if not math.isfinite(d):
        return f"is {d} in CasADi's doubles (exactly: {shown})"
    if not isinstance(e, Fraction):
        if e.is_real is False or e.is_finite is False or e.has(sympy.nan, sympy.zoo):
            return f"is {shown} exactly, not a finite real (doubles: {d!r})"
        if complex(e.evalf(30)).imag != 0:
            return f"is {shown} exactly, not real (doubles: {d!r})"
    s = _exact_sign(e)
    if s is None or s != _sign(d):
        return f"has another sign in doubles ({d!r}) than exactly ({shown})"
    if not polynomial:
        ref = float(e) if isinstance(e, Fraction) else float(complex(e.evalf(30)).real)
        if abs(d - ref) > FLOAT_AGREEMENT * max(abs(d), abs(ref)):
            return f"is {d!r} in doubles and {shown} exactly"
    return None


def check_parameter_values(expr: Any, x: Any, p: Any, param_values: Sequence[float],
                           what: str) -> None:
    """Raise ``ValueError`` naming ``what`` if a value computed from parameters and
    constants only is not, read exactly, what CasADi's doubles give.

    The extraction reads every parameter and constant as the exact rational of its
    double (:data:`NUMBERS`) and evaluates non-polynomial operations on them with
    sympy's real/complex semantics.  Those can differ from IEEE doubles: ``log(-1)`` is
    ``i pi`` in sympy and NaN in CasADi, ``copysign(1, -0.0)`` is ``-1`` in doubles and
    ``+1`` once ``-0.0`` is the rational 0, and rounding can move a sum across zero
    (``(1e16 + 1) - 1e16 - 1/2``).  A polynomial extracted through such a value would be
    another function than the one the model computes, so it is refused: every
    parameter-only node is evaluated both ways (CasADi's own operation on doubles, and
    exactly) and must give a finite double, a real exact value of the same sign and,
    after a non-polynomial operation, agree to :data:`FLOAT_AGREEMENT` (:func:`
    _disagreement`); a ``-0.0`` read by ``copysign`` or ``atan2`` is refused outright."""
    import math

    import casadi as ca
    import sympy

    from ...symbolic.tape import ConversionError, OpTable, Tape, op_name
    from ...symbolic.translate import SYMPY_OPS

    exact_in = parameter_values(param_values)
    if exact_in is None:
        return  # a non-finite parameter: the extraction raises its own named error
    poly_unary = {getattr(ca, n) for n in _POLY_UNARY}
    poly_binary = {getattr(ca, n) for n in _POLY_BINARY}
    sign_read = {ca.OP_COPYSIGN: (1,), ca.OP_ATAN2: (0, 1)}
    state = None  # the value of a node that depends on the state

    def refuse(op: int, why: str) -> ValueError:
        return ValueError(f"{what}: {op_name(op)} of parameters/constants {why} (refused: "
                          "the certificate would be about another function than the "
                          "model's floating-point one)")

    def node(op: int, args: Sequence[Any]) -> Any:
        if any(a is state for a in args):
            return state
        if any(a[1] is None for a in args):
            raise refuse(op, "uses a non-finite constant")
        doubles = [a[0] for a in args]
        for k in sign_read.get(op, ()):
            if doubles[k] == 0 and math.copysign(1.0, doubles[k]) < 0:
                raise refuse(op, "reads the sign of -0.0, which the exact reading (the "
                                 "rational 0) does not have")
        dm = (ca.DM.unary(op, ca.DM(doubles[0])) if len(args) == 1 else
              ca.DM.binary(op, ca.DM(doubles[0]), ca.DM(doubles[1])))
        d = float(dm)
        exacts = [a[1] for a in args]
        e: Any = None
        if all(isinstance(v, Fraction) for v in exacts):
            e = _fraction_op(op, exacts)
        polynomial = e is not None and (op in poly_unary or op in poly_binary
                                        or op in (ca.OP_DIV, ca.OP_INV, ca.OP_POW,
                                                  ca.OP_CONSTPOW))
        if e is None:
            sargs = [sympy.Rational(v.numerator, v.denominator) if isinstance(v, Fraction)
                     else v for v in exacts]
            fn = SYMPY_OPS.unary[op] if len(args) == 1 else SYMPY_OPS.binary[op]
            e = sympy.sympify(fn(*sargs))
            if e.is_Rational:
                e = Fraction(int(e.p), int(e.q))
        why = _disagreement(d, e, polynomial)
        if why is not None:
            raise refuse(op, why)
        return (d, e)

    unary = {op: (lambda a, op=op: node(op, [a])) for op in SYMPY_OPS.unary}
    binary = {op: (lambda a, b, op=op: node(op, [a, b])) for op in SYMPY_OPS.binary}
    expr = ca.SX(expr) if not isinstance(expr, ca.SX) else expr
    try:
        tape = Tape.of(ca.Function("param_values", [x, p], [expr]),
                       OpTable("parameter values", unary, binary))
    except (ConversionError, RuntimeError):
        return  # an operation no route evaluates: the extraction names it
    tape.run(lambda c: (float(c), Fraction(c)) if math.isfinite(c) else (float(c), None),
             lambda i, j: state if i == 0 else (float(param_values[j]), exact_in[j]),
             lambda i, j, v: None)
