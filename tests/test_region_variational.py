"""DP through the variational lift (certify.region.variational): a second-order
enclosure of the return map's derivative, checked against known answers, the C^1
Lohner enclosure and float return maps, and bound into certificates.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.orbit.model import analyse_model  # noqa: E402
from certify.region import certify_region, verify_region  # noqa: E402
from certify.region.certificate import box_record, norm_bound  # noqa: E402
from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box  # noqa: E402
from certify.region.hybrid_sampling import sample_enclosures  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from symhop.models import load_model  # noqa: E402
from symhop.models.rimless_wheel import closed_form  # noqa: E402


def _problems(name: str):
    """The model, and its problem at the float cycle with DP by the lift and by Lohner."""
    model = load_model(name)
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    var = HybridRegion.at_cycle(model, fp, "compiled")
    return model, var, replace(var, dp_method="lohner")


@pytest.fixture(scope="module")
def vdp():
    return _problems("van_der_pol")


def test_the_default_at_a_cycle_without_windows_is_the_lift(vdp):
    _, var, _ = vdp
    assert var.dp_method == "variational"
    assert var.as_dict()["dp_method"] == "variational"


def test_lifted_dp_is_inside_lohners_and_holds_the_float_dp(vdp):
    model, var, loh = vdp
    box = [ball_of(-4e-3, 4e-3)]
    a, b = enclose_hybrid_box(var, box), enclose_hybrid_box(loh, box)
    assert a.dp[0, 0].overlaps(b.dp[0, 0]) and a.time.overlaps(b.time)
    # measured: radius 0.003 against 0.115
    assert float(a.dp[0, 0].rad()) < float(b.dp[0, 0].rad()) / 10
    chk = sample_enclosures(model, var.centre, var.basis, box_record([(-4e-3, 4e-3)], a), n=200)
    assert chk.failed == 0 and chk.inside == chk.n == 200


def test_lifted_rimless_wheel_multiplier_is_the_closed_form():
    model, var, _ = _problems("rimless_wheel")
    cf = closed_form(math.pi / 8, 0.08, 9.81, 1.0)
    res = enclose_hybrid_box(var, [ball_of(-1e-6, 1e-6)])
    assert res.dp[0, 0].contains(flint.arb(cf["multiplier"]))
    assert float(res.dp[0, 0].rad()) < 1e-5


def test_compass_gait_box_contracts_only_through_the_lift():
    """On a box of half-width 1.25e-4 the C^1 enclosure's norm bound is 1.9; the lift's is
    0.754 (the float DP's norm there is 0.747)."""
    model, var, loh = _problems("compass_gait")
    box = [ball_of(-1.25e-4, 1.25e-4)] * 3
    a, b = enclose_hybrid_box(var, box), enclose_hybrid_box(loh, box)
    assert norm_bound(b.dp, np.eye(3)) > 1 > 0.76 > norm_bound(a.dp, np.eye(3))
    stored = box_record([(-1.25e-4, 1.25e-4)] * 3, a)
    chk = sample_enclosures(model, var.centre, var.basis, stored, n=200)
    assert chk.failed == 0 and chk.inside == chk.n == 200


def test_a_lifted_certificate_verifies_and_names_its_method(vdp):
    _, var, _ = vdp
    res = certify_region(var, [-0.05], [0.05], [5], np.eye(1), workers=1, progress=False)
    assert res.certified and res.contraction < 0.1, res.reason
    doc = res.as_dict()
    assert doc["problem"]["dp_method"] == "variational"
    assert verify_region(doc, workers=1)[0]
    # the same file read as a C^1 Lohner proof: its recomputed DP is not inside the stored
    doc["problem"]["dp_method"] = "lohner"
    ok, why = verify_region(doc, workers=1)
    assert not ok and "does not contain the recomputed" in why, why
    doc["problem"]["dp_method"] = "taylor"
    ok, why = verify_region(doc, workers=1)
    assert not ok and "dp_method" in why, why


def test_the_lift_asked_of_a_cycle_with_a_window_is_refused_with_the_way_out():
    """The bag model's cycle crosses two events together: the lift (whose every event
    jumps V) cannot, and at_cycle says which option can."""
    from pathlib import Path

    model = load_model(f"{Path(__file__).parents[1]}/bench/region_review/bag_model.py"
                       ":build_twin")
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    assert HybridRegion.at_cycle(model, fp, "arb").dp_method == "lohner"
    with pytest.raises(ValueError, match="a window.*use --region-dp lohner"):
        HybridRegion.at_cycle(model, fp, "arb", "variational")
