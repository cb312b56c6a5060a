"""C for interval and Taylor-series evaluation of a CasADi SX function.

The instruction list of an SX ``Function`` (the one :mod:`certify.symbolic.tape` reads)
is rewritten in single-assignment form: every operation gets a node of its own (CasADi
reuses work slots, but Taylor-mode differentiation needs every node's whole series), and
the C function ``<name>_coef(k, W, K, P)`` computes coefficient ``k`` of every node from
the coefficients ``<= k`` of its arguments (:file:`c/shr_series.h`).  ``k = 0`` is the
interval evaluation of the function.

Constants are written as C hexadecimal literals (``float.hex``), so the C constant is
exactly the graph's double.  Operations are the smooth ones of
:data:`certify.region.tape.BALL_TABLE` except ``tan`` and ``atan`` (not built here):
integer powers become chains of squares and products, other powers ``exp(b log a)``
(the identity :mod:`certify.region.tape` uses), ``sin``/``cos`` and ``tanh`` carry a
companion series (``cos``/``sin``, ``1 - tanh^2``).  Non-smooth or discrete operations
(``fabs``, ``sign``, comparisons, ``if_else``) are refused, as in the ball tapes.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import casadi as ca

from certify.symbolic.tape import op_name

__all__ = ["CodegenError", "FieldSource", "field_source", "function_source"]


class CodegenError(ValueError):
    """A CasADi function that cannot be compiled to rigorous interval C."""


_BINARY = {ca.OP_ADD: "shs_add", ca.OP_SUB: "shs_sub", ca.OP_MUL: "shs_mul",
           ca.OP_DIV: "shs_div"}
_UNARY = {ca.OP_NEG: "shs_neg", ca.OP_TWICE: "shs_twice", ca.OP_SQ: "shs_sq",
          ca.OP_INV: "shs_inv", ca.OP_SQRT: "shs_sqrt", ca.OP_EXP: "shs_exp",
          ca.OP_LOG: "shs_log"}
_PAIRED = {ca.OP_SIN, ca.OP_COS, ca.OP_TANH}
_POW = {ca.OP_POW, ca.OP_CONSTPOW}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class FieldSource:
    """The generated C of one vector field ``f(x, p)`` (``x`` of size ``nx``) or of one
    function evaluated on intervals (:func:`function_source`)."""

    name: str
    nx: int
    np: int
    nodes: int
    source: str
    nout: int  # the outputs' total size (nx for a vector field)


class _Builder:
    def __init__(self, name: str, nx: int, npar: int) -> None:
        self.name = name
        self.nodes = nx + npar
        self.lines = [f"  shs_const(R({nx + j}), P[{j}], k);" for j in range(npar)]
        self.const: dict[int, float] = {}
        #: the nodes constant in time (parameters, constants and operations on them only)
        self.timeless: set[int] = set(range(nx, nx + npar))

    def new(self) -> int:
        self.nodes += 1
        return self.nodes - 1

    def constant(self, c: float) -> int:
        if not math.isfinite(c):
            raise CodegenError(f"{self.name}: the constant {c!r} is not finite")
        i = self.new()
        self.const[i] = c
        self.timeless.add(i)
        self.lines.append(f"  shs_const(R({i}), shr_pt({c.hex()}), k);")
        return i

    def _emit(self, call: str, nodes: tuple[int, ...], args: tuple[int, ...]) -> None:
        """``call`` (C with ``{k}`` for the coefficient index) computes ``nodes`` from
        ``args``.  Nodes of time-constant arguments only are constant in time: their
        coefficients above 0 are exactly 0, so only coefficient 0 is computed."""
        if all(a in self.timeless for a in args):
            self.timeless.update(nodes)
            zero = " ".join(f"R({i})[k] = shr_zero();" for i in nodes)
            self.lines.append(f"  if (k) {{ {zero} }} else {call.format(k='0')}")
        else:
            self.lines.append(f"  {call.format(k='k')}")

    def unary(self, fn: str, a: int) -> int:
        i = self.new()
        self._emit(f"{fn}(R({i}), R({a}), {{k}});", (i,), (a,))
        return i

    def binary(self, fn: str, a: int, b: int) -> int:
        """``fn(a, b)``; a product with a time-constant factor is ``u_0 v_k`` and a
        quotient by a time-constant divisor ``u_k / v_0`` (the Cauchy sums' other terms
        are products with exact zeros)."""
        i = self.new()
        if fn == "shs_mul" and (a in self.timeless) != (b in self.timeless):
            c, v = (a, b) if a in self.timeless else (b, a)
            self.lines.append(f"  shs_mul_timeless(R({i}), R({c}), R({v}), k);")
        elif fn == "shs_div" and b in self.timeless and a not in self.timeless:
            self.lines.append(f"  shs_div_timeless(R({i}), R({a}), R({b}), k);")
        else:
            self._emit(f"{fn}(R({i}), R({a}), R({b}), {{k}});", (i,), (a, b))
        return i

    def paired(self, op: int, a: int) -> int:
        i, aux = self.new(), self.new()
        if op == ca.OP_TANH:
            self._emit(f"shs_tanh(R({i}), R({aux}), R({a}), {{k}});", (i, aux), (a,))
        elif op == ca.OP_SIN:
            self._emit(f"shs_sincos(R({i}), R({aux}), R({a}), {{k}});", (i, aux), (a,))
        else:
            self._emit(f"shs_sincos(R({aux}), R({i}), R({a}), {{k}});", (i, aux), (a,))
        return i

    def ipow(self, a: int, n: int) -> int:
        if n == 0:
            return self.constant(1.0)
        if n < 0:
            return self.unary("shs_inv", self.ipow(a, -n))
        if n == 1:
            return a
        if n % 2 == 0:
            return self.unary("shs_sq", self.ipow(a, n // 2))
        return self.binary("shs_mul", a, self.ipow(a, n - 1))

    def power(self, a: int, b: int) -> int:
        c = self.const.get(b)
        if c is not None and float(c).is_integer() and abs(c) <= 64:
            return self.ipow(a, int(c))
        # a^b = exp(b log a) for a > 0 (log refuses a <= 0 with a non-finite enclosure)
        return self.unary("shs_exp", self.binary("shs_mul", b, self.unary("shs_log", a)))


def field_source(f: ca.Function, name: str | None = None) -> FieldSource:
    """The C of the vector field ``f: (x[, p]) -> xdot`` (an SX function whose single
    dense output has the size of ``x``).  Raises :class:`CodegenError` naming the first
    operation or shape that cannot be compiled."""
    cname = _check(f, name)
    if f.n_in() not in (1, 2) or f.n_out() != 1:
        raise CodegenError(f"{cname}: expected f(x) or f(x, p) with one output, got "
                           f"{f.n_in()} inputs and {f.n_out()} outputs")
    nx = f.nnz_in(0)
    npar = f.nnz_in(1) if f.n_in() == 2 else 0
    if f.numel_out(0) != nx or f.nnz_out(0) != nx:
        raise CodegenError(f"{cname}: the output must be dense of the size of x ({nx}), got "
                           f"{f.nnz_out(0)} nonzeros of {f.numel_out(0)}")
    return _source(f, cname, [0, nx], nx, npar)


def function_source(f: ca.Function, name: str | None = None) -> FieldSource:
    """The C of any SX function with dense outputs, for interval evaluation: its inputs
    concatenated are the field's ``x`` (``nx`` their total size, no ``p``), its outputs
    concatenated the field's outputs (``nout``)."""
    cname = _check(f, name)
    for i in range(f.n_out()):
        if f.nnz_out(i) != f.numel_out(i):
            raise CodegenError(f"{cname}: output {i} is sparse; densify it first")
    sizes = [f.nnz_in(i) for i in range(f.n_in())]
    offsets = [sum(sizes[:i]) for i in range(len(sizes))]
    return _source(f, cname, offsets, sum(sizes), 0)


