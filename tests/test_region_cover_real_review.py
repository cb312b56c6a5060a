"""Adversarial review of the waves (:mod:`certify.region.cover`) on a real certificate
of waves, edited: each test is an attack on the claim "a chain of wave ``w`` ends in
``S`` and the tiles proven by lower waves" and asserts that verify rejects the file (or
that an honest round trip is accepted)."""

from __future__ import annotations

import copy
import json

import pytest

from certify.region.cover import covered, earlier_tiles

flint = pytest.importorskip("flint")

# -- a real certificate of waves, edited ----------------------------------------------



@pytest.fixture(scope="module")
def real(wave_chart):
    _, spec, res = wave_chart
    return spec, res.as_dict()


def _verify(doc):
    from certify.region import verify_region

    return verify_region(doc, workers=1, progress=False, trust_model=True)


def _box(pairs):
    return [(float.fromhex(a), float.fromhex(b)) for a, b in pairs]


def _leans(doc):
    """``(k, j)``: chain ``k`` of a wave above 0 whose last link is covered only with
    the help of tile ``j`` of a lower wave."""
    region = _box(doc["region"])
    chains = [dict(c, box=_box(c["box"])) for c in doc["chains"]]
    for k, c in enumerate(chains):
        w, last = c.get("wave", 0), _box(c["links"][-1])
        for j, d in enumerate(chains):
            rest = chains[:j] + chains[j + 1:]
            if d.get("wave", 0) < w and not covered(last, region, earlier_tiles(rest, w)):
                assert covered(last, region, earlier_tiles(chains, w))
                return k, j
    raise AssertionError("no chain leans on another tile")


def test_a_json_round_trip_of_the_waves_verifies(real):
    doc = json.loads(json.dumps(real[1]))
    assert {type(c.get("wave", 0)) for c in doc["chains"]} == {int}
    ok, why = _verify(doc)
    assert ok and "waves" in why, why


def test_a_cycle_of_two_tiles_is_rejected(real):
    doc = copy.deepcopy(real[1])
    k, j = _leans(doc)
    doc["chains"][j]["wave"] = doc["chains"][k]["wave"]  # j no longer earlier than k
    ok, why = _verify(doc)
    assert not ok and "not covered" in why, why
    doc["chains"][j]["wave"] = doc["chains"][k]["wave"] + 1  # k earlier than j
    ok, why = _verify(doc)
    assert not ok and "not covered" in why, why


def test_the_leaned_on_tile_stored_outside_d_is_no_cover(real):
    doc = copy.deepcopy(real[1])
    k, j = _leans(doc)
    doc["chains"][j] = {"box": doc["chains"][j]["box"], "links": [], "outside": True}
    doc["drops_converge"] = False
    ok, why = _verify(doc)
    assert not ok and ("not covered" in why or "outside" in why), why


def test_an_error_or_outside_chain_with_a_wave_is_rejected(real):
    doc = copy.deepcopy(real[1])
    k, j = _leans(doc)
    for extra in ({"error": "x"}, {"outside": True}):
        bad = copy.deepcopy(doc)
        bad["chains"][j].update(extra, wave=1)
        bad["drops_converge"] = False
        ok, why = _verify(bad)
        assert not ok and "fields" in why, why


def test_the_core_region_or_a_tile_edited_is_rejected(real):
    doc = real[1]
    k, j = _leans(doc)
    wider = copy.deepcopy(doc)  # S widened so the link would lie in it
    wider["region"] = [[(2 * a).hex(), (2 * b).hex()] for a, b in _box(doc["region"])]
    ok, why = _verify(wider)
    assert not ok and "tile the region" in why, why
    for edit in ("inf", "nan", "grow"):  # the tile it leans on widened or made infinite
        bad = copy.deepcopy(doc)
        (a, b), rest = _box(bad["chains"][j]["box"])[0], bad["chains"][j]["box"][1:]
        side = {"inf": ["-inf", "inf"], "nan": ["nan", b.hex()],
                "grow": [(a - (b - a)).hex(), b.hex()]}[edit]
        bad["chains"][j]["box"] = [side] + rest
        ok, why = _verify(bad)
        assert not ok and ("tile" in why or "malformed" in why), (edit, why)
    dup = copy.deepcopy(doc)  # the tile it leans on stored twice
    dup["chains"].append(copy.deepcopy(doc["chains"][j]))
    ok, why = _verify(dup)
    assert not ok and "tile" in why, why


def test_a_leaned_on_chain_with_a_shrunk_link_fails_its_recomputation(real):
    """Each tile a cover uses is proven by its own chain, recomputed in verify."""
    from certify.region.chain import recheck_task

    spec, doc = real
    k, j = _leans(doc)
    chain = dict(doc["chains"][j], box=_box(doc["chains"][j]["box"]))
    assert recheck_task((spec, chain)) is None
    lo, hi = _box(chain["links"][-1])[0]
    shrunk = copy.deepcopy(chain)
    shrunk["links"][-1][0] = [lo.hex(), (lo + (hi - lo) / 2).hex()]
    assert "does not contain" in recheck_task((spec, shrunk))


def _shards(doc, count):
    from certify.region.parts import Shard, shard_tiles
    from certify.region.schema import plan_checked

    plan = plan_checked(doc["drops"], len(doc["region"]))
    out = []
    for i in range(count):
        own = shard_tiles(plan, Shard(i, count))
        chains = [c for c in doc["chains"]
                  if any(all(a <= x and y <= b for (a, b), (x, y) in zip(t, _box(c["box"])))
                         for t in own)]
        out.append((f"s{i}", dict(copy.deepcopy(doc), chains=chains,
                                  shard={"index": i, "count": count})))
    return out


def test_a_shard_cannot_lean_on_the_tiles_of_another_shard(real):
    """Each shard file is verified alone: a cover by another shard's tile is no cover,
    and the merge rejects it; a chain copied in from that shard breaks the shard's
    tiling."""
    from certify.region.shards import merge_shards

    doc = real[1]
    k, j = _leans(doc)
    for count in (2, 3, 4):
        docs = _shards(doc, count)
        home = next(i for i, (_, d) in enumerate(docs) if doc["chains"][k] in d["chains"])
        if doc["chains"][j] not in docs[home][1]["chains"]:
            break
    else:
        pytest.skip("the leaning chain and its earlier tile share every shard")
    name, mine = docs[home]
    ok, why = _verify(mine)
    assert not ok and "not covered" in why, why
    res = merge_shards([docs[home]] + docs[:home] + docs[home + 1:], progress=False,
                       trust_model=True, workers=1)
    assert not res.ok and "not covered" in res.reason, res.reason
    borrowed = copy.deepcopy(mine)
    borrowed["chains"].append(copy.deepcopy(doc["chains"][j]))
    ok, why = _verify(borrowed)
    assert not ok and "does not own" in why, why
