"""The compiled interval arithmetic is outward: for thousands of random operations
(tiny, huge, near cancellation, exp near overflow, tanh near 0 and large, sin/cos near
their extrema and zeros) the result interval contains the exact value (python-flint
arb at 200 bits) of the operation at the endpoints and at points inside, and the
constants of the argument reductions bracket ln 2 and pi exactly."""

from __future__ import annotations

import math
import re
from fractions import Fraction

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.compiled.library import arithmetic, headers  # noqa: E402

arb = flint.arb
RNG = np.random.default_rng(20261224)


@pytest.fixture(scope="module")
def lib():
    return arithmetic()


@pytest.fixture(autouse=True, scope="module")
def precision():
    old = flint.ctx.prec
    flint.ctx.prec = 200
    yield
    flint.ctx.prec = old


def _exact(op, a, b):
    """The exact value (a tight arb ball) of op at the doubles a, b, or None where it
    is undefined."""
    x, y = arb(a), arb(b)
    if op in ("add", "sub", "mul", "sqr", "ipow") and math.isfinite(a) and math.isfinite(b):
        # exact rationals: an arb sum of 1e-140 and 1e-245 would not be exact at 200 bits
        fa, fb = Fraction(a), Fraction(b)
        if op == "ipow":
            return None if (a == 0 and b < 0) else fa ** int(b)
        return {"add": fa + fb, "sub": fa - fb, "mul": fa * fb, "sqr": fa * fa}[op]
    if op == "div":
        return None if b == 0 else x / y
    if op == "sqrt":
        return None if a < 0 else x.sqrt()
    if op == "exp":
        return x.exp()
    if op == "log":
        return None if a <= 0 else x.log()
    if op == "tanh":
        if abs(a) > 10:
            return _NearOne(a)
        return x.tanh()
    if op == "sin":
        return x.sin()
    if op == "cos":
        if abs(a) < 1e-30:  # 1 - 2^-200 < cos a < 1: arb's ball at 200 bits straddles 1
            return _NearOne(1e300)
        return x.cos()
    if op == "ipow":
        return None if (a == 0 and b < 0) else x ** int(b)
    raise AssertionError(op)


class _NearOne:
    """tanh(a) = sign(a) (1 - d), d = 2 / (e^(2|a|) + 1): compared through d, which arb
    resolves (a ball around tanh(225) itself would straddle 1)."""

    def __init__(self, a):
        self.sign = 1 if a > 0 else -1
        # beyond |a| = 100, 0 < d < 2 e^-200 < 2^-288: below every gap of doubles near 1
        self.d = 2 / ((2 * abs(arb(a))).exp() + 1) if abs(a) < 100 else None

    def inside(self, lo, hi):
        lo, hi = (lo, hi) if self.sign > 0 else (-hi, -lo)  # check |tanh| = 1 - d
        if self.d is None:
            return lo < 1 and hi >= 1
        return bool(arb(lo) <= 1 - self.d if lo < 1 else False) and \
            bool(hi >= 1 or 1 - arb(hi) <= self.d)


def _inside(v, lo, hi):
    if isinstance(v, _NearOne):
        return v.inside(lo, hi)
    if isinstance(v, Fraction):
        return (lo == -math.inf or Fraction(lo) <= v) and (hi == math.inf or v <= Fraction(hi))
    return bool(v.lower() >= arb(lo) and v.upper() <= arb(hi)) if v.is_finite() else \
        lo == -math.inf or hi == math.inf


def _samples(lo, hi, k=3):
    pts = [lo, hi]
    if lo < hi and math.isfinite(lo) and math.isfinite(hi):
        pts += [float(v) for v in RNG.uniform(lo, hi, k) if lo <= v <= hi]
    return pts


def _check(lib, op, a, b=None, points=3):
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = a if b is None else np.asarray(b, dtype=float).reshape(-1, 2)
    out = lib.ops(op, a, b)
    bad = []
    for (alo, ahi), (blo, bhi), (rlo, rhi) in zip(a, b, out):
        assert not rlo > rhi, (op, alo, ahi, rlo, rhi)
        for s in _samples(alo, ahi, points):
            for t in ([blo] if op == "ipow" else _samples(blo, bhi, points)):
                v = _exact(op, s, t)
                if v is None:
                    continue
                if not _inside(v, rlo, rhi):
                    bad.append((op, (alo, ahi), (blo, bhi), s, t, (rlo, rhi), str(v)))
    assert not bad, bad[:5]
    return out


def _logu(lo, hi, n, signed=True):
    v = 10.0 ** RNG.uniform(lo, hi, n)
    return v * RNG.choice([-1.0, 1.0], n) if signed else v


def _pairs(x, rel_width):
    """Intervals [x, x + |x| w] (w random up to rel_width; 0: points)."""
    w = np.abs(x) * RNG.uniform(0, rel_width, len(x))
    return np.stack([x, x + w], axis=1)


