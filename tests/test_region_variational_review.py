"""Hostile loops for DP through the variational lift (certify.region.variational), on
bench/region_review/lift_model.py: a nonlinear reset that changes the flow, identity
events into other flows, a section counted in one mode only that another mode crosses,
guards that depend on the section's eliminated state, a parameterised law, an identity
event close to the section.  Every stated enclosure must hold the float return map (the
engine's own Jacobian, cross-checked by finite differences), and the lift and the C^1
Lohner set (both rigorous) must overlap.  Then the certificate's ``dp_method`` field,
tampered with."""

from __future__ import annotations

import copy
import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

flint = pytest.importorskip("flint")

import certify.region.variational as variational  # noqa: E402
from certify.orbit.model import analyse_model, return_map  # noqa: E402
from certify.region import certify_region, verify_region  # noqa: E402
from certify.region.certificate import box_record  # noqa: E402
from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box  # noqa: E402
from certify.region.hybrid_sampling import sample_enclosures  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from symhop.models import load_model  # noqa: E402

MODEL = Path(__file__).resolve().parents[1] / "bench" / "region_review" / "lift_model.py"
CYCLE = ("A", "near", "hit", "switch", "wrap", "<poincare section>")
SKEW = ((1.0, 0.3), (-0.7, 2.0))  # a chart that does not diagonalise DP


def _model(builder: str = "build"):
    model = load_model(f"{MODEL}:{builder}")
    return model, analyse_model(model, check_fd=False, check_step=False, certify=False).full


@pytest.fixture(scope="module")
def loop():
    model, fp = _model()
    return model, fp, HybridRegion.at_cycle(model, fp, "arb")


def _box(half: float, k: int = 2) -> list:
    return [ball_of(-half, half)] * k


def _float_map(model, spec):
    """z -> (P(z), DP(z)) in the problem's coordinates, by the engine."""
    rm, sec = return_map(model), model.section
    lm, ys = np.array(spec.basis), np.array(spec.centre)
    t = np.linalg.inv(lm)
    rm.coords(np.insert(ys, model.system.state_names.index(sec.state), sec.value))

    def f(z, jacobian=True):
        mp = rm.evaluate(ys + lm @ z, jacobian=jacobian, guess=sec.value)
        return t @ (mp.y1 - ys), None if mp.jacobian is None else t @ mp.jacobian @ lm
    return f


def _points(half: float, k: int = 2, n: int = 12):
    """The box's corners, edge midpoints and centre, and ``n`` random points."""
    rng = np.random.default_rng(5)
    return ([np.array(c) * half for c in itertools.product((-1, 0, 1), repeat=k)]
            + [rng.uniform(-half, half, k) for _ in range(n)])


def _dp_margin(fmap, res, half: float) -> float:
    """The least distance of the float DP from the edges of the stated DP over the
    points of the box, relative to each entry's radius (< 0: a float DP outside)."""
    k = res.dp.nrows()
    worst = np.inf
    for z in _points(half, k):
        dz = fmap(z)[1]
        for a, b in itertools.product(range(k), repeat=2):
            d = res.dp[a, b]
            worst = min(worst, min(dz[a, b] - float(d.lower()), float(d.upper()) - dz[a, b])
                        / float(d.rad()))
    return worst


def _stored(half: float, res) -> dict:
    return box_record([(-half, half)] * res.dp.nrows(), res)


def test_the_cycle_takes_every_hostile_event_and_the_lift_is_the_default(loop):
    model, fp, var = loop
    assert var.events == CYCLE and var.dp_method == "variational"
    # the engine's DP, against finite differences of its own map (the reference below)
    fmap = _float_map(model, var)
    z0, eps = np.zeros(2), 1e-6
    fd = np.column_stack([(fmap(z0 + eps * e, False)[0] - fmap(z0 - eps * e, False)[0])
                          / (2 * eps) for e in np.eye(2)])
    assert np.abs(fmap(z0)[1] - fd).max() < 1e-6  # measured 9e-8


