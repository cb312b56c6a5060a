"""Adversarial review of the waves (:mod:`certify.region.cover`): each test is an attack
on the claim "a chain of wave ``w`` ends in ``S`` and the tiles proven by lower waves",
and asserts the safe outcome (the box is not covered, the file is rejected, the float
check counts the start against the proof)."""

from __future__ import annotations

import itertools
import random
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest

from certify.region import cover
from certify.region.cover import covered, earlier_tiles

S = [(-1.0, 1.0), (-1.0, 1.0)]


def _tiles(boxes, n=2):
    return np.array(boxes, dtype=float).reshape(len(boxes), n, 2)


# -- covered against an exact brute force ---------------------------------------------

def _truth(box, boxes):
    """Every point of ``box`` lies in one of the closed ``boxes`` (exact, in rationals):
    the arrangement of all endpoints cuts ``box`` into cells (points and open intervals
    per side) on which membership in each box is constant; each cell must be held."""
    q = [(Fraction(a), Fraction(b)) for a, b in box]
    if any(b < a for a, b in q):
        return True  # an empty box
    cuts = []
    for i, (lo, hi) in enumerate(q):
        inner = {Fraction(v) for k in boxes for v in k[i] if lo < Fraction(v) < hi}
        cuts.append(sorted(inner | {lo, hi}))
    shape = [2 * len(c) - 1 for c in cuts]  # piece 2r: the point c[r]; 2r+1: (c[r], c[r+1])
    held = np.zeros(shape, dtype=bool)
    for k in boxes:
        kq = [(Fraction(a), Fraction(b)) for a, b in k]
        if any(b < a for a, b in kq) or any(b < lo or hi < a for (a, b), (lo, hi) in
                                            zip(kq, q)):
            continue
        sl = []
        for (a, b), c in zip(kq, cuts):
            first = 0 if a <= c[0] else 2 * c.index(a)
            last = 2 * len(c) - 2 if b >= c[-1] else 2 * c.index(b)
            sl.append(slice(first, last + 1))
        held[tuple(sl)] = True
    return bool(held.all())


def _random_case(rng: random.Random, n: int):
    """A region and tiles cut from a random (non-grid) tiling, some dropped, shrunk by a
    double or inverted, some extra overlapping or degenerate boxes, and a query box."""
    cuts = [sorted({0.0, 1.0} | {rng.choice([rng.random(), rng.randint(1, 7) / 8])
                                for _ in range(rng.randint(1, 3))}) for _ in range(n)]
    # tile each side's cells, then merge random neighbours: tiles of unequal sizes
    cells = [list(zip(c, c[1:])) for c in cuts]
    boxes = [list(t) for t in itertools.product(*cells)]
    rng.shuffle(boxes)
    out = []
    for t in boxes:
        r = rng.random()
        if r < 0.12:
            continue  # a missing tile
        if r < 0.2:
            i = rng.randrange(n)
            a, b = t[i]
            t[i] = (a, np.nextafter(b, -1.0)) if rng.random() < 0.5 else (
                np.nextafter(a, 2.0), b)  # a gap of one double
        elif r < 0.24:
            i = rng.randrange(n)
            t[i] = (t[i][1], t[i][0])  # inverted: an empty box
        out.append(t)
    for _ in range(rng.randint(0, 3)):  # extra boxes, overlapping or degenerate
        t = []
        for _ in range(n):
            a, b = sorted(rng.choice([rng.random(), rng.randint(0, 8) / 8]) for _ in range(2))
            t.append((a, a) if rng.random() < 0.15 else (a, b))
        out.append(t)
    region = [(0.0, rng.choice([0.0, 0.25, 0.5]))] + [(0.0, 1.0)] * (n - 1)
    q = []
    for _ in range(n):
        a, b = sorted(rng.choice([rng.random(), rng.choice(sum(cuts, []))]) for _ in range(2))
        q.append((a, a) if rng.random() < 0.1 else (a, b))
    return region, out, q


@pytest.mark.parametrize("n", [2, 3])
def test_covered_never_claims_a_box_the_exact_brute_force_finds_uncovered(n):
    """Soundness: ``covered`` True implies covered in exact rationals; and on a box with
    no degenerate side it finds every cover (the search is not vacuously "False")."""
    rng = random.Random(1234 + n)
    agree = {True: 0, False: 0}
    for _ in range(1500 if n == 2 else 500):
        region, boxes, q = _random_case(rng, n)
        got = covered(q, region, _tiles(boxes, n))
        want = _truth(q, [region] + boxes)
        assert not got or want, (q, region, boxes)
        if all(a < b for a, b in q):
            assert got == want, (q, region, boxes)
        agree[want] += 1
    assert min(agree.values()) > 20, agree  # both outcomes were exercised


