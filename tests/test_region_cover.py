"""Chains into the tiles proven before (:mod:`certify.region.cover`): the cover test
against brute force, the waves, a certificate of waves verified, and its tampered copies
rejected."""

from __future__ import annotations

import copy
import itertools

import numpy as np
import pytest

from certify.region.cover import covered, earlier_tiles, wave_of

S = [(-1.0, 1.0), (-1.0, 1.0)]


def _tiles(boxes):
    return np.array(boxes, dtype=float).reshape(len(boxes), 2, 2)


def test_a_box_across_two_adjacent_tiles_is_covered_and_a_gap_of_one_double_is_not():
    a, b = [(1.0, 2.0), (0.0, 1.0)], [(2.0, 3.0), (0.0, 1.0)]
    assert covered([(1.5, 2.5), (0.2, 0.8)], S, _tiles([a, b]))
    gap = [(np.nextafter(2.0, 3.0), 3.0), (0.0, 1.0)]
    assert not covered([(1.5, 2.5), (0.2, 0.8)], S, _tiles([a, gap]))


def test_s_and_tiles_cover_together_and_the_box_past_them_is_uncovered():
    ring = [(1.0, 2.0), (-1.0, 1.0)]
    assert covered([(0.5, 1.5), (-0.5, 0.5)], S, _tiles([ring]))
    assert not covered([(0.5, 1.5), (-0.5, 1.5)], S, _tiles([ring]))
    assert covered([(-0.5, 0.5), (-0.5, 0.5)], S, _tiles([]))
    assert not covered([(0.5, 1.5), (-0.5, 0.5)], S, _tiles([]))


