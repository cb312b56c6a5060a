"""Adversarial review of chart sets D (``ChainPlan.chart``, ``--region-outer-chart``).

Each test is one attack on the claim "every point of D = y* + [lo, hi] converges", and
each must be rejected: outside tiles counted as proven by a merge, splits below the
plan's ``min_side``, charts written in non-canonical hex, starts of ``D`` in a tile
stored outside it, an overflowing chart, region options without ``--certify-region``,
forged and malformed files."""

from __future__ import annotations

import argparse
import copy
import json
import math
from fractions import Fraction
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.orbit.model import analyse_model  # noqa: E402
from certify.region import certify_region, chain, verify_region  # noqa: E402
from certify.region.certificate import _stored_chains  # noqa: E402
from certify.region.hybrid_map import HybridRegion  # noqa: E402
from certify.region.hybrid_sampling import sample_chains  # noqa: E402
from certify.region.schema import plan_checked  # noqa: E402
from certify.region.shards import merge_shards  # noqa: E402
from symhop.cli import main  # noqa: E402
from symhop.cli.region import _contradicted  # noqa: E402
from symhop.cli.region_any import hybrid_problem  # noqa: E402
from symhop.models import load_model  # noqa: E402

MODEL = Path(__file__).resolve().parents[1] / "bench" / "region_review" / "lift_model.py"
CHART = ((-5e-5, -1e-5), (5e-5, 1e-5))


@pytest.fixture(scope="module")
def chart():
    """The hostile loop's certified core and a chart set D (2 of its 9 grid tiles
    outside D), as in tests/test_region_chart.py."""
    model = load_model(f"{MODEL}:build")
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    spec = HybridRegion.at_cycle(model, fp, "arb", "variational")
    lo, hi = chain.chart_hull(spec.basis, *CHART)
    plan = chain.ChainPlan(lo, hi, (3, 3), max_links=24, min_side=1 / 3, shrink=1.0,
                           chart=CHART)
    res = certify_region(spec, [-1e-4] * 2, [1e-4] * 2, [1, 1], np.eye(2), workers=1,
                         progress=False, drops=plan)
    assert res.certified and res.drops_ok and res.outside_tiles == 2, res.chains
    return model, fp, spec, res


@pytest.fixture(scope="module")
def doc(chart):
    return chart[3].as_dict()


def _verify(d: dict) -> tuple[bool, str]:
    return verify_region(d, workers=1, progress=False, trust_model=True)


def _boxes(chains: list[dict]) -> list[dict]:
    return [dict(c, box=[(float.fromhex(a), float.fromhex(b)) for a, b in c["box"]])
            for c in chains]


# --- coverage: the hull and the plan's box -------------------------------------------

def _exact_inverse(m: list[list[Fraction]]) -> list[list[Fraction]]:
    n = len(m)
    a = [row[:] + [Fraction(int(i == j)) for j in range(n)] for i, row in enumerate(m)]
    for c in range(n):
        p = next(r for r in range(c, n) if a[r][c] != 0)
        a[c], a[p] = a[p], a[c]
        a[c] = [v / a[c][c] for v in a[c]]
        for r in range(n):
            if r != c and a[r][c] != 0:
                f = a[r][c]
                a[r] = [u - f * v for u, v in zip(a[r], a[c])]
    return [row[n:] for row in a]


def _exact_vertices(basis, lo, hi) -> list[list[Fraction]]:
    """The vertices of ``L^-1 [lo, hi]``, exactly (rational arithmetic)."""
    inv = _exact_inverse([[Fraction(v) for v in row] for row in basis])
    out = []
    for k in range(2 ** len(lo)):
        y = [Fraction(hi[i] if k >> i & 1 else lo[i]) for i in range(len(lo))]
        out.append([sum(r * v for r, v in zip(row, y)) for row in inv])
    return out


