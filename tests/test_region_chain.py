"""Chains of sets into a certified core (certify.region.chain) and the C^0 re-wrap.

Known answer: Van der Pol (mu = 1) attracts every start ``(x, 0)`` with ``x`` near
the cycle's crossing ``x*``; a set ``D`` beyond ``S = x* +- 4e-3`` must be chained into
``S``, the chain must verify, and every tampering must be rejected.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region import VanDerPol, certify_region, verify_region  # noqa: E402
from certify.region.chain import ChainPlan, chains_tile, split_tile  # noqa: E402
from certify.region.problems import vdp_crossing_guess  # noqa: E402

X_STAR = 2.00861986087484


def test_split_tile_halves_only_the_free_sides_and_still_tiles():
    tile = [(3.5, 3.5), (-0.1, 0.1), (0.0, 0.3), (0.0, 0.0)]
    parts = split_tile(tile)
    assert len(parts) == 4
    chains = [{"box": p, "links": []} for p in parts]
    assert chains_tile(chains, [3.5, -0.1, 0.0, 0.0], [3.5, 0.1, 0.3, 0.0]) is None
    assert "volumes sum" in chains_tile(chains + chains[:1], [3.5, -0.1, 0.0, 0.0],
                                    [3.5, 0.1, 0.3, 0.0])
    moved = copy.deepcopy(chains)
    moved[0]["box"][0] = (3.4, 3.4)
    assert "degenerate side" in chains_tile(moved, [3.5, -0.1, 0.0, 0.0],
                                            [3.5, 0.1, 0.3, 0.0])


@pytest.fixture(scope="module")
def chained():
    x_star = vdp_crossing_guess(1.0)
    plan = ChainPlan((x_star + 0.05,), (x_star + 0.055,), (1,), max_links=4)
    res = certify_region(VanDerPol(), [x_star - 4e-3], [x_star + 4e-3], [1], np.eye(1),
                         workers=1, progress=False, drops=plan)
    return res


def test_a_set_outside_s_is_chained_into_it_and_verifies(chained):
    assert chained.certified and chained.drops_ok, chained.chains
    doc = chained.as_dict()
    ok, why = verify_region(doc, workers=1, progress=False)
    assert ok and "1 of 1 tiles proven" in why, why


def test_the_set_beyond_s_is_chained_in_a_wave_or_into_s_alone(chained):
    """D lies beyond S: its chain is of a wave above 0; into S alone (the benchmark's
    baseline) the same tile's chain has no wave and ends strictly inside S."""
    from certify.region.chain import certify_chains
    from certify.region.cover import chain_wave

    assert chain_wave(chained.chains[0]) > 0, chained.chains
    alone = certify_chains(VanDerPol(), chained.drops, chained.region, workers=1,
                           progress=False, waves=False)
    assert len(alone) == 1 and "wave" not in alone[0] and "error" not in alone[0], alone
    doc = dict(chained.as_dict(), chains=[dict(alone[0], box=[[a.hex(), b.hex()] for a, b in
                                                            alone[0]["box"]])])
    ok, why = verify_region(doc, workers=1, progress=False)
    assert ok, why


@pytest.mark.parametrize("edit, why", [
    (lambda d: d["chains"][0]["links"][-1].__setitem__(
        0, [d["chains"][0]["links"][-1][0][0]] * 2), "does not contain the recomputed"),
    (lambda d: d["chains"][0]["box"].__setitem__(0, [(2.06).hex(), (2.07).hex()]),
     "do not tile the set D"),
    (lambda d: d["chains"].pop(), "do not tile the set D"),
    (lambda d: d["drops"]["upper"].__setitem__(0, (2.3).hex()), "do not tile the set D"),
    (lambda d: d["chains"][0]["links"].__setitem__(-1, [[(2.5).hex(), (2.6).hex()]]),
     "the last link is not covered by S"),  # a chain of wave > 0: D lies beyond S
    (lambda d: d.__setitem__("drops_converge", False), "drops_converge"),
    (lambda d: d["chains"][0]["links"].clear(), "no links"),
    # edits of fields that verify must re-derive
    (lambda d: d.__setitem__("contraction_bound", float("nan")), "contraction_bound"),
    (lambda d: d.__setitem__("coordinates", ["zzz"]), "coordinates"),
    (lambda d: d.__setitem__("reason", "r = 0.3 rad proven"), "'reason'"),
])
def test_tampered_chains_are_rejected(chained, edit, why):
    doc = copy.deepcopy(chained.as_dict())
    edit(doc)
    ok, reason = verify_region(doc, workers=1, progress=False)
    assert not ok and why in reason, reason


def test_nothing_is_chained_when_s_is_not_certified():
    """A region that is not a contraction (here: P(S) is not inside S, S does not hold
    the fixed point) certifies nothing, and no chain is pursued into it."""
    plan = ChainPlan((X_STAR + 0.05,), (X_STAR + 0.06,), (1,))
    res = certify_region(VanDerPol(), [X_STAR + 0.01], [X_STAR + 0.02], [1], np.eye(1),
                         workers=1, progress=False, drops=plan)
    assert not res.certified and not res.drops_ok and res.chains == []
