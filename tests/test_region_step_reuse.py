"""Work a passage does once instead of twice gives the same answer: a step's re-framed
end (certify.region.flow.Advance.end) and the bisection of crossing instants
(certify.region.crossing._bisect), which stops at adjacent doubles, the set at an
instant of a step (Advance.at)."""

from __future__ import annotations

import math
import random

import casadi as ca
import pytest

flint = pytest.importorskip("flint")

from certify.region.crossing import _bisect  # noqa: E402
from certify.region.flow import Advance, advance, start, vectorfield  # noqa: E402

arb = flint.arb


def _same(u, v) -> bool:
    return u.mid() == v.mid() and u.rad() == v.rad()


def test_a_steps_end_is_made_once_and_equals_a_fresh_one():
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    field = vectorfield("vdp", x, p, ca.vertcat(x[1], p[0] * (1 - x[0] ** 2) * x[1] - x[0]))
    adv = advance(field, start([arb(2.0, 1e-4), arb(0.0, 1e-4)]), [arb(1.0)], 0.1, 12)
    end = adv.end()
    assert adv.end() is end
    fresh = Advance(adv.before, adv.center_step, adv.box_step).end()  # a new, empty cache
    assert fresh is not end
    assert all(_same(u, v) for u, v in zip(end.box, fresh.box))
    for mine, theirs in ((end.error, fresh.error), (end.frame, fresh.frame)):
        assert all(_same(mine[i, j], theirs[i, j]) for i in range(mine.nrows())
                   for j in range(mine.ncols()))


def test_a_steps_instants_are_made_once_and_handed_out_as_copies():
    """``Advance.at`` keeps each instant's set: asked again (the same ball, even as a new
    object) it equals a fresh step's answer, and a caller that changes its copy changes
    nothing for the next one.  Balls with the same midpoint but another radius are
    different instants."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    field = vectorfield("vdp", x, p, ca.vertcat(x[1], p[0] * (1 - x[0] ** 2) * x[1] - x[0]))
    adv = advance(field, start([arb(2.0, 1e-4), arb(0.0, 1e-4)]), [arb(1.0)], 0.1, 12)
    h = float(adv.h.mid())
    instants = [arb(0.5 * h), arb(0.25 * h).union(arb(0.5 * h)), arb(0.5 * h, 0.1 * h)]
    first = [adv.at(s) for s in instants]
    first[0][0][0] = arb(99)  # a caller's change to its copy
    first[0][1][0, 0] = arb(99)
    fresh = Advance(adv.before, adv.center_step, adv.box_step)
    for s in instants:
        (box, jac), (fbox, fjac) = adv.at(arb(s)), fresh.at(s)
        assert all(_same(u, v) for u, v in zip(box, fbox))
        assert all(_same(jac[i, j], fjac[i, j]) for i in range(2) for j in range(2))
    assert len(adv._at_memo) == 3
    nan = adv.at(arb("nan"))[0]  # no instant, no key: computed (nan balls), not kept
    assert not any(b.is_finite() for b in nan) and len(adv._at_memo) == 3
    assert not _same(adv.at(instants[0])[0][0], adv.at(instants[2])[0][0])


def _full(before, a: float, b: float, steps: int = 60) -> tuple[float, float]:
    for _ in range(steps):
        mid = 0.5 * (a + b)
        if before(mid):
            a = mid
        else:
            b = mid
    return a, b


def test_bisection_stopping_at_adjacent_doubles_ends_as_all_halvings_do():
    rng = random.Random(3)
    for k in range(5000):
        a = rng.uniform(0.0, 1e-2)
        b = max(a + rng.choice([1e-3, 1e-9, 1e-15, 5e-19, 0.0]), math.nextafter(a, 1.0))
        # thresholds inside, at either end and outside [a, b]: the last break the
        # assumption before(a), as an enclosure that does not prove it may
        t = rng.choice([rng.uniform(a - 1e-3, b + 1e-3), a, b, math.nextafter(a, 1.0)])
        monotone = (lambda s, t=t: s < t) if k % 2 else (lambda s, t=t: s <= t)
        assert _bisect(monotone, a, b) == _full(monotone, a, b)
        jumpy = lambda s, k=k: hash((s, k)) % 3 != 0  # noqa: E731  deterministic, not monotone
        assert _bisect(jumpy, a, b) == _full(jumpy, a, b)


def _balls_numpy(iv):
    """The vectorised form of balls_of's rule, as a reference."""
    import numpy as np

    a = np.asarray(iv, dtype=float).reshape(-1, 2)
    lo, hi = a[:, 0], a[:, 1]
    with np.errstate(all="ignore"):
        mid = 0.5 * lo + 0.5 * hi
        rad = np.maximum(hi - mid, mid - lo) * (1 + 2.0 ** -50) + 2.0 ** -1074
        point = lo == hi
        mid[point], rad[point] = lo[point], 0.0
    ok = np.isfinite(lo) & np.isfinite(hi) & np.isfinite(rad)
    return [arb(m, r) if g else arb("nan") for m, r, g in zip(mid.tolist(), rad.tolist(),
                                                               ok.tolist())]


def test_a_subnormal_point_stays_its_own_exact_ball():
    from certify.region.compiled.field import balls_of

    for v in (5e-324, -5e-324, 3 * 5e-324, 1e-310):
        (b,) = balls_of([[v, v]])
        assert b.mid() == arb(v) and b.rad() == 0  # 0.5 v + 0.5 v rounds to another double


def test_balls_of_intervals_are_the_same_balls_as_the_vectorised_rule():
    import numpy as np

    from certify.region.compiled.field import balls_of

    rng = np.random.default_rng(1)
    edges = [0.0, -0.0, 1.0, -1.0, 5e-324, -5e-324, 1.7976931348623157e308,
             -1.7976931348623157e308, math.inf, -math.inf, math.nan, 1e-300, 3.0]
    for k in range(4000):
        if k % 2:
            iv = np.sort(rng.choice(edges, size=(8, 2)), axis=1)
        else:
            c = rng.normal(size=8) * 10.0 ** rng.integers(-300, 300, size=8)
            r = abs(rng.normal(size=8)) * 10.0 ** rng.integers(-320, 300, size=8)
            iv = np.stack([c - r, c + r], 1)
        for (lo, hi), x, y in zip(iv.tolist(), balls_of(iv), _balls_numpy(iv)):
            assert x.is_finite() == y.is_finite()
            if x.is_finite():  # the same ball, and it holds its interval
                assert _same(x, y)
                assert x.contains(arb(lo)) and x.contains(arb(hi))


def test_a_reversed_row_is_no_interval_and_becomes_nan():
    """``[nextafter(1, 2), 1]`` once became ``arb(1, 2^-1074)``, which does not hold
    its own ``lo``: a reversed row is refused as ``nan``, never a ball."""
    from certify.region.compiled.field import balls_of

    for lo, hi in ((math.nextafter(1.0, 2.0), 1.0), (2.0, -2.0), (5e-324, 0.0)):
        (b,) = balls_of([[lo, hi]])
        assert not b.is_finite()