def _check(f: ca.Function, name: str | None) -> str:
    if not isinstance(f, ca.Function) or not f.is_a("SXFunction"):
        raise CodegenError("f must be a casadi SX Function (built from ca.SX expressions)")
    cname = name or f.name()
    if not _NAME.match(cname):
        raise CodegenError(f"{cname!r} is not a C identifier")
    return cname


def _source(f: ca.Function, cname: str, in_offsets: list[int], nx: int,
            npar: int) -> FieldSource:
    """``in_offsets[i]``: the node of nonzero 0 of input ``i`` (state nodes ``< nx``,
    parameter nodes ``nx .. nx + npar - 1``)."""
    b = _Builder(cname, nx, npar)
    out_sizes = [f.nnz_out(i) for i in range(f.n_out())]
    out_offsets = [sum(out_sizes[:i]) for i in range(len(out_sizes))]
    nout = sum(out_sizes)
    slot: dict[int, int] = {}
    out = [-1] * nout
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, res = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_CONST:
            slot[res[0]] = b.constant(float(f.instruction_constant(k)))
        elif op == ca.OP_INPUT:
            slot[res[0]] = in_offsets[ins[0]] + ins[1]
        elif op == ca.OP_OUTPUT:
            out[out_offsets[res[0]] + res[1]] = slot[ins[0]]
        elif op == ca.OP_ASSIGN:
            slot[res[0]] = slot[ins[0]]
        elif op in _BINARY:
            slot[res[0]] = b.binary(_BINARY[op], slot[ins[0]], slot[ins[1]])
        elif op in _UNARY:
            slot[res[0]] = b.unary(_UNARY[op], slot[ins[0]])
        elif op in _PAIRED:
            slot[res[0]] = b.paired(op, slot[ins[0]])
        elif op in _POW:
            slot[res[0]] = b.power(slot[ins[0]], slot[ins[1]])
        elif op == ca.OP_PARAMETER:
            raise CodegenError(f"{cname}: free variables are not supported: pass them as inputs")
        else:
            raise CodegenError(f"{cname}: unsupported CasADi operation {op_name(op)} "
                               "(the compiled enclosures need smooth operations)")
    zero = None
    for j in range(nout):
        if out[j] < 0:  # a structural zero
            zero = b.constant(0.0) if zero is None else zero
            out[j] = zero
    ints = ", ".join
    src = "\n".join([
        f"/* {cname}: interval Taylor coefficients of a CasADi function (generated) */",
        f"static const int {cname}_xin[] = {{{ints(str(j) for j in range(nx)) or '0'}}};",
        f"static const int {cname}_out[] = {{{ints(str(j) for j in out) or '0'}}};",
        f"static void {cname}_coef(int k, shr_iv *W, int K, const shr_iv *P) {{",
        "  (void)k; (void)W; (void)K; (void)P;",
        "#define R(i) (W + (size_t)(i) * K)",
        *b.lines,
        "#undef R",
        "}",
        f"static const shr_field {cname}_field = {{{b.nodes}, {nx}, {npar}, {nout}, "
        f"{cname}_xin, {cname}_out, {cname}_coef}};",
        f"SHR_API const shr_field *{cname}_get(void) {{ return &{cname}_field; }}",
        ""])
    return FieldSource(cname, nx, npar, b.nodes, src, nout)
