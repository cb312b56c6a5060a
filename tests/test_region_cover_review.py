"""Adversarial review of the waves (:mod:`certify.region.cover`): each test is an attack
on the claim "a chain of wave ``w`` ends in ``S`` and the tiles proven by lower waves",
and asserts the safe outcome (the box is not covered, the file is rejected, the float
check counts the start against the proof)."""

from __future__ import annotations

import itertools
import random
from fractions import Fraction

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