def test_the_lift_holds_the_float_map_through_flow_changing_events(loop):
    """Box +-1e-3: DP radius 9.4e-4 by the lift, 7.6e-3 by Lohner; the float DP at the
    box's corners comes within 0.22 radii of the lift's edges (it is tight, not loose)."""
    model, _, var = loop
    a = enclose_hybrid_box(var, _box(1e-3))
    b = enclose_hybrid_box(replace(var, dp_method="lohner"), _box(1e-3))
    rad = [[float(m.dp[i, j].rad()) for j in range(2) for i in range(2)] for m in (a, b)]
    assert all(a.dp[i, j].overlaps(b.dp[i, j]) for i in range(2) for j in range(2))
    assert all(u.overlaps(v) for u, v in zip(a.image, b.image)) and a.time.overlaps(b.time)
    assert max(rad[0]) < max(rad[1]) / 4
    assert _dp_margin(_float_map(model, var), a, 1e-3) > 0
    chk = sample_enclosures(model, var.centre, var.basis, _stored(1e-3, a), n=60)
    assert chk.failed == 0 and chk.inside == chk.n


def test_a_c0_tile_far_from_the_cycle_holds_the_float_images(loop):
    """A chain's C^0 enclosure (``derivative=False``) of a tile 10 to 300 times the core's
    side away: the image is the mean-value form with the lift's DP of the tile."""
    model, _, var = loop
    side = (0.02, 0.03)
    res = enclose_hybrid_box(var, [ball_of(*side)] * 2, derivative=False)
    stored = box_record([side] * 2, res)
    chk = sample_enclosures(model, var.centre, var.basis, stored, n=60)
    assert chk.failed == 0 and chk.inside == chk.n  # measured worst excess -5e-5


def test_a_parameterised_law_off_its_defaults():
    """``with_params`` moves the law's gains and the reset's contraction: the lift is
    built from the loop's own parameter doubles (multipliers 0.32 and 0.975)."""
    model = load_model(f"{MODEL}:build").with_params({"k1": 2.0, "k2": -0.7, "rho": 0.8})
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    var = HybridRegion.at_cycle(model, fp, "arb")
    assert var.loop.params[:3] == (2.0, -0.7, 0.8) and var.dp_method == "variational"
    a = enclose_hybrid_box(var, _box(1e-3))
    b = enclose_hybrid_box(replace(var, dp_method="lohner"), _box(1e-3))
    assert all(a.dp[i, j].overlaps(b.dp[i, j]) for i in range(2) for j in range(2))
    assert _dp_margin(_float_map(model, var), a, 1e-3) > 0


@pytest.mark.parametrize("half", [1e-3])
def test_each_enclosure_the_lift_intersects_holds_the_float_dp(loop, monkeypatch, half):
    """The mean-value form ``DP_y(c) + J (DX d)`` and the direct ``DP_y(X)`` are met into
    one ball; in a chart where DP is not diagonal (a transposed reshape would show) each
    alone must hold the float DP, so the meet cannot hide an unsound half."""
    model, fp, _ = loop
    spec = HybridRegion.of(model, fp.y, SKEW, dp_method="variational")
    fmap = _float_map(model, spec)
    margins = {}
    for side, keep in (("mean-value", lambda a, b: a), ("direct", lambda a, b: b)):
        monkeypatch.setattr(variational, "_meet", keep)
        margins[side] = _dp_margin(fmap, enclose_hybrid_box(spec, _box(half)), half)
    assert min(margins.values()) > 0, margins  # measured 0.053 and 0.061


def test_rigorous_points_lie_in_the_lifted_box_enclosure(loop):
    """A corner's own enclosure (a point box, by either method) lies in the lifted
    enclosure of the box: two rigorous claims about one point."""
    _, _, var = loop
    half = 1e-4
    big = enclose_hybrid_box(var, _box(half))
    for corner in ((1, -1), (-1, -1)):
        pt = [flint.arb(c * half) for c in corner]
        for spec in (var, replace(var, dp_method="lohner")):
            small = enclose_hybrid_box(spec, pt)
            assert all(big.image[i].contains(small.image[i]) for i in range(2))
            assert all(big.dp[i, j].overlaps(small.dp[i, j])
                       for i in range(2) for j in range(2))