def test_nan_and_inverted_bounds_cover_nothing():
    nan = float("nan")
    box = [(0.25, 0.75), (0.25, 0.75)]
    far = [(5.0, 6.0), (5.0, 6.0)]  # S is far away
    for bad in ([(nan, 1.0), (0.0, 1.0)], [(0.0, nan), (0.0, 1.0)], [(1.0, 0.0), (0.0, 1.0)],
                [(nan, nan), (nan, nan)]):
        assert not covered(box, far, _tiles([bad]))
    assert not covered([(nan, 0.5), (0.25, 0.75)], S, _tiles([]))  # a NaN box
    assert not covered([(0.25, nan), (0.25, 0.75)], S, _tiles([[(-9.0, 9.0)] * 2]))
    assert not covered(box, [(nan, nan), (nan, nan)], _tiles([]))  # a NaN core


def test_signed_zero_closes_no_gap():
    """-0.0 == 0.0: tiles meeting at a signed zero cover; a double's gap beside it does not."""
    far = [(5.0, 6.0), (5.0, 6.0)]
    left, right = [(-1.0, -0.0), (-1.0, 1.0)], [(0.0, 1.0), (-1.0, 1.0)]
    box = [(-0.5, 0.5), (-0.5, 0.5)]
    assert covered(box, far, _tiles([left, right]))
    tiny = float.fromhex("0x0.0000000000001p-1022")  # the least positive double
    assert not covered(box, far, _tiles([left, [(tiny, 1.0), (-1.0, 1.0)]]))
    assert not covered(box, far, _tiles([[(-1.0, -tiny), (-1.0, 1.0)], right]))


def test_tiles_touching_at_faces_or_corners_only_cover_no_interior():
    far = [(5.0, 6.0), (5.0, 6.0)]
    quads = [[(-1.0, 0.0), (-1.0, 0.0)], [(0.0, 1.0), (-1.0, 0.0)], [(-1.0, 0.0), (0.0, 1.0)],
             [(0.0, 1.0), (0.0, 1.0)]]
    box = [(-0.5, 0.5), (-0.5, 0.5)]
    assert covered(box, far, _tiles(quads))
    for k in range(4):  # any quadrant missing: the box is not covered
        assert not covered(box, far, _tiles(quads[:k] + quads[k + 1:]))
    # boxes that meet the box's closure only at its faces and corners
    ring = [[(0.5, 1.0), (-1.0, 1.0)], [(-1.0, -0.5), (-1.0, 1.0)], [(-1.0, 1.0), (0.5, 1.0)],
            [(-1.0, 1.0), (-1.0, -0.5)]]
    assert not covered(box, far, _tiles(ring))


def test_degenerate_tiles_hold_no_full_dimensional_box():
    """Hopper-style tiles, a side of zero width: a slab of them covers no full box (and
    a box in their plane is not claimed either: the search is conservative there)."""
    far = [(5.0, 6.0), (5.0, 6.0)]
    slices = [[(0.0, 1.0), (y, y)] for y in np.linspace(0.0, 1.0, 257)]
    assert not covered([(0.25, 0.75), (0.25, 0.75)], far, _tiles(slices))
    flat = [(0.25, 0.75), (0.5, 0.5)]
    assert not covered(flat, far, _tiles([[(0.0, 1.0), (0.0, 0.5)]]))  # its face only
    assert not covered(flat, far, _tiles([[(0.0, 0.5), (0.5, 0.5)]]))  # half of it


def test_the_search_budget_says_not_covered_when_spent(monkeypatch):
    """A cover that needs more pieces than the budget is reported uncovered, never
    covered; many overlapping tiles do not fool the bookkeeping."""
    far = [(5.0, 6.0), (5.0, 6.0)]
    grid = [[(i / 8, (i + 1) / 8), (j / 8, (j + 1) / 8)] for i in range(8) for j in range(8)]
    box = [(0.0, 1.0), (0.0, 1.0)]
    assert covered(box, far, _tiles(grid))
    monkeypatch.setattr(cover, "MAX_PIECES", 5)
    assert not covered(box, far, _tiles(grid))
    monkeypatch.undo()
    rng = np.random.default_rng(7)  # 400 overlapping random boxes around one hole
    lo = rng.uniform(0, 1, (400, 2))
    many = np.stack([lo, lo + rng.uniform(0, 0.3, (400, 2))], axis=-1)
    hole = np.array([0.5, 0.5])
    keep = ~np.all((many[:, :, 0] <= hole) & (hole <= many[:, :, 1]), axis=1)
    assert not covered(box, far, many[keep])


