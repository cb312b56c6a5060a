"""Exact translation of CasADi SX expression graphs into sympy.

CasADi stores an SX expression as a straight-line program over a work vector: a
``ca.Function`` built from it lists one instruction per node (``OP_INPUT``,
``OP_CONST``, ``OP_ADD``, ..., ``OP_OUTPUT``).  :func:`function_to_sympy` replays that
program with sympy objects, so the result is the *same* expression graph, not a
re-derivation: common subexpressions stay shared and nothing is evaluated in floating
point.

Constants.  A CasADi constant is an IEEE-754 double.  With ``constants="exact"`` (the
default) it becomes the rational number that double *is*
(``sympy.Rational(float)``): ``0.5``, ``2.0``, ``0.25`` and every integer are exact
binary fractions, so the model's structural constants (the ``1/2`` of a kinetic
energy, the ``1/2`` of the allocation eq 12) are represented without error, while a
decimal such as ``0.1`` becomes ``3602879701896397/36028797018963968``, exactly what
CasADi computes with.  ``constants="decimal"`` maps a double to the shortest decimal
that round-trips (``0.1 -> 1/10``), the number a human wrote.  Parameters are CasADi
symbols and stay sympy symbols; to substitute numeric parameter values exactly use
:func:`exact_rational` on them (decimal reading: ``9.81 -> 981/100``).

Polynomials.  :func:`as_poly` expands an expression into a ``sympy.Poly`` in chosen
generators (the state, say) with coefficients in ``QQ`` or in the field of rational
functions of the remaining symbols (the parameters); :func:`is_identically_zero` decides
``expr == 0`` exactly for rational expressions (numerator of the combined fraction
expands to the zero polynomial).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any, Callable, Mapping, Sequence, TypeAlias

import casadi as ca
import mpmath
import numpy as np
import sympy

__all__ = [
    "ConversionError",
    "exact_rational",
    "function_to_sympy",
    "to_sympy",
    "as_poly",
    "poly_coefficients",
    "is_identically_zero",
    "is_polynomial_in",
    "lambdify_numeric",
    "numpy_evaluator",
    "exact_evaluator",
]

CONSTANT_MODES: tuple[str, ...] = ("exact", "decimal")


class ConversionError(ValueError):
    """An SX graph that cannot be translated (unsupported op, free variable, ...)."""


def exact_rational(value: float, constants: str = "exact") -> sympy.Rational:
    """The rational number of a double.

    Parameters
    ----------
    value : float
        A finite double.
    constants : {"exact", "decimal"}
        ``"exact"``: the binary fraction the double is (``Rational(0.1)`` has a
        denominator ``2**55``).  ``"decimal"``: the shortest decimal string that
        round-trips (``repr``), so ``0.1 -> 1/10`` and ``9.81 -> 981/100``.
    """
    if constants not in CONSTANT_MODES:
        raise ConversionError(
            f"constants must be one of {', '.join(CONSTANT_MODES)}, got {constants!r}"
        )
    value = float(value)
    if not math.isfinite(value):
        raise ConversionError(f"constant {value!r} is not finite: no exact rational")
    if constants == "exact":
        return sympy.Rational(value)
    return sympy.Rational(repr(value))


def _piece(cond: sympy.Basic) -> sympy.Expr:
    return sympy.Piecewise((sympy.Integer(1), cond), (sympy.Integer(0), True))


def _nonzero(a: sympy.Expr) -> sympy.Basic:
    return sympy.Ne(a, 0)


_UNARY: dict[int, Callable[[sympy.Expr], sympy.Expr]] = {
    ca.OP_NEG: lambda a: -a,
    ca.OP_SQ: lambda a: a**2,
    ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_INV: lambda a: 1 / a,
    ca.OP_SQRT: sympy.sqrt,
    ca.OP_SIN: sympy.sin,
    ca.OP_COS: sympy.cos,
    ca.OP_TAN: sympy.tan,
    ca.OP_ASIN: sympy.asin,
    ca.OP_ACOS: sympy.acos,
    ca.OP_ATAN: sympy.atan,
    ca.OP_SINH: sympy.sinh,
    ca.OP_COSH: sympy.cosh,
    ca.OP_TANH: sympy.tanh,
    ca.OP_ASINH: sympy.asinh,
    ca.OP_ACOSH: sympy.acosh,
    ca.OP_ATANH: sympy.atanh,
    ca.OP_EXP: sympy.exp,
    ca.OP_LOG: sympy.log,
    ca.OP_FABS: sympy.Abs,
    ca.OP_SIGN: sympy.sign,
    ca.OP_FLOOR: sympy.floor,
    ca.OP_CEIL: sympy.ceiling,
    ca.OP_ERF: sympy.erf,
    ca.OP_ASSIGN: lambda a: a,
    ca.OP_NOT: lambda a: _piece(sympy.Eq(a, 0)),
}

_BINARY: dict[int, Callable[[sympy.Expr, sympy.Expr], sympy.Expr]] = {
    ca.OP_ADD: lambda a, b: a + b,
    ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b,
    ca.OP_POW: lambda a, b: a**b,
    ca.OP_CONSTPOW: lambda a, b: a**b,
    ca.OP_FMIN: sympy.Min,
    ca.OP_FMAX: sympy.Max,
    ca.OP_ATAN2: sympy.atan2,
    ca.OP_HYPOT: lambda a, b: sympy.sqrt(a**2 + b**2),
    ca.OP_COPYSIGN: lambda a, b: sympy.Abs(a) * _piece(sympy.Ge(b, 0))
    - sympy.Abs(a) * _piece(sympy.Lt(b, 0)),
    ca.OP_LT: lambda a, b: _piece(sympy.Lt(a, b)),
    ca.OP_LE: lambda a, b: _piece(sympy.Le(a, b)),
    ca.OP_EQ: lambda a, b: _piece(sympy.Eq(a, b)),
    ca.OP_NE: lambda a, b: _piece(sympy.Ne(a, b)),
    ca.OP_AND: lambda a, b: _piece(sympy.And(_nonzero(a), _nonzero(b))),
    ca.OP_OR: lambda a, b: _piece(sympy.Or(_nonzero(a), _nonzero(b))),
    ca.OP_IF_ELSE_ZERO: lambda c, a: sympy.Piecewise((a, _nonzero(c)), (sympy.Integer(0), True)),
}

_OP_NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


def function_to_sympy(
    f: ca.Function,
    symbols: Sequence[Sequence[sympy.Symbol]],
    constants: str = "exact",
) -> list[sympy.Matrix]:
    """Replay the instructions of an SX ``Function`` with sympy objects.

    Parameters
    ----------
    f : casadi.Function
        An SX function (``f.is_a("SXFunction")``).
    symbols : sequence of sequences of sympy.Symbol
        For input ``i``, one sympy symbol per nonzero (column-major order, as
        ``ca.SX.sym`` lays them out).
    constants : {"exact", "decimal"}
        How CasADi doubles become rationals (see :func:`exact_rational`).

    Returns
    -------
    list of sympy.Matrix
        One matrix per output, of the output's shape; structural zeros are ``0``.
    """
    if not isinstance(f, ca.Function) or not f.is_a("SXFunction"):
        raise ConversionError("f must be a casadi SX Function (built from ca.SX expressions)")
    if len(symbols) != f.n_in():
        raise ConversionError(
            f"symbols must give one sequence per input: {f.n_in()} inputs, got {len(symbols)}"
        )
    for i, names in enumerate(symbols):
        if len(names) != f.nnz_in(i):
            raise ConversionError(
                f"symbols[{i}] must have {f.nnz_in(i)} entries (nonzeros of input "
                f"{f.name_in(i)!r}), got {len(names)}"
            )
    exact_rational(0.0, constants)  # validates ``constants``
    work: dict[int, sympy.Expr] = {}
    outs: list[dict[int, sympy.Expr]] = [{} for _ in range(f.n_out())]
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        res = f.instruction_output(k)
        if op == ca.OP_CONST:
            work[res[0]] = exact_rational(f.instruction_constant(k), constants)
        elif op == ca.OP_INPUT:
            work[res[0]] = symbols[ins[0]][ins[1]]
        elif op == ca.OP_OUTPUT:
            outs[res[0]][res[1]] = work[ins[0]]
        elif op == ca.OP_PARAMETER:
            raise ConversionError("free variables are not supported: pass them as inputs")
        elif op in _UNARY:
            work[res[0]] = _UNARY[op](work[ins[0]])
        elif op in _BINARY:
            work[res[0]] = _BINARY[op](work[ins[0]], work[ins[1]])
        else:
            raise ConversionError(
                f"unsupported CasADi operation {_OP_NAMES.get(op, op)} in function {f.name()!r}"
            )
    result = []
    for i, nz in enumerate(outs):
        sp = f.sparsity_out(i)
        mat = sympy.zeros(sp.size1(), sp.size2())
        rows, cols = sp.get_triplet()
        for j, (r, c) in enumerate(zip(rows, cols)):
            mat[r, c] = nz.get(j, sympy.Integer(0))
        result.append(mat)
    return result


def to_sympy(
    expr: ca.SX,
    inputs: Sequence[ca.SX] | Mapping[str, ca.SX],
    symbols: Sequence[Sequence[sympy.Symbol]] | None = None,
    constants: str = "exact",
) -> sympy.Matrix:
    """Translate an SX expression over symbolic ``inputs`` into a sympy matrix.

    Parameters
    ----------
    expr : casadi.SX
        Expression (any shape) whose free symbols all appear in ``inputs``.
    inputs : sequence of casadi.SX, or mapping name -> casadi.SX
        Purely symbolic SX vectors (``ca.SX.sym``).  With a mapping and no
        ``symbols``, input ``name`` of length ``n`` gives sympy symbols ``name``
        (``n == 1``) or ``name_0 .. name_{n-1}``; with a sequence and no ``symbols``
        the CasADi names of the scalar symbols are used.
    symbols : sequence of sequences of sympy.Symbol, optional
        Explicit sympy symbols, one per element of each input.
    constants : {"exact", "decimal"}
        See :func:`exact_rational`.

    Returns
    -------
    sympy.Matrix
        Same shape as ``expr``.
    """
    if isinstance(expr, (int, float)):
        expr = ca.SX(expr)
    if not isinstance(expr, ca.SX):
        raise ConversionError(f"expr must be a casadi.SX expression, got {type(expr).__name__}")
    if isinstance(inputs, Mapping):
        names = list(inputs)
        vectors = [inputs[n] for n in names]
        default = [
            [sympy.Symbol(n)] if v.numel() == 1 else
            [sympy.Symbol(f"{n}_{j}") for j in range(v.numel())]
            for n, v in zip(names, vectors)
        ]
    else:
        vectors = list(inputs)
        default = [[sympy.Symbol(str(v.nz[j])) for j in range(v.nnz())] for v in vectors]
    for i, v in enumerate(vectors):
        if not isinstance(v, ca.SX) or not v.is_valid_input():
            raise ConversionError(f"inputs[{i}] must be a purely symbolic casadi.SX (ca.SX.sym)")
    free = set(str(s) for s in ca.symvar(expr))
    given = set(str(v.nz[j]) for v in vectors for j in range(v.nnz()))
    missing = sorted(free - given)
    if missing:
        raise ConversionError(f"expr has free symbols not in inputs: {', '.join(missing)}")
    try:
        f = ca.Function("to_sympy", vectors, [expr])
    except RuntimeError as err:  # pragma: no cover - free variables caught above
        raise ConversionError(f"cannot build a Function from expr: {err}") from None
    return function_to_sympy(f, default if symbols is None else symbols, constants)[0]


def is_polynomial_in(expr: sympy.Expr, gens: Sequence[sympy.Symbol]) -> bool:
    """Whether ``expr`` is a polynomial in ``gens`` (other symbols may appear anywhere
    that does not involve ``gens``, e.g. in denominators)."""
    return bool(sympy.sympify(expr).is_polynomial(*gens))


def as_poly(
    expr: sympy.Expr,
    gens: Sequence[sympy.Symbol],
    domain: str | None = None,
) -> sympy.Poly:
    """Expand ``expr`` into a polynomial in ``gens`` with exact coefficients.

    Parameters
    ----------
    expr : sympy.Expr
        Polynomial in ``gens``; coefficients may be rational functions of other symbols.
    gens : sequence of sympy.Symbol
        The polynomial variables (typically the state).
    domain : str, optional
        sympy domain; by default ``QQ`` when only ``gens`` appear, else the fraction
        field of the other symbols (``QQ(M, k, ...)``).

    Raises
    ------
    ConversionError
        If ``expr`` is not a polynomial in ``gens`` (``sin``, ``sign``, ``Min``, a
        division by a state variable, ...).
    """
    expr = sympy.sympify(expr)
    if not is_polynomial_in(expr, gens):
        raise ConversionError(
            f"expression is not a polynomial in {', '.join(map(str, gens))}: "
            f"{sympy.sstr(expr)[:120]}"
        )
    others = sorted(expr.free_symbols - set(gens), key=str)
    if domain is None:
        domain = "QQ" if not others else "QQ(" + ",".join(map(str, others)) + ")"
    return sympy.Poly(sympy.expand(expr), *gens, domain=domain)


def poly_coefficients(
    expr: sympy.Expr, gens: Sequence[sympy.Symbol]
) -> dict[tuple[int, ...], sympy.Expr]:
    """Monomial exponents -> exact coefficient (``Rational`` or a rational function of
    the non-generator symbols), zero coefficients omitted."""
    poly = as_poly(expr, gens)
    return {monom: poly.domain.to_sympy(c) for monom, c in poly.rep.terms()}


def is_identically_zero(expr: sympy.Expr) -> bool:
    """Exact decision of ``expr == 0`` for a rational expression in all its symbols.

    The expression is brought over one common denominator and its numerator expanded;
    it is identically zero iff that polynomial has no term.  Raises
    :class:`ConversionError` for non-rational expressions (``sin``, ``sign``, ...), which
    this test cannot decide.
    """
    expr = sympy.sympify(expr)
    syms = sorted(expr.free_symbols, key=str)
    if syms and not expr.is_rational_function(*syms):
        raise ConversionError(
            f"not a rational expression, cannot decide == 0 exactly: {sympy.sstr(expr)[:120]}"
        )
    num, _ = sympy.fraction(sympy.together(expr))
    return sympy.expand(num) == 0


def lambdify_numeric(expr: sympy.Expr, symbols: Sequence[sympy.Symbol]) -> Callable[..., float]:
    """A float evaluator of a sympy expression (for cross-checks against CasADi)."""
    return sympy.lambdify(list(symbols), expr, modules=["math", "mpmath", "sympy"])


_NP_UNARY: dict[int, Callable[[np.ndarray], np.ndarray]] = {
    ca.OP_NEG: np.negative, ca.OP_SQ: np.square, ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_INV: lambda a: 1 / a, ca.OP_SQRT: np.sqrt, ca.OP_SIN: np.sin, ca.OP_COS: np.cos,
    ca.OP_TAN: np.tan, ca.OP_TANH: np.tanh, ca.OP_EXP: np.exp, ca.OP_LOG: np.log,
    ca.OP_FABS: np.abs, ca.OP_SIGN: np.sign, ca.OP_ASSIGN: lambda a: a,
    ca.OP_ASIN: np.arcsin, ca.OP_ACOS: np.arccos, ca.OP_ATAN: np.arctan,
    ca.OP_SINH: np.sinh, ca.OP_COSH: np.cosh, ca.OP_FLOOR: np.floor, ca.OP_CEIL: np.ceil,
}
_NP_BINARY: dict[int, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    ca.OP_ADD: np.add, ca.OP_SUB: np.subtract, ca.OP_MUL: np.multiply,
    ca.OP_DIV: np.divide, ca.OP_POW: np.power, ca.OP_CONSTPOW: np.power,
    ca.OP_FMIN: np.minimum, ca.OP_FMAX: np.maximum, ca.OP_ATAN2: np.arctan2,
    ca.OP_LT: lambda a, b: (a < b).astype(float), ca.OP_LE: lambda a, b: (a <= b).astype(float),
    ca.OP_EQ: lambda a, b: (a == b).astype(float), ca.OP_NE: lambda a, b: (a != b).astype(float),
    ca.OP_IF_ELSE_ZERO: lambda c, a: np.where(c != 0, a, 0.0),
}


def numpy_evaluator(f: ca.Function) -> Callable[..., list[np.ndarray]]:
    """A vectorised float evaluator of an SX ``Function`` (its instructions replayed on
    numpy arrays): ``ev(*inputs)`` with input ``i`` of shape ``(nnz_in(i), N)`` (or
    ``(nnz_in(i),)``, broadcast) returns one ``(nnz_out(j), N)`` array per output.

    Used to screen many candidate states at once (CasADi's ``map`` grows slowly with
    ``N``); results agree with ``f`` to rounding (tested)."""
    if not isinstance(f, ca.Function) or not f.is_a("SXFunction"):
        raise ConversionError("f must be a casadi SX Function (built from ca.SX expressions)")
    program = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op not in (ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT) and op not in _NP_UNARY \
                and op not in _NP_BINARY:
            raise ConversionError(f"unsupported CasADi operation {_OP_NAMES.get(op, op)}")
        const = f.instruction_constant(k) if op == ca.OP_CONST else 0.0
        program.append((op, f.instruction_input(k), f.instruction_output(k), const))
    n_out = [f.nnz_out(i) for i in range(f.n_out())]

    def evaluate(*inputs: np.ndarray) -> list[np.ndarray]:
        arrays = [np.asarray(a, dtype=float) for a in inputs]
        arrays = [a.reshape(-1, 1) if a.ndim == 1 else a for a in arrays]
        width = max(a.shape[1] for a in arrays)
        work: dict[int, np.ndarray] = {}
        outs = [np.zeros((n, width)) for n in n_out]
        for op, ins, res, const in program:
            if op == ca.OP_CONST:
                work[res[0]] = np.full(width, const)
            elif op == ca.OP_INPUT:
                work[res[0]] = np.broadcast_to(arrays[ins[0]][ins[1]], (width,))
            elif op == ca.OP_OUTPUT:
                outs[res[0]][res[1]] = work[ins[0]]
            elif op in _NP_UNARY:
                work[res[0]] = _NP_UNARY[op](work[ins[0]])
            else:
                work[res[0]] = _NP_BINARY[op](work[ins[0]], work[ins[1]])
        return outs

    return evaluate


Exact: TypeAlias = Any  # a Fraction, or an mpmath.mpf once a transcendental op occurred


def _mp(a: Exact) -> mpmath.mpf:
    return mpmath.mpf(a.numerator) / a.denominator if isinstance(a, Fraction) else a


def _exact_pow(a: Exact, b: Exact) -> Exact:
    if isinstance(a, Fraction) and isinstance(b, Fraction) and b.denominator == 1:
        return a ** int(b)
    return _mp(a) ** _mp(b)


def _select(cond: bool) -> Fraction:
    return Fraction(1) if cond else Fraction(0)


_EX_UNARY: dict[int, Callable[[Exact], Exact]] = {
    ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a * a, ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_INV: lambda a: 1 / a, ca.OP_ASSIGN: lambda a: a, ca.OP_FABS: abs,
    ca.OP_SIGN: lambda a: Fraction((a > 0) - (a < 0)),
    ca.OP_SQRT: lambda a: mpmath.sqrt(_mp(a)), ca.OP_SIN: lambda a: mpmath.sin(_mp(a)),
    ca.OP_COS: lambda a: mpmath.cos(_mp(a)), ca.OP_TAN: lambda a: mpmath.tan(_mp(a)),
    ca.OP_TANH: lambda a: mpmath.tanh(_mp(a)), ca.OP_EXP: lambda a: mpmath.exp(_mp(a)),
    ca.OP_LOG: lambda a: mpmath.log(_mp(a)),
}
def _mixed(fn: Callable[[Exact, Exact], Exact]) -> Callable[[Exact, Exact], Exact]:
    """``fn`` on two Fractions, or on both converted to mpmath when either is not one
    (Fraction and mpf do not mix)."""
    def apply(a: Exact, b: Exact) -> Exact:
        if isinstance(a, Fraction) and isinstance(b, Fraction):
            return fn(a, b)
        return fn(_mp(a), _mp(b))
    return apply


_EX_RAW: dict[int, Callable[[Exact, Exact], Exact]] = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b, ca.OP_DIV: lambda a, b: a / b,
    ca.OP_POW: _exact_pow, ca.OP_CONSTPOW: _exact_pow, ca.OP_FMIN: min, ca.OP_FMAX: max,
    ca.OP_LT: lambda a, b: _select(a < b), ca.OP_LE: lambda a, b: _select(a <= b),
    ca.OP_EQ: lambda a, b: _select(a == b), ca.OP_NE: lambda a, b: _select(a != b),
    ca.OP_IF_ELSE_ZERO: lambda c, a: a if c != 0 else Fraction(0),
}
_EX_BINARY = {op: _mixed(fn) for op, fn in _EX_RAW.items()}


def exact_evaluator(f: ca.Function, digits: int = 50) -> Callable[..., list[list[Exact]]]:
    """Evaluate an SX ``Function`` in exact rational arithmetic at rational inputs.

    The instructions are replayed on :class:`fractions.Fraction` (CasADi constants as the
    exact binary fractions they are), so a polynomial or rational graph gives the exact
    rational value; a transcendental op (``sin``, ``sqrt``, ...) switches that branch of
    the computation to ``mpmath`` with ``digits`` significant digits.  ``ev(*inputs)``
    takes one sequence of ``Fraction`` (or int) per input and returns the nonzeros of
    each output.  This is how a counterexample is verified without trusting floats."""
    if not isinstance(f, ca.Function) or not f.is_a("SXFunction"):
        raise ConversionError("f must be a casadi SX Function (built from ca.SX expressions)")
    program = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op not in (ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT) and op not in _EX_UNARY \
                and op not in _EX_BINARY:
            raise ConversionError(f"unsupported CasADi operation {_OP_NAMES.get(op, op)}")
        const = Fraction(f.instruction_constant(k)) if op == ca.OP_CONST else Fraction(0)
        program.append((op, f.instruction_input(k), f.instruction_output(k), const))
    n_out = [f.nnz_out(i) for i in range(f.n_out())]

    def evaluate(*inputs: Sequence[Fraction | int]) -> list[list[Exact]]:
        with mpmath.workdps(digits):
            work: dict[int, Exact] = {}
            outs: list[list[Exact]] = [[Fraction(0)] * n for n in n_out]
            for op, ins, res, const in program:
                if op == ca.OP_CONST:
                    work[res[0]] = const
                elif op == ca.OP_INPUT:
                    work[res[0]] = Fraction(inputs[ins[0]][ins[1]])
                elif op == ca.OP_OUTPUT:
                    outs[res[0]][res[1]] = work[ins[0]]
                elif op in _EX_UNARY:
                    work[res[0]] = _EX_UNARY[op](work[ins[0]])
                else:
                    work[res[0]] = _EX_BINARY[op](work[ins[0]], work[ins[1]])
            return outs

    return evaluate
