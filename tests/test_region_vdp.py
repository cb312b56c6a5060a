"""Rigorous region of attraction: the Van der Pol known answer (mu = 1).

Ground truth computed independently here with scipy: the cycle's crossing of y = 0
and its nontrivial multiplier exp(int_0^T mu (1 - x^2) dt) (Liouville: the product of
the Floquet multipliers is exp of the integrated trace, and the trivial one is 1).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.integrate import solve_ivp

flint = pytest.importorskip("flint")

from certify.region import VanDerPol, certify_region, enclose_box, verify_region  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402


def _vdp(t, s):
    x, y, _ = s
    return [y, (1 - x * x) * y - x, 1 - x * x]


@pytest.fixture(scope="module")
def truth() -> tuple[float, float]:
    """(x*, multiplier) by a plain adaptive integration, Newton on the crossing."""
    def ret(x0: float) -> tuple[float, float]:
        ev = lambda t, s: s[1]  # noqa: E731
        ev.direction = -1
        sol = solve_ivp(_vdp, [0, 10], [x0, 0, 0], events=ev, rtol=1e-12, atol=1e-12,
                        first_step=1e-3)
        t_ret = next(t for t in sol.t_events[0] if t > 4.0)
        k = list(sol.t_events[0]).index(t_ret)
        return float(sol.y_events[0][k][0]), float(np.exp(sol.y_events[0][k][2]))

    x = 2.0
    for _ in range(30):
        x = ret(x)[0]
    return x, ret(x)[1]


def test_multiplier_is_enclosed_on_a_tiny_box(truth):
    x_star, lam = truth
    assert 8.5e-4 < lam < 8.7e-4  # exp of the integrated trace, ~8.6e-4, checked independently
    res = enclose_box(VanDerPol(), [ball_of(x_star - 1e-9, x_star + 1e-9)])
    assert res.dp[0, 0].contains(flint.arb(lam))
    assert float(res.dp[0, 0].rad()) < 1e-5
    assert res.image[0].contains(flint.arb(x_star))
    assert res.time.contains(flint.arb(6.663286859323))


@pytest.fixture(scope="module")
def cert(truth):
    x_star, _ = truth
    res = certify_region(VanDerPol(), [x_star - 4e-3], [x_star + 4e-3], [2], np.eye(1),
                         workers=1, progress=False)
    return res.as_dict()


def test_neighbourhood_is_certified_and_verifies(cert):
    assert cert["certified"], cert["reason"]
    assert cert["contraction_bound"] < 0.5
    ok, why = verify_region(cert, workers=1, progress=False)
    assert ok, why


def test_tampering_is_rejected(cert):
    moved = copy.deepcopy(cert)
    lo, hi = (float.fromhex(v) for v in moved["boxes"][0]["box"][0])
    moved["boxes"][0]["box"][0] = [(lo + 1e-4).hex(), (hi + 1e-4).hex()]
    ok, why = verify_region(moved, workers=1, progress=False)
    assert not ok and "tile" in why

    enlarged = copy.deepcopy(cert)
    enlarged["region"][0][1] = (float.fromhex(enlarged["region"][0][1]) + 1e-3).hex()
    ok, why = verify_region(enlarged, workers=1, progress=False)
    assert not ok and "tile" in why

    shrunk = copy.deepcopy(cert)
    lo, hi = (float.fromhex(v) for v in shrunk["boxes"][1]["image"][0])
    mid = 0.5 * (lo + hi)
    shrunk["boxes"][1]["image"][0] = [(mid - 1e-3 * (hi - lo)).hex(),
                                      (mid + 1e-3 * (hi - lo)).hex()]
    ok, why = verify_region(shrunk, workers=1, progress=False)
    assert not ok and "does not contain the recomputed" in why


@pytest.mark.parametrize("edit,why", [
    (lambda d: [b.__setitem__("image", []) for b in d["boxes"]], "image needs 1 balls"),
    (lambda d: [b.__setitem__("dp", []) for b in d["boxes"]], "DP 1 x 1"),
    (lambda d: d.__setitem__("certified", False), "'certified' field"),
    (lambda d: d.__setitem__("contraction_bound", 1e-9), "contraction_bound"),
    (lambda d: d.__setitem__("norm_T", [[(0.0).hex()]]), "invertible"),
    (lambda d: d["problem"].__setitem__("order", "20"), "must be an integer in [1, 40]"),
    (lambda d: d["region"].__setitem__(0, ["-inf", "inf"]), "malformed"),
    # forged bounds and problems: each of these must be rejected
    (lambda d: d.__setitem__("contraction_bound", 0.999999), "contraction_bound"),
    (lambda d: d.__setitem__("contraction_bound", 7.5), "contraction_bound"),
    (lambda d: d.__setitem__("claim", "every trajectory converges"), "extra ['claim']"),
    (lambda d: d.pop("drops_converge"), "missing ['drops_converge']"),
    (lambda d: d["problem"].__setitem__("note", "x"), "is not its parsed form"),
    (lambda d: d["boxes"][0].__setitem__("claim", "x"), "box 0: fields"),
    (lambda d: d.__setitem__("seconds", -1.0), "'seconds' must be"),
    (lambda d: d["boxes"][0].__setitem__("time", ["0x1.0p+0", "0x1.0p-60"]),
     "return time must be a finite interval"),
    (lambda d: d["boxes"][0].__setitem__("time", ["-inf", "inf"]),
     "return time must be a finite interval"),
])
def test_malformed_or_overclaiming_files_are_not_verified(cert, edit, why):
    """Regressions: zip() let an emptied image verify; stored verdict fields were
    never checked; malformed numbers raised instead of being rejected."""
    doc = copy.deepcopy(cert)
    edit(doc)
    ok, reason = verify_region(doc, workers=1, progress=False)
    assert not ok and why in reason, reason
