"""Compiled rigorous enclosures: CasADi SX graphs as outward-rounded interval C.

:func:`field_source` writes C that evaluates a vector field ``f(x, p)`` (the same
CasADi graph the ball tapes of :mod:`certify.region.tape` replay) on intervals and on
truncated Taylor series with interval coefficients; :func:`compile_field` compiles it
(gcc, cached) and :meth:`CompiledField.step` makes a validated Taylor step with the
contract of :func:`certify.region.taylor.validated_step`;
:func:`certify.region.compiled.flow.advance` is :func:`certify.region.flow.advance` on
those steps, and :func:`compile_tapes` gives any SX function (guards, Jacobians) the
call of a ball tape, evaluated in C.

Why the arithmetic is sound
---------------------------
The number system is the interval ``[lo, hi]`` of two IEEE-754 binary64 doubles; an
interval is *valid* for a real quantity when ``lo <= value <= hi``.  Every C function
of ``c/shr_ivl.h`` maps valid intervals to a valid interval of its result:

* **+ - * / and sqrt.**  IEEE-754 defines these as correctly rounded: in the rounding
  mode toward +inf a result is the least double ``>= `` the exact value.  Every
  exported entry point sets ``FE_UPWARD`` (``fesetround``), calls a ``noipa`` work
  function (the compiler may not move its operations across the switch) and restores
  the caller's mode.  Upper bounds are computed directly; a lower bound is
  ``-RU((-a) op b)`` = ``RD(a op b)`` (negation is exact), with the negated operand and
  result passed through an empty ``asm`` barrier so the compiler cannot fold the
  negations away.  Products and quotients take the min/max over the endpoint
  combinations (the extremes of a bilinear / monotone function on a box; a product
  computes only the two that the endpoints' signs make the extremes, the four where
  both factors hold 0 inside: rounding is monotone, so the rounded extreme is the
  extreme of the rounded products); a divisor
  interval containing 0 gives ``[-inf, inf]``; a NaN bound (``0 * inf``) widens to
  ``[-inf, inf]``.  ``sqrt``: ``RU(sqrt x)`` is one correctly rounded instruction and
  ``RD(sqrt x) >= pred(RU(sqrt x))``.  The code is compiled with
  ``-frounding-math -fno-fast-math -ffp-contract=off -fexcess-precision=standard``
  and refuses to build where ``FLT_EVAL_METHOD != 0`` (x87 double rounding); a load-
  time self test checks that ``RD(1/3) < RU(1/3)`` and ``RU(1 + 2^-60) > 1 =
  RD(1 + 2^-60)`` in the built library.
* **exp, log, tanh, sin, cos** use no libm result, only the operations above and the
  exact ``frexp``, ``floor``, ``fmod`` (of integers), ``nextafter`` and ``ldexp(1, k)``
  (a power of two in the normal range).  For one double ``x``:

  - ``exp x = 2^k e^r``, ``r = x - k ln 2`` computed as an interval from
    ``ln 2 in L1 + [L2lo, L2hi]`` (``k`` any integer: it only affects accuracy);
    ``e^r`` is the degree-20 Taylor polynomial in interval arithmetic plus the Lagrange
    remainder ``|e^xi r^21 / 21!| <= 2 rho^21 / 21!`` for ``|r| <= rho <= 0.5``; the
    product with ``2^k`` is two correctly rounded multiplications by powers of two
    (overflow rounds up to ``+inf`` and down to ``DBL_MAX``; underflow is rounded
    outward).  Beyond ``x > 710`` the result is ``[DBL_MAX, inf]``, below ``x < -746``
    ``[0, 2^-1074]``.
  - ``log x = e ln 2 + 2 atanh(s)``, ``x = m 2^e`` exactly with ``m`` in
    ``[0.707, 1.414)``, ``s = (m - 1)/(m + 1)`` in interval arithmetic (``|s| <=
    0.172``), ``atanh s = s sum_j s^(2j) / (2j+1)``, 17 terms, plus the tail bound
    ``|s| rho^34 / (1 - rho^2)``.
  - ``tanh x`` (odd): for ``0 <= x < 0.5``, ``E / (E + 2)`` with ``E = e^(2x) - 1``
    from its Taylor polynomial (degree 24, remainder ``3 |2x|^25 / 25!``), increasing
    in ``E``; for ``x >= 0.5``, ``1 - 2 / (e^(2x) + 1)``.
  - ``sin x, cos x`` for ``|x| <= 2^20``: ``r = x - k pi/2`` as an interval from
    ``pi/2 in P1 + [P2lo, P2hi]``, Taylor polynomials of degree 27 / 26 with the
    Lagrange remainders ``rho^29 / 29!``, ``rho^28 / 28!`` (``|r| <= rho <= 1``), then
    the quadrant ``k mod 4``.  Larger ``|x|``: ``[-1, 1]``.

  The constants ``L1, L2, P1, P2, pi`` and the tables ``1/k!``, ``1/(2k+1)`` are
  intervals: the tables are built by interval division at start-up, the constants are
  hexadecimal literals whose brackets are checked exactly against arb
  (``tests/test_region_compiled_arith.py``).  On an interval argument the monotone
  functions (exp, log, tanh) take the lower bound at the lower end and the upper
  bound at the upper end.  ``sin``/``cos`` on ``[a, b]`` (``b - a <= 6``, else
  ``[-1, 1]``) are the hull of the values at ``a`` and ``b`` and of ``+-1`` at every
  critical point ``c + j pi`` that the interval bracket ``[(a - c)/pi, (b - c)/pi]``
  of ``j`` admits (between critical points the function is monotone).  ``sqrt`` and
  ``log`` of an interval reaching below 0 are NaN, which every consumer treats as
  "not finite": a step on such a set fails.
* **Taylor series** (``c/shr_series.h``): coefficient ``k`` of each node is computed
  from the recurrences of the automatic Taylor method (products by the Cauchy sum,
  ``u/v``, ``exp``, ``log``, ``sqrt``, ``sin``/``cos`` as a pair, ``tanh`` with
  ``1 - tanh^2``), each an exact identity of power series evaluated in the interval
  arithmetic above, so each coefficient interval contains the true coefficient.  A
  node that depends on parameters and constants only is constant in time: its
  coefficients above 0 are exactly 0 and are set so, and a product with it (a quotient
  by it) is ``c_0 v_k`` (``v_k / c_0``), the Cauchy sum without its zero terms.
* **The validated step** (``c/shr_step.h``) is the Picard-Lindeloef test ``X + [0, h]
  f(B)`` strictly inside ``B`` (checked on the computed intervals) and the Lagrange
  form ``x(s) in sum_k x_k(X) s^k + x_{p+1}(B) s^{p+1}``, as in
  :mod:`certify.region.taylor`.

The tests compare thousands of random operations (tiny, huge, near cancellation, exp
near overflow, tanh near 0 and large, sin/cos near their extrema) with arb at 200 bits
and exact rationals, and the compiled enclosures of the hopper's and the zoo models'
flows with the arb tapes and with float trajectories.
"""

from .codegen import CodegenError, FieldSource, field_source, function_source
from .field import (
    CompiledField,
    CompiledStep,
    StepFailed,
    balls_of,
    compile_field,
    compile_vectorfield,
    intervals_of,
)
from .function import CompiledTape, compile_tapes
from .library import Library, compile_fields

__all__ = ["CodegenError", "FieldSource", "field_source", "function_source", "CompiledField",
           "CompiledStep", "StepFailed", "balls_of", "compile_field", "compile_vectorfield",
           "intervals_of", "CompiledTape", "compile_tapes", "Library", "compile_fields"]
