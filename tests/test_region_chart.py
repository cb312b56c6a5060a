"""A further set D given in the section's chart (``ChainPlan.chart``,
``--region-outer-chart``): the box of ``z`` that holds it, the grid tiles proven outside
it, a certificate of such a plan verified, and its tampered copies rejected."""

from __future__ import annotations

import copy
import itertools
from pathlib import Path

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.orbit.model import analyse_model  # noqa: E402
from certify.region import certify_region, verify_region  # noqa: E402
from certify.region.chain import ChainPlan, chart_checked, chart_hull, outside_chart  # noqa: E402
from certify.region.hybrid_map import HybridRegion  # noqa: E402
from certify.region.hybrid_sampling import sample_chains  # noqa: E402
from certify.region.intervals import grid  # noqa: E402
from symhop.cli import main  # noqa: E402
from symhop.models import load_model  # noqa: E402

MODEL = Path(__file__).resolve().parents[1] / "bench" / "region_review" / "lift_model.py"
SKEW = ((1.0, 0.3), (-0.7, 2.0))  # y - y* = L z, not axis-aligned
CHART = ((-2e-4, -1e-4), (2e-4, 1e-4))  # D = y* + [-2e-4, 2e-4] x [-1e-4, 1e-4]


def test_the_hull_holds_the_chart_box_and_outside_tiles_miss_it():
    lo, hi = chart_hull(SKEW, *CHART)
    t = np.linalg.inv(np.array(SKEW))
    rng = np.random.default_rng(0)
    ys = rng.uniform(CHART[0], CHART[1], size=(2000, 2))
    corners = np.array(list(itertools.product(*zip(*CHART))))
    for z in np.vstack([ys, corners]) @ t.T:
        assert np.all(np.array(lo) <= z) and np.all(z <= np.array(hi))
    tiles = grid(lo, hi, (6, 6))
    out = [tile for tile in tiles if outside_chart(SKEW, tile, CHART)]
    assert 0 < len(out) < len(tiles)  # the skew leaves corners of the hull outside D
    lm = np.array(SKEW)
    for tile in out:  # no point of an outside tile is in D
        zs = rng.uniform([a for a, _ in tile], [b for _, b in tile], size=(500, 2))
        y = zs @ lm.T
        inside = np.all((y >= CHART[0]) & (y <= CHART[1]), axis=1)
        assert not inside.any()


@pytest.fixture(scope="module")
def chart():
    """A certified core and a chart set D of the review's hostile loop (its Jordan basis
    is not axis-aligned: 2 of the 9 tiles of the hull are outside D)."""
    model = load_model(f"{MODEL}:build")
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    spec = HybridRegion.at_cycle(model, fp, "arb", "variational")
    chart = ((-5e-5, -1e-5), (5e-5, 1e-5))
    lo, hi = chart_hull(spec.basis, *chart)
    plan = ChainPlan(lo, hi, (3, 3), max_links=24, min_side=1 / 3, shrink=1.0, chart=chart)
    res = certify_region(spec, [-1e-4] * 2, [1e-4] * 2, [1, 1], np.eye(2), workers=1,
                         progress=False, drops=plan)
    assert res.certified, res.reason
    assert res.drops_ok and res.outside_tiles > 0, res.chains
    return model, spec, res


@pytest.fixture(scope="module")
def chart_doc(chart):
    return chart[2].as_dict()


def test_float_maps_from_d_follow_their_chains(chart):
    model, spec, res = chart
    chk = sample_chains(model, spec, res.chains, res.drops, 400, res.region)
    assert chk["inside"] == chk["samples"] == 400 and chk["uncovered"] == 0, chk


def test_a_shrunk_link_is_caught_by_the_float_maps(chart):
    model, spec, res = chart
    chains = copy.deepcopy(res.chains)
    c = next(c for c in chains if c["links"])
    mid = [0.5 * (float.fromhex(a) + float.fromhex(b)) for a, b in c["links"][0]]
    c["links"][0] = [[v.hex(), v.hex()] for v in mid]  # a point: no float map lands on it
    chk = sample_chains(model, spec, chains, res.drops, 400, res.region)
    assert chk["inside"] < chk["samples"], chk


def _verify(doc: dict) -> tuple[bool, str]:
    return verify_region(doc, workers=1, progress=False, trust_model=True)


def test_a_chart_plan_verifies(chart_doc):
    ok, why = _verify(chart_doc)
    assert ok, why
    assert chart_doc["drops"]["chart"]


def test_a_tile_called_outside_that_meets_d_is_rejected(chart_doc):
    doc = copy.deepcopy(chart_doc)
    k = next(i for i, c in enumerate(doc["chains"]) if not c.get("outside"))
    doc["chains"][k] = {"box": doc["chains"][k]["box"], "links": [], "outside": True}
    ok, why = _verify(doc)
    assert not ok and "not proven so" in why


def test_a_plan_box_that_does_not_hold_d_is_rejected(chart_doc):
    doc = copy.deepcopy(chart_doc)
    doc["drops"]["chart"][1][0] = (1e-3).hex()  # D wider than the tiled box
    ok, why = _verify(doc)
    assert not ok and "does not hold the chart set D" in why


def test_outside_tiles_without_a_chart_set_are_rejected(chart_doc):
    doc = copy.deepcopy(chart_doc)
    del doc["drops"]["chart"]
    ok, why = _verify(doc)
    assert not ok and "not a chart set" in why


@pytest.mark.parametrize("bad", ["yes", False, 1])
def test_the_outside_field_must_be_true(chart_doc, bad):
    doc = copy.deepcopy(chart_doc)
    k = next(i for i, c in enumerate(doc["chains"]) if c.get("outside"))
    doc["chains"][k]["outside"] = bad
    ok, why = _verify(doc)
    assert not ok and "outside" in why


def test_chart_checked_needs_a_basis():
    plan = ChainPlan((-1.0,), (1.0,), (1,), chart=((-0.5,), (0.5,)))
    assert "basis" in chart_checked(None, plan, [])


@pytest.mark.parametrize("extra, message", [
    (["--region-outer-chart", "1:2"], "must hold 0"),
    (["--region-outer-chart", "a:b"], "--region-outer-chart"),
    (["--region-outer-chart", "-1:1,-1:1"], "--region-outer-chart needs one LO:HI or 3"),
    (["--region-outer-chart=-1:1", "--region-outer=-1:1"], "not both"),
])
def test_bad_chart_sets_exit_2(extra, message, capsys):
    assert main(["orbit", "--model", "compass_gait", "--certify-region", *extra]) == 2
    assert message in capsys.readouterr().err


def test_a_chart_set_on_the_contact_path_exits_2(capsys):
    assert main(["orbit", "--certify-region", "--region-outer-chart=-1e-3:1e-3"]) == 2
    assert "--region-path events" in capsys.readouterr().err
