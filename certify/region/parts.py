"""Which tiles a shard of a drop-set proof owns, and exact checks of what its chains tile.

A :class:`.chain.ChainPlan`'s set ``D`` is cut into the grid of ``plan.counts`` tiles
(:func:`.intervals.grid`, in its order); shard ``i`` of ``N`` owns the grid tiles of
index ``k`` with ``k mod N == i`` (:mod:`.shards` proves and merges them).  The checks
here need no model: comparisons of doubles and rational arithmetic only.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Sequence

from .chain import ChainPlan, chains_tile, proves
from .intervals import grid

__all__ = ["Shard", "shard_tiles", "grid_tiles_set", "shard_covers", "proven_radius",
           "stored_tiling", "shard_name"]

Box = list[tuple[float, float]]


@dataclass(frozen=True)
class Shard:
    """Shard ``index`` of ``count`` (``0 <= index < count``)."""

    index: int
    count: int

    def as_dict(self) -> dict[str, int]:
        return {"index": self.index, "count": self.count}

    def __str__(self) -> str:
        return f"{self.index}/{self.count}"


def shard_tiles(plan: ChainPlan, shard: Shard) -> list[Box]:
    """The grid tiles shard ``shard`` owns (module docstring)."""
    return [list(t) for k, t in enumerate(grid(plan.lower, plan.upper, plan.counts))
            if k % shard.count == shard.index]


def _edges(plan: ChainPlan) -> list[list[float]]:
    """The grid's edges per side (its tiles' lower and upper ends)."""
    cells = grid(plan.lower, plan.upper, plan.counts)
    return [sorted({t[k][0] for t in cells} | {t[k][1] for t in cells})
            for k in range(len(plan.lower))]


def grid_tiles_set(plan: ChainPlan) -> str | None:
    """``None`` if the grid's edges increase strictly, as rationals, from ``D``'s lower
    to its upper end on every non-degenerate side (then its tiles tile ``D``)."""
    for k, e in enumerate(_edges(plan)):
        lo, hi = Fraction(plan.lower[k]), Fraction(plan.upper[k])
        if lo == hi:
            if e != [plan.lower[k]]:
                return f"side {k}: the grid leaves the degenerate side"
            continue
        q = [Fraction(v) for v in e]
        if len(q) != plan.counts[k] + 1 or q[0] != lo or q[-1] != hi or any(
                b <= a for a, b in zip(q, q[1:])):
            return f"side {k}: the grid's edges do not run from lower to upper"
    return None


def shard_covers(chains: Sequence[dict[str, Any]], plan: ChainPlan,
                 shard: Shard) -> str | None:
    """``None`` if the chains' tiles tile exactly the grid tiles that ``shard`` owns:
    each tile lies in one grid tile of the shard, and each grid tile of the shard is
    tiled by those in it (:func:`.chain.chains_tile`, rational arithmetic)."""
    if not 0 <= shard.index < shard.count:
        return f"shard {shard}: the index must be in [0, {shard.count})"
    edges = _edges(plan)
    strides = [math.prod(plan.counts[k + 1:]) for k in range(len(plan.counts))]
    owned = {k: t for k, t in enumerate(grid(plan.lower, plan.upper, plan.counts))
             if k % shard.count == shard.index}
    groups: dict[int, list[dict[str, Any]]] = {k: [] for k in owned}
    for j, c in enumerate(chains):
        box = c["box"]
        if len(box) != len(edges):
            return f"tile {j} has {len(box)} sides, the set {len(edges)}"
        k = 0
        for side, ((a, b), e, stride) in enumerate(zip(box, edges, strides)):
            if len(e) == 1:
                continue
            cell = bisect.bisect_right(e, a) - 1
            if not (0 <= cell < len(e) - 1 and e[cell] <= a and b <= e[cell + 1]):
                return f"tile {j} side {side} is not inside one grid tile"
            k += cell * stride
        if k not in groups:
            return f"tile {j} lies in grid tile {k}, which shard {shard} does not own"
        groups[k].append(c)
    for k, group in groups.items():
        lo, hi = [a for a, _ in owned[k]], [b for _, b in owned[k]]
        why = chains_tile(group, lo, hi)
        if why is not None:
            return f"grid tile {k}: {why}"
    return None


def proven_radius(chains: Sequence[dict[str, Any]], plan: ChainPlan) -> Fraction:
    """The largest ``rho`` with ``|x - c|_inf <= rho`` (``c`` the centre of ``D``, on
    its non-degenerate sides) covered by the proven tiles, exactly, when the chains
    tile ``D``: the inf-distance from ``c`` to the nearest unproven tile, at most ``D``'s
    half-width."""
    free = [k for k, (a, b) in enumerate(zip(plan.lower, plan.upper)) if a < b]
    centre = [(Fraction(plan.lower[k]) + Fraction(plan.upper[k])) / 2 for k in free]
    best = min((Fraction(plan.upper[k]) - c for k, c in zip(free, centre)),
               default=Fraction(0))
    for c in chains:  # a tile outside a chart set D is not covered by a chain
        if proves(c):
            continue
        dist = Fraction(0)
        for k, m in zip(free, centre):
            a, b = Fraction(c["box"][k][0]), Fraction(c["box"][k][1])
            dist = max(dist, a - m if a > m else (m - b if b < m else Fraction(0)))
        best = min(best, dist)
    return best


def shard_name(doc: dict[str, Any]) -> str:
    """``"I/N"`` of a certificate's ``shard`` field."""
    s = doc.get("shard") or {}
    return f"{s.get('index')}/{s.get('count')}"


def stored_tiling(doc: dict[str, Any], drops: ChainPlan,
                  chains: Sequence[dict[str, Any]]) -> str | None:
    """``None`` if the file's chains tile what it claims: its shard's grid tiles
    (:func:`shard_covers`) when it has a ``shard`` field, else all of ``D``."""
    if "shard" not in doc:
        why = chains_tile(chains, drops.lower, drops.upper)
        return None if why is None else f"the chains' tiles do not tile the set D: {why}"
    s = doc["shard"]
    if not (isinstance(s, dict) and set(s) == {"index", "count"}
            and all(type(s[k]) is int for k in s) and 0 <= s["index"] < s["count"]):
        return "malformed certificate: shard must be {index, count}, 0 <= index < count"
    why = shard_covers(chains, drops, Shard(s["index"], s["count"]))
    return None if why is None else f"the chains' tiles do not tile shard {shard_name(doc)}: {why}"