def test_an_identity_event_just_past_the_section():
    """``near`` fires 1.2e-5 after the section in its mode: the passage orders them."""
    model, fp = _model("build_close")
    var = HybridRegion.at_cycle(model, fp, "arb")
    assert var.events == CYCLE and var.dp_method == "variational"
    res = enclose_hybrid_box(var, _box(1e-5))
    assert _dp_margin(_float_map(model, var), res, 1e-5) > 0  # measured 0.14


def test_user_style_mode_and_guard_names_do_not_break_the_lift(loop):
    """A guard ``heel-strike`` and a mode ``swing leg`` are no valid CasADi function names;
    the lift numbers its functions, so it encloses exactly what the plain names give."""
    _, fp, var = loop
    named = load_model(f"{MODEL}:build_names")
    spec = HybridRegion.at_cycle(named, fp, "arb")
    assert spec.dp_method == "variational"
    a, b = enclose_hybrid_box(spec, _box(1e-4)), enclose_hybrid_box(var, _box(1e-4))
    assert _stored(1e-4, a) == _stored(1e-4, b)


def test_the_lift_proves_entry_where_the_c1_path_does():
    """The lift's identity events carry the jump of V as a reset that no guard reads, so
    the entered guards take every route of the C^1 path: a guard 1e-7 above zero at
    entry is proven by its mean-value form on both."""
    model, fp = _model("build_late")
    var = HybridRegion.at_cycle(model, fp, "arb")
    enclose_hybrid_box(replace(var, dp_method="lohner"), _box(1e-4))  # proven
    enclose_hybrid_box(var, _box(1e-4))


@pytest.fixture(scope="module")
def certificates(loop):
    _, _, var = loop
    out = {}
    for method in ("variational", "lohner"):
        res = certify_region(replace(var, dp_method=method), [-1e-4] * 2, [1e-4] * 2, [1, 1],
                             np.eye(2), workers=1, progress=False)
        assert res.certified, res.reason
        out[method] = res.as_dict()
    return out


def _verify(doc: dict) -> tuple[bool, str]:
    return verify_region(doc, workers=1, progress=False, trust_model=True)


def test_the_lifted_certificate_verifies(certificates):
    doc = certificates["variational"]
    assert doc["problem"]["dp_method"] == "variational"
    ok, why = _verify(doc)
    assert ok, why


@pytest.mark.parametrize("value, words", [
    ("lohner", "does not contain the recomputed"),  # Lohner's DP is 8x wider
    ("Variational", "dp_method must be one of"),
    ("variational ", "dp_method must be one of"),
    (None, "dp_method must be a string"),
    (["variational"], "dp_method must be a string"),
])
def test_a_tampered_method_is_rejected(certificates, value, words):
    doc = copy.deepcopy(certificates["variational"])
    doc["problem"]["dp_method"] = value
    ok, why = _verify(doc)
    assert not ok and words in why, why


def test_a_removed_method_is_not_read_as_the_lift(certificates):
    doc = copy.deepcopy(certificates["variational"])
    del doc["problem"]["dp_method"]
    ok, why = _verify(doc)
    assert not ok and "dp_method must be a string" in why, why


def test_a_lohner_file_read_as_the_lift_holds_its_claim(certificates):
    """Flipped the other way the claim stays true: the lift's recomputed enclosures lie
    inside the wider stored ones, and those are what the file claims."""
    doc = copy.deepcopy(certificates["lohner"])
    ok, why = _verify(doc)
    assert ok, why
    doc["problem"]["dp_method"] = "variational"
    ok, why = _verify(doc)
    assert ok, why
