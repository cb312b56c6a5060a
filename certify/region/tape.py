"""Replay a CasADi SX function in ball arithmetic (python-flint ``arb``, ``arb_series``).

A CasADi SX ``Function`` is a straight-line program over a work vector; the project's
one interpreter (:mod:`certify.symbolic.tape`) replays it with an operation table.
:data:`BALL_TABLE` is the table for python-flint, so :class:`Tape` evaluates it
with any arithmetic that has ``+ - * /`` and the elementary functions: ``arb`` balls
(a rigorous enclosure of the function over the balls given as inputs) or
``arb_series`` truncated power series with ball coefficients (Taylor-mode automatic
differentiation, used for the Taylor coefficients of an ODE solution).

Every CasADi constant is an IEEE double and becomes the exact ``arb`` of that double,
so the function evaluated is exactly the one CasADi evaluates in real arithmetic.
Non-smooth or discrete operations (``fabs``, ``sign``, comparisons, ``if_else``) are
refused: the enclosures here need smooth flows inside a mode.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import casadi as ca

from certify.symbolic.tape import ConversionError, OpTable
from certify.symbolic.tape import Tape as SymbolicTape

__all__ = ["Tape", "TapeError", "BALL_TABLE"]


class TapeError(ValueError):
    """A CasADi function that cannot be replayed in ball arithmetic."""


def _tanh(a: Any) -> Any:
    if hasattr(a, "tanh"):
        return a.tanh()
    # arb_series has no tanh: tanh(s) = 1 - 2 / (exp(2 s) + 1), exact as an identity
    return 1 - 2 / ((2 * a).exp() + 1)


def _pow(a: Any, b: Any) -> Any:
    n = _as_integer(b)
    if n is None:
        return (b * a.log()).exp()
    if n < 0:
        return 1 / _ipow(a, -n)
    return _ipow(a, n)


def _ipow(a: Any, n: int) -> Any:
    out = None
    base = a
    while n:
        if n & 1:
            out = base if out is None else out * base
        n >>= 1
        if n:
            base = base * base
    return a * 0 + 1 if out is None else out


def _as_integer(b: Any) -> int | None:
    from flint import arb

    if isinstance(b, (int, float)) and float(b).is_integer():
        return int(b)
    if isinstance(b, arb) and b.is_exact() and b.is_integer():
        return int(str(b.unique_fmpz()))
    return None


_UNARY: dict[int, Callable[[Any], Any]] = {
    ca.OP_NEG: lambda a: -a,
    ca.OP_SQ: lambda a: a * a,
    ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_INV: lambda a: 1 / a,
    ca.OP_SQRT: lambda a: a.sqrt(),
    ca.OP_SIN: lambda a: a.sin(),
    ca.OP_COS: lambda a: a.cos(),
    ca.OP_TAN: lambda a: a.tan(),
    ca.OP_TANH: _tanh,
    ca.OP_EXP: lambda a: a.exp(),
    ca.OP_LOG: lambda a: a.log(),
    ca.OP_ATAN: lambda a: a.atan(),
    ca.OP_ASSIGN: lambda a: a,
}

_BINARY: dict[int, Callable[[Any, Any], Any]] = {
    ca.OP_ADD: lambda a, b: a + b,
    ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b,
    ca.OP_POW: _pow,
    ca.OP_CONSTPOW: _pow,
}

#: CasADi's operations in ``arb`` balls and ``arb_series`` (smooth ops only).
BALL_TABLE = OpTable("arb balls", _UNARY, _BINARY)


class Tape:
    """A CasADi SX function replayed in ball arithmetic (on the project's one tape
    interpreter, :class:`certify.symbolic.tape.Tape`, with :data:`BALL_TABLE`).

    Parameters
    ----------
    f : casadi.Function
        An SX function with dense vector outputs.
    """

    def __init__(self, f: ca.Function) -> None:
        from flint import arb

        try:
            self.tape = SymbolicTape.of(f, BALL_TABLE)
        except ConversionError as exc:
            raise TapeError(f"{exc} (the enclosures need smooth flows)") from None
        self.name = f.name()
        self.function = f  # the CasADi function replayed (compiled in C by .compiled)
        self.n_in = tuple(f.nnz_in(i) for i in range(f.n_in()))
        self.n_out = tuple(f.nnz_out(i) for i in range(f.n_out()))
        for i in range(f.n_out()):
            if f.nnz_out(i) != f.numel_out(i):
                raise TapeError(f"{self.name}: output {i} is sparse; densify it first")
        # a CasADi constant is a double: its arb is exact; made once, not per replay
        self._constants = {c: arb(c) for op, _, _, c in self.tape.program if op == ca.OP_CONST}

    def __call__(self, *inputs: Sequence[Any], zero: Any = None) -> list[list[Any]]:
        """Evaluate on ``inputs`` (one sequence of balls or series per CasADi input).

        ``zero`` is the value of a structural zero in the outputs (default ``arb(0)``);
        give a zero series when evaluating on series.
        """
        from flint import arb

        if len(inputs) != len(self.n_in):
            raise TapeError(f"{self.name}: expected {len(self.n_in)} inputs, got {len(inputs)}")
        z = arb(0) if zero is None else zero
        outs: list[list[Any]] = [[z] * n for n in self.n_out]

        def store(i: int, j: int, v: Any) -> None:
            outs[i][j] = v

        self.tape.run(self._constants.__getitem__, lambda i, j: inputs[i][j], store)
        return outs