def test_a_link_across_a_long_row_of_tiles_is_searched_without_recursion():
    """A link over 600 tiles in a row needs 600 nested cuts: the search must find the
    cover (it overflowed Python's recursion limit, a crash of verify and certify)."""
    row = [[(2.0 + i, 3.0 + i), (0.0, 1.0)] for i in range(600)]
    assert covered([(2.0, 602.0), (0.25, 0.75)], S, _tiles(row))
    assert not covered([(2.0, 602.5), (0.25, 0.75)], S, _tiles(row))


def test_earlier_tiles_ignore_error_outside_and_same_or_higher_waves():
    chains = [{"box": [(0, 1), (0, 1)], "links": [[]], "wave": 3},
              {"box": [(1, 2), (0, 1)], "links": [[]], "wave": 2},
              {"box": [(2, 3), (0, 1)], "links": [], "error": "x"},
              {"box": [(3, 4), (0, 1)], "links": [], "outside": True},
              {"box": [(4, 5), (0, 1)], "links": [[]]}]
    assert earlier_tiles(chains, 2).tolist() == [[[4, 5], [0, 1]]]
    assert earlier_tiles(chains, 0).shape == (0, 2, 2)
    for bad in (True, 2.0, -1, "1", None):
        with pytest.raises(ValueError):
            earlier_tiles([dict(chains[0], wave=bad)], 5)


# -- stored chains checked without the model (hand-made files) -------------------------

flint = pytest.importorskip("flint")  # the links are read as balls

def _hand_doc(lower, upper, counts, chains):
    from certify.region.schema import plan_checked

    drops = {"lower": [v.hex() for v in lower], "upper": [v.hex() for v in upper],
             "counts": counts, "max_links": 4, "min_side": 1 / (2 * max(counts)), "shrink": 1.0}
    doc = {"drops": drops, "drops_converge": all("error" not in c for c in chains)}
    parsed = [dict(c, box=[(float(a), float(b)) for a, b in c["box"]]) for c in chains]
    return doc, plan_checked(drops, 2), parsed


def _link(box):
    return [[float(a).hex(), float(b).hex()] for a, b in box]


def _stored(doc, plan, chains):
    from certify.region.certificate import _stored_chains

    return _stored_chains(doc, plan, chains, S)[1]


def test_hand_made_waves_accept_a_true_cover_and_reject_a_gap_or_a_cycle():
    """D = [1, 3] x [-1, 1] right of S = [-1, 1]^2: tile A = [1, 2] x [-1, 1] of wave 1
    ends inside S; tile B = [2, 3] x [-1, 1] of wave 2 ends across S's edge into A."""
    a = {"box": [(1.0, 2.0), (-1.0, 1.0)], "links": [_link([(-0.5, 0.5)] * 2)], "wave": 1}
    b = {"box": [(2.0, 3.0), (-1.0, 1.0)], "links": [_link([(0.5, 1.5), (-0.5, 0.5)])],
         "wave": 2}
    assert _stored(*_hand_doc([1.0, -1.0], [3.0, 1.0], [2, 1], [a, b])) is None
    assert _stored(*_hand_doc([1.0, -1.0], [3.0, 1.0], [2, 1], [a, dict(b, wave=10 ** 30)])
                   ) is None  # only the order of the waves matters
    for bad_a, bad_b, what in (
            (a, dict(b, wave=1), "not covered"),  # B in A's wave: A is not earlier
            (dict(a, wave=3), b, "not covered"),  # A of a later wave than B
            (a, dict(b, links=[_link([(0.5, 2.0 + 2 ** -40), (-0.5, 0.5)])]), "not covered"),
            (a, dict(b, links=[_link([(0.5, 1.5), (-0.5, 1.0 + 2 ** -52)])]), "not covered"),
            ({"box": a["box"], "links": a["links"], "error": "x"}, b, "not covered"),
            (dict(a, wave=2), dict(b, wave=2), "not covered")):  # leaning on each other
        doc, plan, chains = _hand_doc([1.0, -1.0], [3.0, 1.0], [2, 1], [bad_a, bad_b])
        why = _stored(doc, plan, chains)
        assert why is not None and what in why, (bad_a, bad_b, why)