def _points(x):
    return np.stack([x, x], axis=1)


def test_the_reduction_constants_bracket_ln2_and_pi_exactly():
    text = headers()["shr_ivl.h"]
    c = {k: float.fromhex(v) for k, v in re.findall(r"#define (SHR_\w+) (0x[0-9a-fp.+-]+)", text)}
    ln2, pi = arb(2).log(), arb.pi()
    ln2_1, pio2_1 = arb(c["SHR_LN2_1"]), arb(c["SHR_PIO2_1"])
    assert ln2_1 + arb(c["SHR_LN2_2_LO"]) < ln2 < ln2_1 + arb(c["SHR_LN2_2_HI"])
    pio2 = pi / 2
    assert pio2_1 + arb(c["SHR_PIO2_2_LO"]) < pio2 < pio2_1 + arb(c["SHR_PIO2_2_HI"])
    assert arb(c["SHR_PI_LO"]) < pi < arb(c["SHR_PI_HI"])
    # the splits are exact in a product with the reduction integers (tightness, not soundness)
    assert math.frexp(c["SHR_LN2_1"])[0] * 2 ** 42 == int(math.frexp(c["SHR_LN2_1"])[0] * 2 ** 42)
    assert math.frexp(c["SHR_PIO2_1"])[0] * 2 ** 33 == int(math.frexp(c["SHR_PIO2_1"])[0] * 2 ** 33)


def test_directed_rounding_is_in_effect_and_the_callers_mode_is_restored(lib):
    third = lib.ops("div", [[1.0, 1.0]], [[3.0, 3.0]])[0]
    assert third[0] < third[1] and math.nextafter(third[0], 1.0) == third[1]
    assert arb(third[0]) < arb(1) / 3 < arb(third[1])
    tiny = lib.ops("add", [[1.0, 1.0]], [[2.0 ** -60, 2.0 ** -60]])[0]
    assert tiny[0] == 1.0 and tiny[1] == math.nextafter(1.0, 2.0)
    assert (0.1 + 0.2).hex() == "0x1.3333333333334p-2"  # Python rounds to nearest again
    assert lib.dll.shr_selftest() == 1


@pytest.mark.parametrize("op", ["add", "sub", "mul", "div"])
def test_the_four_operations_contain_the_exact_results(lib, op):
    n = 400
    classes = [
        (RNG.uniform(-10, 10, n), RNG.uniform(-10, 10, n)),
        (_logu(-300, -100, n), _logu(-300, -100, n)),  # tiny, subnormal products
        (_logu(100, 308, n), _logu(100, 308, n)),  # huge, overflowing products
        (_logu(-20, 20, n), _logu(-20, 20, n)),
    ]
    x = RNG.uniform(-1, 1, n)
    classes.append((x, -x * (1 + _logu(-16, -8, n, signed=False))))  # near cancellation
    for a, b in classes:
        _check(lib, op, _points(a), _points(b), points=0)
        _check(lib, op, _pairs(a, 1e-3), _pairs(b, 1.0), points=2)
    # intervals through zero
    _check(lib, op, np.sort(RNG.uniform(-5, 5, (n, 2)), 1), np.sort(RNG.uniform(-5, 5, (n, 2)), 1))


def test_products_are_the_tightest_outward_intervals_in_every_sign_case(lib):
    """A product picks its two extreme endpoint products by the factors' signs: in each
    of the nine cases (each factor >= 0, <= 0 or holding 0 inside, zero endpoints
    included) its bounds are the nearest doubles outside the exact least and greatest
    corner products."""
    n = 200
    pos = lambda: np.sort(_logu(-3, 3, (n, 2), signed=False), 1)  # noqa: E731
    kinds = {"pos": pos(), "neg": -pos()[:, ::-1], "mixed": np.stack(
        [-_logu(-3, 3, n, signed=False), _logu(-3, 3, n, signed=False)], 1)}
    kinds["zero-ended"] = np.where(RNG.uniform(size=(n, 1)) < 0.5,
                                   np.stack([np.zeros(n), pos()[:, 1]], 1),
                                   np.stack([-pos()[:, 1], np.zeros(n)], 1))
    for ka, a in kinds.items():
        for kb, b in kinds.items():
            out = lib.ops("mul", a, b)
            for (alo, ahi), (blo, bhi), (rlo, rhi) in zip(a, b, out):
                corners = [Fraction(x) * Fraction(y) for x in (alo, ahi) for y in (blo, bhi)]
                lo, hi = min(corners), max(corners)
                assert Fraction(rlo) <= lo < Fraction(math.nextafter(rlo, math.inf)), (ka, kb)
                assert Fraction(math.nextafter(rhi, -math.inf)) < hi <= Fraction(rhi), (ka, kb)
    # unbounded factors: the products of reals in [0, 1] and below 2 are below 2; an
    # infinite bound times a zero one is no number, so the result is the whole line
    assert lib.ops("mul", [[0.0, 1.0]], [[-math.inf, 2.0]]).tolist() == [[-math.inf, 2.0]]
    assert lib.ops("mul", [[0.0, 0.0]], [[-math.inf, 2.0]]).tolist() == [[-math.inf, math.inf]]