def test_cover_agrees_with_brute_force_on_grids_with_holes():
    """On a grid of unit cells with some cells missing, a box is covered exactly when
    every cell its interior meets is present (or inside S)."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        present = rng.random((6, 6)) < 0.8
        cells = [[(i - 3.0, i - 2.0), (j - 3.0, j - 2.0)] for i in range(6) for j in range(6)
                 if present[i, j]]
        lo = rng.uniform(-3, 2.5, 2)
        box = [(lo[0], lo[0] + rng.uniform(0.1, 1.5)), (lo[1], lo[1] + rng.uniform(0.1, 1.5))]
        box = [(a, min(b, 3.0)) for a, b in box]
        want = True
        for i, j in itertools.product(range(6), range(6)):
            meets = all(c - 3.0 < b and a < c - 2.0 for (a, b), c in zip(box, (i, j)))
            in_s = all(-1 <= c - 3.0 and c - 2.0 <= 1 for c in (i, j))
            if meets and not present[i, j] and not in_s:
                # a missing cell the box's interior meets: uncovered unless S holds that part
                part = [(max(a, c - 3.0), min(b, c - 2.0)) for (a, b), c in zip(box, (i, j))]
                want = want and all(-1 <= a and b <= 1 for a, b in part)
        assert covered(box, S, _tiles(cells)) is want, (box, present)


def test_wave_of_counts_distance_from_s_in_its_half_widths():
    assert wave_of([(-0.5, 0.5), (0.0, 1.0)], S) == 0
    assert wave_of([(1.0, 1.2), (0.0, 0.1)], S) == 1  # 1.2 <= 1.25
    assert wave_of([(1.0, 1.3), (0.0, 0.1)], S) == 2
    assert wave_of([(0.0, 0.1), (-3.0, -2.9)], S) == 5  # 1.25^5 = 3.05


def test_earlier_tiles_take_proven_chains_of_lower_waves_only():
    chains = [{"box": [(0, 1), (0, 1)], "links": [[]]},
              {"box": [(1, 2), (0, 1)], "links": [[]], "wave": 2},
              {"box": [(2, 3), (0, 1)], "links": [], "error": "x", "wave": 1},
              {"box": [(3, 4), (0, 1)], "links": [], "outside": True}]
    assert earlier_tiles(chains, 2).tolist() == [[[0, 1], [0, 1]]]
    assert len(earlier_tiles(chains, 3)) == 2


flint = pytest.importorskip("flint")

from certify.region import verify_region  # noqa: E402
from certify.region.hybrid_sampling import sample_chains  # noqa: E402


@pytest.fixture(scope="module")
def waves(wave_chart):
    return wave_chart


def _verify(doc):
    return verify_region(doc, workers=1, progress=False, trust_model=True)


def _leaning(doc):
    """A chain of a wave above 0 whose last link is not inside S: it needs other tiles."""
    region = [(float.fromhex(a), float.fromhex(b)) for a, b in doc["region"]]
    for k, c in enumerate(doc["chains"]):
        last = [(float.fromhex(a), float.fromhex(b)) for a, b in c["links"][-1]] if c[
            "links"] else None
        if c.get("wave") and not all(lo < a and b < hi for (a, b), (lo, hi) in
                                     zip(last, region)):
            return k, last
    raise AssertionError("no chain leans on other tiles")


def test_a_certificate_of_waves_is_verified_and_its_chains_lean_on_earlier_tiles(waves):
    _, _, res = waves
    doc = res.as_dict()
    assert max(c.get("wave", 0) for c in doc["chains"]) > 1
    _leaning(doc)
    ok, why = _verify(doc)
    assert ok, why
    assert "waves" in why


def test_float_maps_follow_the_chains_through_earlier_tiles(waves):
    model, spec, res = waves
    chk = sample_chains(model, spec, res.chains, res.drops, 400, res.region)
    assert chk["inside"] == chk["samples"] == 400, chk


def test_a_chain_moved_to_wave_0_must_end_inside_s(waves):
    doc = copy.deepcopy(waves[2].as_dict())
    k, _ = _leaning(doc)
    del doc["chains"][k]["wave"]
    ok, why = _verify(doc)
    assert not ok and f"chain {k}" in why and "not inside" in why, why


def test_chains_that_lean_on_each_other_in_one_wave_are_rejected(waves):
    doc = copy.deepcopy(waves[2].as_dict())
    for c in doc["chains"]:
        if c.get("wave"):
            c["wave"] = 1  # wave 1 may lean on wave 0 alone
    ok, why = _verify(doc)
    assert not ok and "not covered" in why, why


def test_a_chain_whose_earlier_tile_is_unproven_is_rejected(waves):
    doc = copy.deepcopy(waves[2].as_dict())
    k, last = _leaning(doc)
    w = doc["chains"][k]["wave"]
    for c in doc["chains"]:
        box = [(float.fromhex(a), float.fromhex(b)) for a, b in c["box"]]
        if c.get("wave", 0) < w and all(a < hb and la < b for (a, b), (la, hb) in
                                        zip(box, last)):
            c["error"] = "return 1: not proven"  # the tile it leans on is not proven
            c.pop("wave", None)
    doc["drops_converge"] = False
    ok, why = _verify(doc)
    assert not ok and f"chain {k}" in why and "not covered" in why, why


@pytest.mark.parametrize("wave", [0, -1, True, "2", 1.5])
def test_a_wave_field_must_be_a_positive_integer(waves, wave):
    doc = copy.deepcopy(waves[2].as_dict())
    k, _ = _leaning(doc)
    doc["chains"][k]["wave"] = wave
    ok, why = _verify(doc)
    assert not ok and "'wave'" in why, why


def test_the_tiling_check_finds_every_overlap_that_brute_force_finds():
    """``intervals.tiles``' sweep along the first side against every pair, on random
    half-integer boxes (shared faces, degenerate sides, nested boxes)."""
    from certify.region.intervals import _overlap, grid

    rng = np.random.default_rng(3)
    for _ in range(2000):
        n = int(rng.integers(1, 4))
        boxes = [[(float(a), float(a + w)) for a, w in
                  zip(rng.integers(0, 6, n) / 2, rng.integers(0, 4, n) / 2)]
                 for _ in range(int(rng.integers(0, 12)))]
        brute = any(all(max(a1, a2) < min(b1, b2) for (a1, b1), (a2, b2) in zip(p, q))
                    for p, q in itertools.combinations(boxes, 2))
        assert (_overlap(boxes) is not None) is brute, boxes
    g = grid([0, 0, 0], [1, 1, 1], [30, 30, 30])
    assert _overlap(g) is None
    g[5] = [(0.0, g[905][0][1]), g[5][1], g[5][2]]  # reaches into its neighbour 905
    assert _overlap(g) == "boxes 5 and 905 overlap"