def test_hand_made_waves_on_a_degenerate_d_lean_on_nothing_of_zero_width():
    """Hopper-style D = [1, 3] x {0.5}: a link of full width, or in D's own line, is
    not covered by the zero-width tiles of the lower wave."""
    a = {"box": [(1.0, 2.0), (0.5, 0.5)], "links": [_link([(-0.5, 0.5)] * 2)], "wave": 1}
    for link in ([(0.5, 1.5), (0.25, 0.75)], [(0.5, 1.5), (0.5, 0.5)]):
        b = {"box": [(2.0, 3.0), (0.5, 0.5)], "links": [_link(link)], "wave": 2}
        why = _stored(*_hand_doc([1.0, 0.5], [3.0, 0.5], [2, 1], [a, b]))
        assert why is not None and "not covered" in why, why


# -- the float check -------------------------------------------------------------------

def _follow(maps, chains, start):
    """:func:`.hybrid_sampling._follow` in the identity chart with a fake return map
    (``maps``: the successive float images)."""
    from certify.region.hybrid_sampling import _follow as follow

    seq = iter(maps)
    rm = SimpleNamespace(evaluate=lambda y, jacobian, guess: SimpleNamespace(
        y1=np.array(next(seq), dtype=float)))
    eye, zero = np.eye(2), np.zeros(2)
    tiles = _tiles([c["box"] for c in chains])

    def box(pairs):
        return np.array([[float.fromhex(v) for v in p] for p in pairs])

    return follow(rm, 0.0, zero, eye, eye, np.array(start, dtype=float), chains[0], chains,
                  tiles, np.array(S), box)


def test_the_float_check_follows_only_to_lower_proven_waves():
    a = {"box": [(1.0, 2.0), (-1.0, 1.0)], "links": [_link([(0.5, 2.0), (-1.0, 1.0)])],
         "wave": 1}
    b = {"box": [(2.0, 3.0), (-1.0, 1.0)], "links": [_link([(1.0, 2.0), (-1.0, 1.0)])],
         "wave": 2}
    # B's point lands in A (wave 1), A's lands in A again: not a lower wave, no end
    assert _follow([(1.5, 0.0), (1.5, 0.0)], [b, a], (2.5, 0.0)) == np.inf
    # ... and into S it ends, inside every link
    assert _follow([(1.5, 0.0), (0.5, 0.0)], [b, a], (2.5, 0.0)) <= 0
    # A unproven: landing in it is not an end
    err = {"box": a["box"], "links": [], "error": "x"}
    assert _follow([(1.5, 0.0)], [b, err], (2.5, 0.0)) == np.inf
    # B's point lands in another tile of wave 2: not earlier
    c = dict(b, box=[(1.0, 2.0), (-1.0, 1.0)])
    assert _follow([(1.5, 0.0)], [b, c], (2.5, 0.0)) == np.inf


def test_a_nan_float_image_is_not_inside_a_link():
    a = {"box": [(1.0, 2.0), (-1.0, 1.0)], "links": [_link([(-0.5, 0.5)] * 2)]}
    assert not _follow([(float("nan"), 0.0)], [a], (1.5, 0.0)) <= 1e-9


def test_a_file_of_many_waves_is_checked_in_memory_of_one(monkeypatch):
    """Each chain its own wave (400 tiles): the earlier tiles of every wave are a prefix
    of one array (0.3 MB traced); a copy per wave held 400^2 / 2 boxes at once (2.8 MB;
    of the 32768 tiles a file may hold, 17 GB)."""
    import tracemalloc

    m = 400
    chains = [{"box": [(float(i), float(i + 1)), (0.0, 1.0)],
               "links": [_link([(-0.5, 0.5)] * 2)], "wave": i + 1} for i in range(m)]
    doc, plan, parsed = _hand_doc([0.0, 0.0], [float(m), 1.0], [m, 1], chains)
    tracemalloc.start()
    try:
        assert _stored(doc, plan, parsed) is None
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1.5e6, peak
    got = earlier_tiles(parsed, 200)
    assert got.shape == (199, 2, 2) and got[-1].tolist() == [[198, 199], [0, 1]]
