"""Exact sparse multivariate polynomials over the rationals.

A polynomial in ``n`` variables is a map from exponent tuples (monomials) to
:class:`fractions.Fraction` coefficients; zero coefficients are never stored, so two
polynomials are equal exactly when their term maps are equal.  This is all the
algebra the exact re-check needs (sum, product, derivative, substitution), kept free
of floating point: a coefficient can only be built from ints, Fractions or decimal
strings, and a float is converted through its shortest round-trip decimal
(``0.1 -> 1/10``), never through its binary expansion.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable, Mapping, Sequence, Union

Monomial = tuple[int, ...]
Number = Union[int, Fraction]


def to_fraction(value: object) -> Fraction:
    """An exact rational from an int, Fraction, ``"p/q"`` / decimal string, or float.

    A float is read as its shortest round-trip decimal (``repr``), so the parameter
    ``9.81`` becomes ``981/100``; non-finite floats raise :class:`ValueError`.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got the bool {value!r}")
    if isinstance(value, (int, Fraction)):
        return Fraction(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"coefficient must be finite, got {value!r}")
        return Fraction(repr(value))
    if isinstance(value, str):
        try:
            return Fraction(value)
        except (ValueError, ZeroDivisionError):
            raise ValueError(f"not an exact rational: {value!r}") from None
    try:  # numpy scalars
        return to_fraction(float(value))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"not a number: {value!r}") from None


def fraction_text(q: Fraction) -> str:
    """``"p/q"`` (or ``"p"``), the certificate's spelling of a rational."""
    return str(q)


def _exponents(mono: Iterable[object]) -> Monomial:
    """Exponents as ints; a float (``2.5``, even ``2.0``) or a bool is refused, not cast."""
    out = []
    for e in mono:
        if type(e) is int:  # the common case, without the slow abstract-class check
            out.append(e)
            continue
        if isinstance(e, bool) or not isinstance(e, numbers.Integral):
            raise ValueError(f"an exponent must be a non-negative integer, got {e!r}")
        out.append(int(e))
    return tuple(out)


def _add_mono(a: Monomial, b: Monomial) -> Monomial:
    return tuple(i + j for i, j in zip(a, b))


