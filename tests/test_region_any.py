"""Rigorous regions of attraction of any hybrid cycle: events as sections.

Known answers: the rimless wheel's closed-form stride map (its fixed point and
multiplier ``cos(2 alpha)^2``), Van der Pol's multiplier, the compass gait's float
fixed point.  Every certified box is also checked by float simulation: random starts
land inside its stated image, return-time and DP enclosures.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.orbit.model import analyse_model  # noqa: E402
from certify.region import certify_region  # noqa: E402
from certify.region.certificate import box_record  # noqa: E402
from certify.region.crossing import CrossingError  # noqa: E402
from certify.region.hybrid_map import (  # noqa: E402
    HybridRegion,
    enclose_hybrid_box,
    region_chart,
)
from certify.region.hybrid_sampling import sample_enclosures  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from symhop.models import load_model  # noqa: E402
from symhop.models.rimless_wheel import closed_form  # noqa: E402


def _problem(name: str, basis: np.ndarray | None = None, **overrides: float):
    model = load_model(name, overrides=overrides or None)
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    assert fp.converged
    b = region_chart(fp.jacobian) if basis is None else basis
    return model, fp, HybridRegion.of(model, fp.y, b)


@pytest.fixture(scope="module")
def wheel():
    return _problem("rimless_wheel")


def test_rimless_wheel_multiplier_is_the_closed_form(wheel):
    model, fp, spec = wheel
    cf = closed_form(math.pi / 8, 0.08, 9.81, 1.0)
    res = enclose_hybrid_box(spec, [ball_of(-1e-6, 1e-6)])
    # the chart is the mid-stance speed v; the map in v has the multiplier
    # cos(2 alpha)^2 at the fixed point (the stride map's, conjugated by v(w))
    assert res.dp[0, 0].contains(flint.arb(cf["multiplier"]))
    assert float(res.dp[0, 0].rad()) < 1e-3
    assert abs(spec.centre[0] - cf["midstance_speed"]) < 1e-9
    assert res.image[0].contains(flint.arb(cf["midstance_speed"] - spec.centre[0]))


def test_rimless_wheel_core_certified_and_sampled(wheel):
    model, fp, spec = wheel
    res = certify_region(spec, [-0.01], [0.01], [10], np.eye(1), workers=1, progress=False)
    assert res.certified, res.reason
    assert res.contraction < 0.7  # the true multiplier is 0.5
    inside = 0
    for b in res.boxes:
        chk = sample_enclosures(model, spec.centre, spec.basis, b, n=100)
        assert chk.failed == 0
        inside += chk.inside
    assert inside == 100 * len(res.boxes)


def test_compass_gait_core_certified_in_the_jordan_norm():
    model, fp, spec = _problem("compass_gait")
    box = [(-1e-6, 1e-6)] * 3
    res = enclose_hybrid_box(spec, [ball_of(a, b) for a, b in box])
    from certify.region.certificate import norm_bound

    q = norm_bound(res.dp, np.eye(3))
    # the float DP's spectral radius is 0.58; its real Jordan block has norm 0.74
    assert q < 1
    assert all(abs(v) < 1e-6 for v in res.image)
    chk = sample_enclosures(model, spec.centre, spec.basis, box_record(box, res), n=300)
    assert chk.failed == 0 and chk.inside == chk.n


def test_compass_gait_axis_box_is_not_a_contraction():
    """In the axis norm the compass gait's DP has norm 2.9 (> 1): the T-norm is needed."""
    model, fp, spec = _problem("compass_gait", basis=np.eye(3))
    assert np.abs(fp.jacobian).sum(axis=1).max() > 1
    res = certify_region(spec, [-1e-6] * 3, [1e-6] * 3, [1, 1, 1], np.eye(3), workers=1,
                         progress=False)
    assert not res.certified


def test_van_der_pol_generic_path_multiplier():
    model, fp, spec = _problem("van_der_pol")
    res = enclose_hybrid_box(spec, [ball_of(-1e-8, 1e-8)])
    assert res.dp[0, 0].contains(flint.arb(8.597e-4)) or abs(
        float(res.dp[0, 0].mid()) - 8.597e-4) < 1e-6
    assert float(res.dp[0, 0].rad()) < 1e-4
    assert res.time.contains(flint.arb(6.663286859323))