def test_the_hull_holds_the_exact_parallelepiped():
    """chart_hull against exact rational vertices, for skewed, ill-scaled and 3-d bases."""
    rng = np.random.default_rng(5)
    cases = [(((1.0, 0.3), (-0.7, 2.0)), CHART),
             (((1e-3, 1.0), (1.0, 1e-3 + 1e-9)), ((-1e-7, -3e-1), (2e-7, 1e-1)))]
    for _ in range(6):
        b = rng.normal(size=(3, 3))
        lo = -rng.uniform(1e-9, 1e-2, size=3)
        cases.append((tuple(map(tuple, b)), (tuple(lo), tuple(-lo * rng.uniform(0.1, 3)))))
    for basis, (lo, hi) in cases:
        zlo, zhi = chain.chart_hull(basis, lo, hi)
        for v in _exact_vertices(basis, lo, hi):
            assert all(Fraction(a) <= x <= Fraction(b) for a, x, b in zip(zlo, v, zhi))


def test_a_plan_box_that_holds_d_only_in_floats_is_rejected():
    """A plan box one double inside the hull, or the float (numpy) hull of D, is accepted
    only if it holds the exact parallelepiped."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        basis = tuple(map(tuple, rng.normal(size=(2, 2))))
        lo = tuple(-rng.uniform(1e-6, 1e-3, size=2))
        hi = tuple(rng.uniform(1e-6, 1e-3, size=2))
        zlo, zhi = chain.chart_hull(basis, lo, hi)
        tight = (math.nextafter(zlo[0], 0.0),) + zlo[1:]
        plan = chain.ChainPlan(tight, zhi, (1, 1), chart=(lo, hi))
        assert "does not hold" in chain.chart_checked(basis, plan, [])
        t = np.linalg.inv(np.array(basis))
        corners = np.array([[hi[i] if k >> i & 1 else lo[i] for i in range(2)]
                            for k in range(4)]) @ t.T
        plan = chain.ChainPlan(tuple(corners.min(axis=0)), tuple(corners.max(axis=0)),
                               (1, 1), chart=(lo, hi))
        if chain.chart_checked(basis, plan, []) is None:
            for v in _exact_vertices(basis, lo, hi):
                assert all(Fraction(a) <= x <= Fraction(b)
                           for a, x, b in zip(plan.lower, v, plan.upper))


def test_outside_tiles_split_below_the_grid_are_accepted_and_sound(chart, doc):
    """Only grid tiles are tested for ``outside`` by the search, but verify accepts any
    tile proven outside: sound (each is re-proven), so no level rule is needed."""
    spec = chart[2]
    d = copy.deepcopy(doc)
    d["drops"]["min_side"] = 1 / 12
    plan = plan_checked(d["drops"], 2)
    chains = []
    for c in _boxes(d["chains"]):
        if c.get("outside"):
            chains += [{"box": t, "links": [], "outside": True}
                       for t in chain.split_tile(c["box"])]
        else:
            chains.append(c)
    region = [(-1e-4, 1e-4)] * 2
    assert _stored_chains(d, plan, chains, region)[1] is None
    assert chain.chart_checked(spec.basis, plan, chains) is None
    lm = np.array(spec.basis)
    rng = np.random.default_rng(3)
    for c in chains:
        if c.get("outside"):
            z = rng.uniform(*np.array(c["box"]).T, size=(300, 2))
            y = z @ lm.T
            assert not np.all((y >= CHART[0]) & (y <= CHART[1]), axis=1).any()


def _plan_args(chart: str, tiles: int, split: int) -> argparse.Namespace:
    return argparse.Namespace(region_backend="arb", region_dp="variational",
                              region_outer=None, region_outer_chart=chart,
                              region_drop_tiles=tiles, region_split=split,
                              region_shrink=1.0, region_half=1e-4, region_boxes=1)


def test_the_clis_chart_plan_splits_only_to_min_side(chart, monkeypatch):
    model, fp = chart[0], chart[1]
    problem, *_, plan = hybrid_problem(_plan_args("-4e-4:4e-4,-1e-5:1e-5", 4, 1), model,
                                       SimpleNamespace(full=fp))
    assert plan.chart is not None and len(set(plan.counts)) > 1, plan.counts

    def no_enclosure(spec, box):  # every chain fails: the split rule alone decides
        raise RuntimeError("no enclosure here")

    monkeypatch.setattr("certify.region.problems.enclose_image", no_enclosure)
    chains = chain.certify_chains(problem, plan, [(-1e-4, 1e-4)] * 2, workers=1,
                                  progress=False)
    assert len(chains) <= plan.most_tiles()  # the bound the CLI checks
    why = _stored_chains({"drops_converge": False}, plan, chains, [(-1e-4, 1e-4)] * 2)[1]
    assert why is None, why


# --- forged files ---------------------------------------------------------------------

def _first(d: dict, outside: bool) -> int:
    return next(i for i, c in enumerate(d["chains"]) if bool(c.get("outside")) is outside)


def _forge(doc: dict, how: str) -> dict:
    d = copy.deepcopy(doc)
    ch, o, p = d["chains"], _first(d, True), _first(d, False)
    if how == "outside with an error":
        ch[o]["error"] = "none"
    elif how == "outside with links":
        ch[o]["links"] = copy.deepcopy(ch[p]["links"])
    elif how == "stale drops_converge":
        d["drops_converge"] = False
    elif how == "a proven tile dropped":
        del ch[p]
    elif how == "an outside tile twice":
        ch.append(copy.deepcopy(ch[o]))
    elif how == "an outside tile reversed":
        ch[o]["box"] = [[b, a] for a, b in ch[o]["box"]]
    elif how == "outside without a plan":
        d["drops"] = None
    elif how == "a proven tile called outside":
        ch[p] = {"box": ch[p]["box"], "links": [], "outside": True}
    elif how == "the basis negated":
        d["problem"]["basis"] = [[(-float.fromhex(v)).hex() for v in r]
                                 for r in d["problem"]["basis"]]
    else:
        raise AssertionError(how)
    return d


@pytest.mark.parametrize("how, message", [
    ("outside with an error", "fields"),
    ("outside with links", "not proven so"),
    ("stale drops_converge", "drops_converge"),
    ("a proven tile dropped", "do not tile"),
    ("an outside tile twice", "do not tile"),
    ("an outside tile reversed", "do not tile"),
    ("outside without a plan", "without the set D"),
    ("a proven tile called outside", "not proven so"),
    ("the basis negated", "does not contain the recomputed"),
])
def test_forged_chart_files_are_rejected(doc, how, message):
    ok, why = _verify(_forge(doc, how))
    assert not ok and message in why, why


@pytest.mark.parametrize("bad", [
    None, "0x1p-10", {"lo": 1}, [[]], [[], [], []],
    [["nan", "-0x1p-20"], ["0x1p-14", "0x1p-20"]],
    [["-inf", "-0x1p-20"], ["0x1p-14", "0x1p-20"]],
    [["-0x1p-14", "-0x1p-20"], ["inf", "0x1p-20"]],
    [["-0x1p-14", "0x1p-20"], ["0x1p-14", "0x1p-20"]],  # lo == hi
    [["-0x1p-14"], ["0x1p-14"]],
    [[-6e-5, -1e-5], [6e-5, 1e-5]],  # numbers, not hex strings
    [[True, False], [True, True]],
    [["-0x1p-14", "-0x1p-20", "-0x1p-20"], ["0x1p-14", "0x1p-20", "0x1p-20"]],
])
def test_malformed_charts_are_rejected(doc, bad):
    d = copy.deepcopy(doc)
    d["drops"]["chart"] = bad
    ok, why = _verify(d)
    assert not ok and "malformed" in why, why


def test_a_chart_that_reads_as_decimal_is_not_verified(doc):
    d = copy.deepcopy(doc)
    d["drops"]["chart"] = [["-0.0003", "-0.00008"], ["0.0003", "0.00008"]]
    assert float.fromhex("0.0003") < 5e-5  # what verify proves, not 3e-4
    ok, why = _verify(d)
    assert not ok, why


# --- shards and the merge ------------------------------------------------------------

@pytest.fixture(scope="module")
def merged(doc):
    d = copy.deepcopy(doc)
    d["shard"] = {"index": 0, "count": 1}
    return d, merge_shards([("shard-0-of-1", d)], progress=False, trust_model=True,
                           workers=1)


def test_a_chart_plan_in_one_shard_verifies_and_merges(merged):
    assert merged[1].ok, merged[1].reason


def test_the_merge_does_not_claim_outside_tiles(merged):
    d, res = merged
    chains = _boxes(d["chains"])
    centre = [0.5 * (float.fromhex(a) + float.fromhex(b))
              for a, b in zip(d["drops"]["lower"], d["drops"]["upper"])]
    nearest = min(max(max(a - m, m - b, 0.0) for (a, b), m in zip(c["box"], centre))
                  for c in chains if c.get("outside"))
    assert res.proven == sum(1 for c in chains if not c.get("outside"))
    assert res.radius <= nearest, (res.radius, nearest)


# --- the float check after a certified run -------------------------------------------

def test_a_start_of_d_in_an_outside_tile_contradicts_the_proof(chart):
    model, _, spec, res = chart
    chains = copy.deepcopy(res.chains)
    centre = [0.0, 0.0]
    k = next(i for i, c in enumerate(chains) if not c.get("outside") and all(
        a <= m <= b for (a, b), m in zip(c["box"], centre)))
    chains[k] = {"box": chains[k]["box"], "links": [], "outside": True}  # a wrong proof
    assert not chain.outside_chart(spec.basis, chains[k]["box"], CHART)
    chk = sample_chains(model, spec, chains, res.drops, 400, res.region)
    assert chk["misplaced"] > 0, chk
    assert _contradicted(chk, "the chained tiles' links") is not None, chk


def test_float_maps_from_the_tiles_shared_faces_follow_their_chains(chart):
    """Starts within 1e-12 of a face two proven tiles share follow the chain of the
    tile sample_chains picks for them (either tile's chain holds a point of the face)."""
    model, _, spec, res = chart
    proven = [c for c in res.chains if not c.get("outside")]
    a, b = next((a, b) for a in proven for b in proven
                if a["box"][0][1] == b["box"][0][0] and a["box"][1] == b["box"][1])
    face = a["box"][0][1]
    thin = SimpleNamespace(chart=None, lower=(face - 1e-12, a["box"][1][0]),
                           upper=(face + 1e-12, a["box"][1][1]))
    chk = sample_chains(model, spec, res.chains, thin, 200, res.region, seed=99)
    assert chk["inside"] == chk["samples"] and chk["uncovered"] == 0, chk
    assert chk["worst_excess"] < 0, chk


# --- the command line -----------------------------------------------------------------

ORBIT = ["orbit", "--model", "compass_gait", "--certify-region", "--region-samples", "0"]


@pytest.mark.parametrize("extra, message", [
    (["--json", "--region-outer-chart=a:b"], "--region-outer-chart"),
    (["--region-outer-chart=-1e-3:1e-3:2e-3"], "--region-outer-chart"),
    (["--region-outer-chart=-1e-3:1e-3", "--region-shard", "0/2"], "--region-shard"),
    (["--json", "--region-outer-chart=-1e-3:1e-3", "--region-shard", "0/2"],
     "--region-shard"),
    (["--region-outer-chart=-1e-3:1e-3", "--region-drops", "1e-3"], "--region-drops"),
    (["--region-outer-chart=nan:1e-3"], "--region-outer-chart"),
    (["--region-backend", "arb", "--region-outer-chart=-1e-3:1e-3", "--region-drop-tiles",
      "64"], "--region-outer-chart"),  # too many tiles, refused before any proof work
])
def test_bad_chart_options_exit_2_writing_nothing(tmp_path, capsys, extra, message):
    cert = tmp_path / "c.json"
    assert main([*ORBIT, "--certificate", str(cert), *extra]) == 2
    out, err = capsys.readouterr()
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert out == "" and not cert.exists()


def test_a_chart_whose_hull_overflows_names_the_option(tmp_path, capsys):
    cert = tmp_path / "c.json"
    assert main([*ORBIT, "--certificate", str(cert), "--region-outer-chart=-1e308:1e308"]) == 2
    err = capsys.readouterr().err
    assert "--region-outer-chart" in err and not cert.exists(), err


def test_a_chart_without_certify_region_is_refused(capsys):
    code = main(["orbit", "--model", "compass_gait", "--json", "--region-outer-chart=a:b"])
    capsys.readouterr()
    assert code == 2


def test_the_doc_round_trips_its_chart(doc):
    d = json.loads(json.dumps(doc))
    plan = plan_checked(d["drops"], 2)
    assert plan.chart == CHART