@dataclass(frozen=True)
class Poly:
    """A polynomial ``sum_a c_a x^a`` in ``nvars`` variables with exact coefficients.

    Parameters
    ----------
    nvars : int
        Number of variables ``x_0 .. x_{n-1}``.
    terms : mapping of monomial -> Fraction
        Exponent tuples of length ``nvars``; zeros are dropped at construction.
    """

    nvars: int
    terms: Mapping[Monomial, Fraction] = field(default_factory=dict)

    def __post_init__(self) -> None:
        clean: dict[Monomial, Fraction] = {}
        for mono, c in self.terms.items():
            mono = _exponents(mono)
            if len(mono) != self.nvars:
                raise ValueError(f"monomial {mono} has {len(mono)} exponents, expected "
                                 f"{self.nvars}")
            if any(e < 0 for e in mono):
                raise ValueError(f"monomial {mono} has a negative exponent")
            q = c if isinstance(c, Fraction) else to_fraction(c)
            if q:
                clean[mono] = clean.get(mono, Fraction(0)) + q
        object.__setattr__(self, "terms", {m: c for m, c in clean.items() if c})

    # -- constructors -------------------------------------------------------------------
    @staticmethod
    def zero(nvars: int) -> "Poly":
        return Poly(nvars, {})

    @staticmethod
    def const(nvars: int, value: object) -> "Poly":
        return Poly(nvars, {(0,) * nvars: to_fraction(value)})

    @staticmethod
    def var(nvars: int, index: int) -> "Poly":
        if not 0 <= index < nvars:
            raise ValueError(f"variable index must be in [0, {nvars}), got {index}")
        mono = tuple(1 if i == index else 0 for i in range(nvars))
        return Poly(nvars, {mono: Fraction(1)})

    @staticmethod
    def variables(nvars: int) -> list["Poly"]:
        return [Poly.var(nvars, i) for i in range(nvars)]

    # -- queries ------------------------------------------------------------------------
    def is_zero(self) -> bool:
        return not self.terms

    def degree(self) -> int:
        """Total degree; ``-1`` for the zero polynomial."""
        return max((sum(m) for m in self.terms), default=-1)

    def support(self) -> list[Monomial]:
        return sorted(self.terms)

    def coeff(self, mono: Monomial) -> Fraction:
        return self.terms.get(tuple(mono), Fraction(0))

    def constant_value(self) -> Fraction | None:
        """The value if the polynomial is constant, else ``None``."""
        if not self.terms:
            return Fraction(0)
        if len(self.terms) == 1 and (0,) * self.nvars in self.terms:
            return self.terms[(0,) * self.nvars]
        return None

    # -- algebra ------------------------------------------------------------------------
    def _coerce(self, other: object) -> "Poly":
        if isinstance(other, Poly):
            if other.nvars != self.nvars:
                raise ValueError(f"polynomials in {self.nvars} and {other.nvars} variables")
            return other
        return Poly.const(self.nvars, other)

    def __add__(self, other: object) -> "Poly":
        o = self._coerce(other)
        out = dict(self.terms)
        for m, c in o.terms.items():
            out[m] = out.get(m, Fraction(0)) + c
        return Poly(self.nvars, out)

    __radd__ = __add__

    def __neg__(self) -> "Poly":
        return Poly(self.nvars, {m: -c for m, c in self.terms.items()})

    def __sub__(self, other: object) -> "Poly":
        return self + (-self._coerce(other))

    def __rsub__(self, other: object) -> "Poly":
        return self._coerce(other) - self

    def __mul__(self, other: object) -> "Poly":
        o = self._coerce(other)
        out: dict[Monomial, Fraction] = {}
        for m1, c1 in self.terms.items():
            for m2, c2 in o.terms.items():
                m = _add_mono(m1, m2)
                out[m] = out.get(m, Fraction(0)) + c1 * c2
        return Poly(self.nvars, out)

    __rmul__ = __mul__

    def __pow__(self, n: int) -> "Poly":
        if not isinstance(n, int) or n < 0:
            raise ValueError(f"power must be a non-negative int, got {n!r}")
        result, base = Poly.const(self.nvars, 1), self
        while n:
            if n & 1:
                result = result * base
            base, n = base * base, n >> 1
        return result

    def scale(self, q: object) -> "Poly":
        f = to_fraction(q)
        return Poly(self.nvars, {m: c * f for m, c in self.terms.items()})

    def diff(self, index: int) -> "Poly":
        """``d/dx_index``."""
        out: dict[Monomial, Fraction] = {}
        for m, c in self.terms.items():
            if m[index]:
                mm = list(m)
                mm[index] -= 1
                out[tuple(mm)] = c * m[index]
        return Poly(self.nvars, out)

    def gradient(self) -> list["Poly"]:
        return [self.diff(i) for i in range(self.nvars)]

    def lie(self, field_: Sequence["Poly"]) -> "Poly":
        """The Lie derivative ``grad(self) . F`` along the vector field ``F``."""
        if len(field_) != self.nvars:
            raise ValueError(f"vector field has {len(field_)} components, expected {self.nvars}")
        total = Poly.zero(self.nvars)
        for i, fi in enumerate(field_):
            d = self.diff(i)
            if not d.is_zero():
                total = total + d * fi
        return total

    def compose(self, subs: Sequence["Poly"]) -> "Poly":
        """``self(subs_0(y), ..., subs_{n-1}(y))``; the result lives in ``subs``'s variables."""
        if len(subs) != self.nvars:
            raise ValueError(f"compose needs {self.nvars} polynomials, got {len(subs)}")
        m_out = subs[0].nvars if subs else 0
        total = Poly.zero(m_out)
        cache: dict[tuple[int, int], Poly] = {}
        for mono, c in self.terms.items():
            term = Poly.const(m_out, c)
            for i, e in enumerate(mono):
                if e:
                    key = (i, e)
                    if key not in cache:
                        cache[key] = subs[i] ** e
                    term = term * cache[key]
            total = total + term
        return total

    def evaluate(self, point: Sequence[object]) -> Fraction:
        """Exact value at a rational point."""
        if len(point) != self.nvars:
            raise ValueError(f"point has {len(point)} coordinates, expected {self.nvars}")
        xs = [to_fraction(v) for v in point]
        total = Fraction(0)
        for mono, c in self.terms.items():
            term = c
            for x, e in zip(xs, mono):
                if e:
                    term *= x**e
            total += term
        return total

    def evaluate_float(self, point: Sequence[float]) -> float:
        total = 0.0
        for mono, c in self.terms.items():
            term = float(c)
            for x, e in zip(point, mono):
                if e:
                    term *= float(x) ** e
            total += term
        return total

    # -- (de)serialisation ----------------------------------------------------------------
    def to_json(self) -> list[list[object]]:
        """``[[exponents, "p/q"], ...]`` sorted by monomial."""
        return [[list(m), fraction_text(self.terms[m])] for m in sorted(self.terms)]

    @staticmethod
    def from_json(nvars: int, data: Iterable[Sequence[object]]) -> "Poly":
        terms: dict[Monomial, Fraction] = {}
        for item in data:
            if not isinstance(item, (list, tuple)) or len(item) != 2:
                raise ValueError(f"a term must be [exponents, 'p/q'], got {item!r}")
            mono, coef = item
            if not isinstance(coef, str):
                raise ValueError(f"coefficient must be an exact 'p/q' string, got {coef!r}")
            if not isinstance(mono, (list, tuple)):
                raise ValueError(f"exponents must be a list of integers, got {mono!r}")
            key = _exponents(mono)
            if key in terms:
                raise ValueError(f"monomial {key} listed twice")
            terms[key] = to_fraction(coef)
        return Poly(nvars, terms)

    def to_text(self, names: Sequence[str] | None = None) -> str:
        names = list(names) if names else [f"x{i}" for i in range(self.nvars)]
        if not self.terms:
            return "0"
        parts = []
        for m in sorted(self.terms, key=lambda m: (-sum(m), m)):
            c = self.terms[m]
            factors = [n if e == 1 else f"{n}^{e}" for n, e in zip(names, m) if e]
            body = "*".join(factors)
            if body:
                parts.append(f"{c}*{body}" if c != 1 else body)
            else:
                parts.append(str(c))
        return " + ".join(parts).replace("+ -", "- ")
