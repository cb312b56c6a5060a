"""Chains into the tiles proven before: a tile's chain may end in earlier proven tiles.

Claim.  The tiles of a full-dimensional set ``D`` are pursued in *waves* ordered by
their distance from ``S`` (:func:`wave_of`).  A chain of wave 0 ends strictly inside
``S`` (:mod:`.chain`).  A chain of wave ``w > 0`` ends in a link ``L_k`` covered by ``S``
and the tiles proven by chains of waves below ``w`` (:func:`covered`: every point of
``L_k`` lies in one of those closed boxes).  By induction on the wave, every orbit from
a proven tile enters ``S`` and converges: a point of ``L_k`` lies in ``S`` or in a tile
of a lower wave, whose own chain carries it on.  The induction is well founded because
the waves are integers at least 0 and each chain names its own.

Why.  Pursued into ``S`` alone, a tile far from ``S`` needs as many returns as the map
takes to carry it into ``S``; into the tiles already proven it needs about one or two.
On the compass gait's chart box +-5e-3 the stored chains need 1431 links this way
instead of 3216 (the same links, cut at the first one covered).

Every comparison is exact on doubles; a box the search cannot prove covered is
reported uncovered (sound: the chain then goes on, or fails).
"""

from __future__ import annotations

import bisect
import math
from typing import Any, Callable, Sequence

import numpy as np

__all__ = ["WAVE_RATIO", "wave_of", "covered", "earlier_tiles", "earlier_by_wave", "chain_wave",
           "proves", "entered"]

#: successive waves reach this factor farther from S's centre, in S's half-widths
WAVE_RATIO = 1.25

#: the most boxes the search of :func:`covered` looks at before it says "not covered"
MAX_PIECES = 20000

Box = Sequence[tuple[float, float]]


def wave_of(tile: Box, region: Box, ratio: float = WAVE_RATIO) -> int:
    """The wave of a tile: 0 if it lies in ``S``, else the least ``w`` with its farthest
    point within ``ratio^w`` half-widths of ``S``'s centre (in each coordinate)."""
    far = max(max(abs(a - (lo + hi) / 2), abs(b - (lo + hi) / 2)) / ((hi - lo) / 2)
              for (a, b), (lo, hi) in zip(tile, region))
    return 0 if far <= 1 else max(1, math.ceil(math.log(far) / math.log(ratio) - 1e-12))


def proves(chain: dict[str, Any]) -> bool:
    """A stored chain that proves its tile converges: no error, and not a tile stored
    outside a chart set ``D`` (which has no chain)."""
    return "error" not in chain and not chain.get("outside")


def chain_wave(chain: dict[str, Any]) -> int:
    """A stored chain's wave (0 when the field is absent)."""
    w = chain.get("wave", 0)
    if type(w) is not int or w < 0:
        raise ValueError(f"a chain's wave must be an integer >= 0, got {w!r}")
    return w


def entered(proven: Sequence[dict[str, Any]]) -> str:
    """What the proven chains end in, for a reader: ``S``, or ``S`` and the tiles of
    lower waves (with the waves that occur)."""
    top = max((chain_wave(c) for c in proven), default=0)
    return "S" if top == 0 else f"S or tiles proven in a lower wave (waves 0 to {top})"


def earlier_tiles(chains: Sequence[dict[str, Any]], wave: int) -> np.ndarray:
    """``(m, n, 2)`` boxes of the proven chains' tiles of waves below ``wave``."""
    return earlier_by_wave(chains)(wave)


def earlier_by_wave(chains: Sequence[dict[str, Any]]) -> Callable[[int], np.ndarray]:
    """:func:`earlier_tiles` of every wave from one array: the proven tiles in a stable
    order by wave, so that each wave's earlier tiles are a prefix (a view, not a copy;
    a file of many waves costs no more memory than one)."""
    proven = sorted((c for c in chains if proves(c)), key=chain_wave)
    waves = [chain_wave(c) for c in proven]
    n = len(chains[0]["box"]) if chains else 0
    boxes = np.array([c["box"] for c in proven], dtype=float).reshape(len(proven), n, 2)
    return lambda wave: boxes[:bisect.bisect_left(waves, wave)]


def covered(box: Box, region: Box, tiles: np.ndarray) -> bool:
    """Every point of ``box`` lies in the closed box ``region`` or in one of ``tiles``
    (``(m, n, 2)``), proven by splitting ``box`` along the faces of the boxes that
    overlap it; ``False`` if not proven."""
    b = np.asarray(box, dtype=float)
    cands = np.asarray(region, dtype=float).reshape(1, len(b), 2)
    if len(tiles):
        near = np.all((tiles[:, :, 0] < b[:, 1]) & (b[:, 0] < tiles[:, :, 1]), axis=1)
        cands = np.concatenate([cands, tiles[near]])
    return _covered(b, cands)


def _covered(b: np.ndarray, cands: np.ndarray) -> bool:
    """Depth first over the pieces, on a stack, not recursion (a link over a row of
    hundreds of tiles is cut hundreds deep).  A piece is cut by the first box that
    overlaps its interior; no piece below overlaps that box's interior again, so no
    box cuts twice along a path and no piece need carry the boxes left to it."""
    lo, hi = cands[:, :, 0], cands[:, :, 1]
    stack = [b]
    for _ in range(MAX_PIECES):
        if not stack:
            return True
        p = stack.pop()
        if np.any(np.all((lo <= p[:, 0]) & (p[:, 1] <= hi), axis=1)):
            continue
        meets = np.flatnonzero(np.all((lo < p[:, 1]) & (p[:, 0] < hi), axis=1))
        if not meets.size:
            return False
        stack += reversed(_slabs(p, cands[meets[0]]))
    return not stack


def _slabs(b: np.ndarray, k: np.ndarray) -> list[np.ndarray]:
    """The closed pieces of ``b`` outside the interior of ``k`` (they and ``b & k``
    cover ``b``)."""
    out, cur = [], b.copy()
    for i in range(len(b)):
        if cur[i, 0] < k[i, 0]:
            p = cur.copy()
            p[i, 1] = k[i, 0]
            out.append(p)
            cur[i, 0] = k[i, 0]
        if k[i, 1] < cur[i, 1]:
            p = cur.copy()
            p[i, 0] = k[i, 1]
            out.append(p)
            cur[i, 1] = k[i, 1]
    return out