def test_squares_and_integer_powers_contain_the_exact_results(lib):
    n = 300
    for a in (RNG.uniform(-3, 3, n), _logu(-150, 150, n)):
        _check(lib, "sqr", _pairs(a, 2.0))
        for k in (-5, -2, -1, 0, 1, 2, 3, 6, 7):
            _check(lib, "ipow", _pairs(a, 0.5), np.full((n, 2), float(k)))


def test_sqrt_contains_the_exact_result(lib):
    n = 500
    for a in (RNG.uniform(0, 10, n), _logu(-320, 308, n, signed=False),
              1 + _logu(-16, -10, n)):
        _check(lib, "sqrt", _points(a), points=0)
        _check(lib, "sqrt", _pairs(a, 1.0))
    lo, hi = lib.ops("sqrt", [[-1.0, 4.0]])[0]
    assert math.isnan(lo) or math.isnan(hi)  # undefined on negatives: never finite


def test_exp_contains_the_exact_result_from_underflow_to_overflow(lib):
    n = 500
    for a in (RNG.uniform(-20, 20, n), RNG.uniform(-750, 720, n), RNG.uniform(709.5, 710.5, n),
              RNG.uniform(-746, -744, n), _logu(-320, -5, n), RNG.uniform(-1, 1, n)):
        _check(lib, "exp", _points(a), points=0)
        _check(lib, "exp", _pairs(a, 1e-6))
    hi = lib.ops("exp", [[709.0, 711.0]])[0][1]
    assert hi == math.inf


def test_log_contains_the_exact_result(lib):
    n = 500
    for a in (_logu(-320, 308, n, signed=False), 1 + _logu(-16, -3, n), RNG.uniform(0.5, 2, n)):
        _check(lib, "log", _points(a), points=0)
        _check(lib, "log", _pairs(a, 1e-3))


def test_tanh_contains_the_exact_result_near_zero_and_large(lib):
    n = 500
    for a in (_logu(-310, -5, n), RNG.uniform(-0.6, 0.6, n), RNG.uniform(-5, 5, n),
              _logu(0, 3, n), _logu(2, 308, n)):
        _check(lib, "tanh", _points(a), points=0)
        _check(lib, "tanh", _pairs(a, 0.5))


@pytest.mark.parametrize("op", ["sin", "cos"])
def test_sin_cos_contain_the_exact_result_and_every_extremum(lib, op):
    n = 500
    near = np.round(RNG.uniform(-40, 40, n)) * (math.pi / 2) + _logu(-16, -6, n)
    for a in (RNG.uniform(-7, 7, n), RNG.uniform(-1e6, 1e6, n), near, _logu(-310, -3, n)):
        _check(lib, op, _points(a), points=0)
        _check(lib, op, _pairs(a, 1e-4))
    # wide intervals: the range must reach +-1 at every critical point inside
    lo = RNG.uniform(-20, 20, n)
    iv = np.stack([lo, lo + RNG.uniform(0, 7, n)], axis=1)
    out = _check(lib, op, iv, points=8)
    pi = arb.pi()
    shift = pi / 2 if op == "sin" else arb(0)
    for (a, b), (rlo, rhi) in zip(iv, out):
        for j in range(math.floor((a - 2) / math.pi) - 1, math.ceil((b + 2) / math.pi) + 2):
            c = shift + j * pi
            if arb(a) < c < arb(b):
                assert (rhi == 1.0) if j % 2 == 0 else (rlo == -1.0), (op, a, b, j)


@pytest.mark.parametrize("op,gen", [
    ("exp", lambda n: RNG.uniform(-700, 700, n)),
    ("log", lambda n: _logu(-300, 300, n, signed=False)),
    ("tanh", lambda n: _logu(-300, 1, n)),
    ("sin", lambda n: RNG.uniform(-3, 3, n)),
    ("cos", lambda n: RNG.uniform(-3, 3, n)),
    ("sqrt", lambda n: _logu(-300, 300, n, signed=False)),
])
def test_point_enclosures_are_a_few_ulps_wide(lib, op, gen):
    a = gen(300)
    out = lib.ops(op, _points(a))
    for x, (lo, hi) in zip(a, out):
        v = abs(float(_exact(op, x, x).mid()))  # type: ignore[union-attr]
        ulps = (hi - lo) / math.ulp(v)
        # sin and cos near their zeros carry the absolute error of the reduction
        limit = 8 if op not in ("sin", "cos") or v > 1e-3 else 8 * 1e-3 / v
        assert ulps <= limit, (op, x, lo, hi, ulps)
