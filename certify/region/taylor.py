"""Validated Taylor steps of an ODE ``x' = f(x)`` in ball arithmetic.

One step from a set ``X`` (a ball vector) over ``[0, h]``:

1. Taylor coefficients ``x_k(X)``, ``k <= p``, of the solution through every point of
   ``X``: Picard iteration on truncated power series (``x <- x0 + int f(x)`` gains one
   correct order per pass), each pass a replay of the CasADi tape on ``arb_series``.
2. An a priori enclosure ``B`` of ``x([0, h])`` for all starts in ``X``: a ball vector
   with ``X + [0, h] f(B)`` strictly inside ``B`` (Picard-Lindeloef: then the solution
   exists on ``[0, h]`` and stays in ``B``).
3. The Lagrange remainder: ``x(s) - sum_{k<=p} x_k s^k = x_{p+1}(x(xi)) s^{p+1}`` with
   ``x(xi)`` in ``B``, so it lies in ``x_{p+1}(B) [0, h^{p+1}]``.

For every start in ``X`` and every ``s`` in ``[0, h]`` the state is in
``sum_k x_k(X) s^k + x_{p+1}(B) s^{p+1}`` (:meth:`Step.at`).  The same code run on the
variational system ``(x, V)' = (f(x), Df(x) V)`` gives enclosures of the flow's
Jacobian (:mod:`certify.region.flow`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from .tape import Tape

__all__ = ["Step", "series_coefficients", "a_priori", "validated_step", "StepError"]


class StepError(RuntimeError):
    """No validated step could be made (no a priori enclosure, or a non-finite ball)."""


def series_coefficients(tape: Tape, x0: Sequence[Any], params: Sequence[Any],
                        order: int) -> list[list[Any]]:
    """Taylor coefficients ``[x_0, ..., x_order]`` (each a list over components) of the
    solution of ``x' = tape(x, params)`` through the ball vector ``x0``."""
    from flint import arb_series, ctx

    if ctx.cap < order + 2:  # python-flint truncates every series at ctx.cap terms
        ctx.cap = order + 2
    n = len(x0)
    xs = [arb_series([c], prec=1) for c in x0]
    for m in range(order):
        zero = arb_series([], prec=m + 1)
        fx = tape([s if s.prec == m + 1 else arb_series(s.coeffs(), prec=m + 1) for s in xs],
                  params, zero=zero)[0]
        xs = []
        for i in range(n):
            fi = fx[i]
            if not isinstance(fi, arb_series):  # a constant component (e.g. -g)
                fi = arb_series([fi], prec=m + 1)
            xs.append(x0[i] + arb_series(fi.coeffs(), prec=m + 1).integral())
    out = []
    for k in range(order + 1):
        row = []
        for s in xs:
            c = s.coeffs()
            row.append(c[k] if k < len(c) else x0[0] * 0)
        out.append(row)
    return out


def _hull(a: Any, b: Any) -> Any:
    return a.union(b)


def a_priori(tape: Tape, x0: Sequence[Any], params: Sequence[Any], h: Any,
             tries: int = 12) -> list[Any] | None:
    """A ball vector ``B`` with ``x0 + [0, h] f(B)`` strictly inside ``B`` (so the
    solution from every point of ``x0`` stays in ``B`` on ``[0, h]``), or ``None``."""
    from flint import arb

    span = arb(0).union(h)
    fx = tape(x0, params)[0]
    b = [x + span * fx_i for x, fx_i in zip(x0, fx)]
    for _ in range(tries):
        # inflate: 10% of the radius plus a tiny absolute term, so that containment can
        # become strict
        b = [arb(c.mid(), c.rad() * 1.1 + abs(c.mid()) * 1e-15 + 1e-30) for c in b]
        fb = tape(b, params)[0]
        new = [x + span * fb_i for x, fb_i in zip(x0, fb)]
        if all(not v.is_finite() for v in new[:1]) or any(not v.is_finite() for v in new):
            return None
        if all(bi.contains_interior(ni) for bi, ni in zip(b, new)):
            return b
        b = new
    return None


@dataclass(frozen=True)
class Step:
    """A validated Taylor step: coefficients through ``X``, remainder over ``B``."""

    h: Any  # arb: the step length (exact)
    coefficients: tuple[tuple[Any, ...], ...]  # x_k(X), k = 0..p
    remainder: tuple[Any, ...]  # x_{p+1}(B)
    enclosure: tuple[Any, ...]  # B: the states over [0, h]

    def at(self, s: Any) -> list[Any]:
        """Ball vector enclosing ``x(s)`` for every start in ``X``; ``s`` an arb inside
        ``[0, h]`` (a point or an interval)."""
        n = len(self.remainder)
        # x(s) = sum_k x_k s^k + x_{p+1}(B) s^{p+1}: _horner multiplies the remainder by
        # s once more than the last coefficient (passing remainder * s made the
        # enclosure too small by a factor s: a false certificate at low order)
        return [_horner([row[i] for row in self.coefficients], self.remainder[i], s)
                for i in range(n)]


def _horner(coeffs: Sequence[Any], rem: Any, s: Any) -> Any:
    acc = rem
    for c in reversed(coeffs):
        acc = acc * s + c
    return acc


def _coefficients(tape: Tape, x0: Sequence[Any], params: Sequence[Any], order: int
                  ) -> list[list[Any]] | None:
    """:func:`series_coefficients`, or ``None`` where a quotient's denominator series
    has a leading ball containing 0 (python-flint's ``ValueError``)."""
    try:
        return series_coefficients(tape, x0, params, order)
    except ValueError as exc:
        if "denominator" not in str(exc):
            raise
        return None


def validated_step(tape: Tape, x0: Sequence[Any], params: Sequence[Any], h: float,
                   order: int, min_h: float = 1e-9) -> Step:
    """A :class:`Step` of length at most ``h`` (halved until an a priori enclosure
    exists).  Raises :class:`StepError` below ``min_h``."""
    from flint import arb

    coeffs = _coefficients(tape, x0, params, order)
    if coeffs is None:
        raise StepError(f"{tape.name}: a Taylor coefficient of the set divides by a ball "
                        "containing 0 (the set is too wide for its law)")
    while h >= min_h:
        ha = arb(h)
        b = a_priori(tape, x0, params, ha)
        over_b = None if b is None else _coefficients(tape, b, params, order + 1)
        if b is not None and over_b is not None:  # else a shorter step: no a priori box,
            # or a quotient over it divides by a ball containing 0
            rem = over_b[order + 1]
            if all(r.is_finite() for r in rem):
                return Step(ha, tuple(tuple(r) for r in coeffs), tuple(rem), tuple(b))
        h *= 0.5
    raise StepError(f"{tape.name}: no a priori enclosure down to a step of {min_h:g}")