def test_van_der_pol_unstable_cycle_never_certified():
    """mu = -1 (the time-reversed oscillator): the cycle repels, P expands (~1/8.6e-4)."""
    from dataclasses import replace

    model, fp, spec = _problem("van_der_pol")
    params = tuple(-1.0 for _ in spec.loop.params)
    loop = replace(spec.loop, params=params)
    # the reversed cycle crosses x = 0 upwards at y = -y*(mu = 1) reflected: reuse the
    # symmetric point (x, y) -> (-x, -y) of the mu = 1 cycle, in time reversal
    bad = replace(spec, loop=loop, centre=(-spec.centre[0],))
    try:
        res = certify_region(bad, [-1e-4], [1e-4], [1], np.eye(1), workers=1,
                             progress=False)
    except CrossingError:
        return
    assert not res.certified


def test_a_box_across_the_sections_tangency_is_refused(wheel):
    """Mid-stance speeds around 0: part of the box starts backwards, the section's
    crossing direction is undecided there; the map is not claimed."""
    model, fp, spec = wheel
    v = spec.centre[0]
    with pytest.raises(CrossingError, match="undecided|neither"):
        enclose_hybrid_box(spec, [ball_of(-v - 1e-3, -v + 1e-3)], split=0)


def test_region_chart_blocks_near_the_spectral_radius():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = rng.normal(size=(3, 3)) * 0.4
        lm = region_chart(a)
        b = np.linalg.inv(lm) @ a @ lm
        rho = max(abs(np.linalg.eigvals(a)))
        assert np.abs(b).sum(axis=1).max() <= math.sqrt(2) * rho * (1 + 1e-9)


def _wheel_sets(alpha: float, gamma: float) -> tuple[float, float, float]:
    """``(w*, w_min, v(w))``-ready numbers of the closed form (g/l = 9.81)."""
    ws = math.sqrt(4 * 9.81 * math.sin(alpha) * math.sin(gamma)) / math.tan(2 * alpha)
    wmin = math.sqrt(2 * 9.81 * (1 - math.cos(alpha - gamma)))
    return ws, wmin, math.sqrt(max(ws * ws - wmin * wmin, 0.0))


@pytest.mark.slow  # bench/bench_region_any.py runs it (about 5 min of CPU)
@pytest.mark.parametrize("alpha,gamma", [(math.pi / 8, 0.08), (0.3, 0.1), (0.35, 0.06)])
def test_rimless_wheel_closed_form_basin_is_certified(alpha, gamma):
    """Every post-impact speed in [1.02 w_min, 3 w*] is proven to converge, and the
    certified set lies in w > w_min (it passes the vertical)."""
    from certify.region.chain import ChainPlan

    model, fp, spec = _problem("rimless_wheel", alpha=alpha, gamma=gamma)
    ws, wmin, vs = _wheel_sets(alpha, gamma)
    assert abs(spec.centre[0] - vs) < 1e-9
    lo = math.sqrt((1.02 * wmin) ** 2 - wmin * wmin) - spec.centre[0]
    hi = math.sqrt(9 * ws * ws - wmin * wmin) - spec.centre[0]
    pad = 1e-3 * (hi - lo)
    plan = ChainPlan((lo - pad,), (hi + pad,), (32,), max_links=24, min_side=1 / 128,
                     shrink=1.0)
    res = certify_region(spec, [-0.05], [0.05], [100], np.eye(1), workers=2,
                         progress=False, drops=plan)
    assert res.certified and res.drops_ok
    assert spec.centre[0] + plan.lower[0] > 0  # v > 0: w > w_min


def test_compiled_and_arb_backends_enclose_the_same_compass_gait_map():
    """The compiled interval C and the arb tapes replay one CasADi graph: both enclose
    the map over one box (their enclosures overlap, and each contains float returns)."""
    from dataclasses import replace

    model, fp, spec = _problem("compass_gait")
    box = [ball_of(-1e-6, 1e-6)] * len(spec.centre)
    a = enclose_hybrid_box(spec, box)
    c_spec = replace(spec, settings=replace(spec.settings, backend="compiled"))
    c = enclose_hybrid_box(c_spec, box)
    for u, v in zip(a.image, c.image):
        assert u.overlaps(v)
        assert float(v.rad()) <= 2 * float(u.rad()) + 1e-15
    assert a.time.overlaps(c.time)
    k = len(box)
    chk = sample_enclosures(model, spec.centre, spec.basis,
                            box_record([(-1e-6, 1e-6)] * k, c), n=100)
    assert chk.failed == 0 and chk.n == chk.inside == 100
