"""A vector field compiled to interval C, and its validated Taylor steps.

:func:`compile_field` turns an SX function ``f(x, p) -> xdot`` into a
:class:`CompiledField`; :meth:`CompiledField.step` has the contract of
:func:`certify.region.taylor.validated_step`: Taylor coefficients ``x_k(X)``
(``k <= order``) through the box ``X``, an a priori enclosure ``B`` of every solution
from ``X`` over ``[0, h]`` (``X + [0, h] f(B)`` strictly inside ``B``; ``h`` halved on
failure), and the Lagrange remainder ``x_{order+1}(B)``, so for every start in ``X`` and
``s`` in ``[0, h]`` the state is in ``sum_k x_k(X) s^k + x_{order+1}(B) s^{order+1}``
(:meth:`CompiledStep.at`).  The Taylor coefficients are computed by the automatic
Taylor method (one pass over the graph per order) instead of Picard iteration on
series: the same coefficients, in ``O(order^2)`` instead of ``O(order^3)`` work.

Intervals cross the boundary as float arrays of shape ``(n, 2)`` (``lo, hi``);
:func:`intervals_of` and :func:`balls_of` convert from and to python-flint ``arb``
(outward, exactly: a double is an exact arb).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from typing import Any, Sequence

import casadi as ca
import numpy as np

from .codegen import CodegenError, field_source
from .library import Library, compile_fields

__all__ = ["BallStep", "CompiledField", "CompiledStep", "compile_field", "compile_vectorfield",
           "intervals_of", "balls_of", "StepFailed"]

_STATUS = {1: "no a priori enclosure down to the shortest step",
           2: "non-finite Taylor coefficients through the box",
           3: "invalid arguments", 4: "the rounding mode could not be set"}


class StepFailed(RuntimeError):
    """No validated step could be made (the message says why)."""


def _ptr(a: np.ndarray) -> int:
    return int(a.ctypes.data)


def intervals_of(balls: Sequence[Any]) -> np.ndarray:
    """``(n, 2)`` array of doubles ``[lo, hi]`` containing each ball (outward)."""
    from flint import arb

    out = np.empty((len(balls), 2))
    for i, x in enumerate(balls):
        if not isinstance(x, arb):
            x = arb(x)
        if not x.is_finite():
            out[i] = (-math.inf, math.inf)
            continue
        lo, hi = x.lower(), x.upper()
        flo, fhi = float(lo), float(hi)
        if arb(flo) > lo:
            flo = math.nextafter(flo, -math.inf)
        if arb(fhi) < hi:
            fhi = math.nextafter(fhi, math.inf)
        out[i] = (flo, fhi)
    return out


_WIDEN, _TINY = 1 + 2.0 ** -50, 2.0 ** -1074  # balls_of's radius bound


def balls_of(iv: np.ndarray) -> list[Any]:
    """Balls containing each interval row ``[lo, hi]`` of ``iv``.

    The ball is ``arb(m, r)`` with ``m`` the float midpoint (exact as a double) and
    ``r = fl(max(hi - m, m - lo)) (1 + 2^-50) + 2^-1074``: each subtraction is rounded to
    nearest (relative error <= 2^-53), so ``r`` bounds the exact half-width.  A point
    ``lo = hi`` is the exact ball ``arb(lo)``; a row with ``lo > hi`` (or an endpoint not
    finite) holds no interval and becomes ``nan``."""
    from flint import arb

    # a few dozen rows, so a Python loop (its doubles round to nearest, as numpy's do)
    out, isfinite = [], math.isfinite
    for lo, hi in np.asarray(iv, dtype=float).reshape(-1, 2).tolist():
        if lo == hi:  # a point stays an exact ball (0.5 lo + 0.5 lo is not lo if subnormal)
            mid, rad = lo, 0.0
        else:
            mid = 0.5 * lo + 0.5 * hi  # no overflow; any double is a valid centre
            up, down = hi - mid, mid - lo
            rad = (up if up >= down else down) * _WIDEN + _TINY
        ok = lo <= hi and isfinite(lo) and isfinite(hi) and isfinite(rad)
        out.append(arb(mid, rad) if ok else arb("nan"))
    return out


def _as_iv(x: Any, n: int, what: str) -> np.ndarray:
    a = np.ascontiguousarray(x, dtype=float)
    if a.shape == (n,):
        a = np.stack([a, a], axis=1)
    if a.shape != (n, 2):
        raise ValueError(f"{what}: expected {n} intervals as an array of shape ({n}, 2), "
                         f"got shape {a.shape}")
    if not (a[:, 0] <= a[:, 1]).all():  # false for a NaN bound too
        raise ValueError(f"{what}: every row must be an interval [lo, hi] with lo <= hi")
    return np.ascontiguousarray(a)


@dataclass(frozen=True)
class CompiledStep:
    """A validated Taylor step: coefficients through ``X``, remainder over ``B``."""

    h: float  # the step length (a double, exact)
    coefficients: np.ndarray  # (order + 1, n, 2): x_k(X)
    remainder: np.ndarray  # (n, 2): x_{order+1}(B)
    enclosure: np.ndarray  # (n, 2): B, the states over [0, h]
    library: Library

    @property
    def order(self) -> int:
        return self.coefficients.shape[0] - 1

    def at(self, s: Any) -> np.ndarray:
        """``(n, 2)`` intervals enclosing ``x(s)`` for every start in ``X`` and every
        ``s`` in ``S`` within ``[0, h]`` (``S`` a double or an interval ``(lo, hi)``
        meeting ``[0, h]``).  The step proves nothing outside ``[0, h]``, so ``S`` is
        cut to it: a ball of times ``arb(0).union(h)`` reaches below 0 by a rounding of
        its radius, and those instants are not times of this step."""
        pair = [float(s), float(s)] if np.ndim(s) == 0 else np.asarray(s, dtype=float)
        si = _as_iv(np.reshape(pair, (1, 2)), 1, "s")
        if si[0, 1] < 0.0 or si[0, 0] > self.h:
            raise ValueError(f"s must meet [0, h] = [0, {self.h!r}], got {si[0].tolist()}")
        si[0] = (max(si[0, 0], 0.0), min(si[0, 1], self.h))
        n = self.remainder.shape[0]
        out = np.empty((n, 2))
        self.library.dll.shr_at(n, self.order, _ptr(self.coefficients), _ptr(self.remainder),
                                _ptr(si), _ptr(out))
        return out

    def ball_step(self) -> "BallStep":
        """The step as :class:`certify.region.taylor.Step` sees it (``h``, remainder,
        enclosure and ``at`` in arb balls), evaluated in C: only results are converted."""
        return BallStep(self)

    def as_step(self) -> Any:
        """The same step as a :class:`certify.region.taylor.Step` of arb balls (each
        ball contains its interval, so every enclosure stays true)."""
        from flint import arb

        from certify.region.taylor import Step

        coeffs = tuple(tuple(balls_of(row)) for row in self.coefficients)
        return Step(arb(self.h), coeffs, tuple(balls_of(self.remainder)),
                    tuple(balls_of(self.enclosure)))


class _Rows(Sequence[tuple[Any, ...]]):
    """The coefficient rows as balls, each converted when read (the step-size rule
    only asks how many there are)."""

    def __init__(self, rows: np.ndarray) -> None:
        self._rows = rows

    def __len__(self) -> int:
        return len(self._rows)

    def __getitem__(self, k: Any) -> Any:
        if isinstance(k, slice):
            return [tuple(balls_of(r)) for r in self._rows[k]]
        return tuple(balls_of(self._rows[k]))


class BallStep:
    """A :class:`CompiledStep` with the interface of :class:`certify.region.taylor.Step`
    (what :class:`certify.region.flow.Advance` reads): ``at(s)`` takes an arb ``s``,
    encloses it outward in doubles, runs the Horner sum in C and returns balls
    containing the result intervals.  Coefficients are converted only when read."""

    def __init__(self, step: CompiledStep) -> None:
        from flint import arb

        self.step = step
        self.h = arb(step.h)
        self.remainder = tuple(balls_of(step.remainder))
        self.enclosure = tuple(balls_of(step.enclosure))
        self.coefficients = _Rows(step.coefficients)

    def at(self, s: Any) -> list[Any]:
        return balls_of(self.step.at(intervals_of([s])[0]))


class CompiledField:
    """An autonomous vector field ``f(x, p)`` compiled to interval C.

    Parameters
    ----------
    library : Library
        The loaded library holding the field.
    name : str
        The field's name in the library.
    """

    def __init__(self, library: Library, name: str) -> None:
        self.library = library
        self.name = name
        self._field = ctypes.c_void_p(library.fields[name])
        sizes = (ctypes.c_int * 4)()
        library.dll.shr_field_sizes(self._field, ctypes.addressof(sizes))
        self.nodes, self.nx, self.np, self.nout = (int(v) for v in sizes)

    def _params(self, p: Any) -> np.ndarray:
        if self.np == 0:
            return np.zeros((1, 2))
        return _as_iv(p, self.np, f"{self.name}: p")

    def eval(self, x: Any, p: Any = ()) -> np.ndarray:
        """``(nout, 2)`` intervals enclosing ``f`` over the box ``x`` and parameters
        ``p`` (arrays of shape ``(n, 2)``, or of points)."""
        xi, pi = _as_iv(x, self.nx, f"{self.name}: x"), self._params(p)
        out = np.empty((self.nout, 2))
        self._check(self.library.dll.shr_eval(self._field, _ptr(xi), _ptr(pi), _ptr(out)))
        return out

    def taylor(self, x: Any, p: Any, order: int) -> np.ndarray:
        """``(order + 1, nx, 2)``: the Taylor coefficients of the solution through every
        point of the box ``x``."""
        xi, pi = _as_iv(x, self.nx, f"{self.name}: x"), self._params(p)
        out = np.empty((order + 1, self.nx, 2))
        self._check(self.library.dll.shr_taylor(self._field, _ptr(xi), _ptr(pi), int(order),
                                                _ptr(out)))
        return out

    def step(self, x: Any, p: Any, h: float, order: int, min_h: float = 1e-9,
             tries: int = 12, max_width: float = math.inf) -> CompiledStep:
        """A :class:`CompiledStep` of length at most ``h`` (halved until an a priori
        enclosure of width at most ``max_width`` exists).  Raises :class:`StepFailed`."""
        if order < 1 or not h > 0 or not min_h > 0:
            raise ValueError(f"{self.name}: need order >= 1, h > 0 and min_h > 0, got "
                             f"order={order}, h={h!r}, min_h={min_h!r}")
        xi, pi = _as_iv(x, self.nx, f"{self.name}: x"), self._params(p)
        n = self.nx
        coeffs = np.empty((order + 1, n, 2))
        rem, encl = np.empty((n, 2)), np.empty((n, 2))
        h_out = np.zeros(1)
        status = self.library.dll.shr_step(self._field, _ptr(xi), _ptr(pi), int(order),
                                           float(h), float(min_h), int(tries),
                                           float(max_width), _ptr(h_out), _ptr(coeffs),
                                           _ptr(rem), _ptr(encl))
        if status:
            raise StepFailed(f"{self.name}: {_STATUS.get(status, f'status {status}')} "
                             f"(h = {h:g}, min_h = {min_h:g})")
        return CompiledStep(float(h_out[0]), coeffs, rem, encl, self.library)

    def _check(self, status: int) -> None:
        if status:
            raise StepFailed(f"{self.name}: {_STATUS.get(status, f'status {status}')}")


def compile_field(f: ca.Function, name: str | None = None) -> CompiledField:
    """The compiled field of the SX function ``f: (x[, p]) -> xdot``."""
    src = field_source(f, name)
    return CompiledField(compile_fields([src]), src.name)


def vectorfield_sources(field: Any) -> list[Any]:
    """The interval C of ``f`` and ``ext`` of a :class:`certify.region.flow.Vectorfield`
    (the same CasADi functions its ball tapes replay)."""
    fns = [field.f.tape.function, field.ext.tape.function]
    return [field_source(fn, _cname(fn.name())) for fn in fns]


def compile_vectorfield(field: Any) -> tuple[CompiledField, CompiledField]:
    """``(f, ext)`` compiled from a :class:`certify.region.flow.Vectorfield`, in one
    library."""
    srcs = vectorfield_sources(field)
    lib = compile_fields(srcs)
    return CompiledField(lib, srcs[0].name), CompiledField(lib, srcs[1].name)


def _cname(name: str) -> str:
    out = "".join(c if c.isalnum() or c == "_" else "_" for c in name)
    if not out or out[0].isdigit():
        out = "f_" + out
    if not out.isidentifier():
        raise CodegenError(f"cannot make a C name of {name!r}")
    return out
