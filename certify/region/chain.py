"""Chains of sets into a certified core: a rigorous region of attraction by pursuit.

Claim.  ``S`` is certified (:mod:`.certificate`: ``P`` contracts ``S`` into itself, so
every orbit of ``P`` from ``S`` converges to the cycle's fixed point).  ``D`` is a
further set (for the hopper the level drops ``{z0} x [-r, r]^2 x {0}^2``: the
section's chart, thin in three coordinates), tiled by boxes ``B``.  For each tile the
file stores boxes ``L_1, ..., L_k`` with

    P(B) in L_1,  P(L_1) in L_2,  ...,  P(L_{k-1}) in L_k,  L_k in int S,

each inclusion proven by a C^0 ball-arithmetic enclosure of ``P`` over the box on the
left (:func:`.problems.enclose_image`; the stored ``L_j`` are outward-rounded double
intervals).  Then ``P^k(x)`` is in ``S`` for every ``x`` in ``B`` and the orbit
converges.  No derivative is needed along the chain, and a C^0 enclosure through a
contact window is much tighter than a C^1 one (the hopper's windows make ``DP``'s
enclosure wide; the set itself stays narrow).

A set ``D`` given in the section's chart (``chart``: the box ``y* + [lo, hi]`` of the
chart ``y``, the parallelepiped ``L^-1 [lo, hi]`` in ``z``, :func:`chart_hull`) is held by
the plan's box of ``z``; a grid tile whose points are all outside ``D`` (``L tile``
misses ``[lo, hi]`` in some coordinate, in ball arithmetic) is stored as ``outside``
with no chain, and verify proves it outside again.  The stored tiles still tile the
plan's box, which holds ``D``; so every point of ``D`` lies in a chained tile.

A tile whose chain does not shrink (the next link is not smaller than the previous one
by ``shrink`` in the size ``max_i rad_i / rad(S)_i``) or whose enclosure fails is split
in two along each non-degenerate side, down to ``min_side``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence

from .cover import chain_wave, covered, earlier_tiles, proves, wave_of
from .intervals import ball_of, dump_ball, grid, load_ball, strictly_inside, tiles, within

__all__ = ["ChainPlan", "chart_hull", "chart_plan", "outside_chart", "chart_checked", "proves",
           "chain_task",
           "recheck_task", "certify_chains", "split_tile", "chains_tile", "chain_links_inside"]

Box = list[tuple[float, float]]


@dataclass(frozen=True)
class ChainPlan:
    """What to pursue: the set ``D`` (``lower``/``upper``, sides may be degenerate),
    ``counts`` first tiles per side, at most ``max_links`` returns per chain, tiles no
    narrower than ``min_side`` (relative to ``D``'s side), and the required shrink
    factor of a link's size from one return to the next.  ``chart``: ``D`` is the box
    ``y* + [chart[0], chart[1]]`` of the section's chart, held by ``lower``/``upper``
    (module docstring); ``None``: ``D`` is the box ``lower``/``upper`` itself."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    counts: tuple[int, ...]
    max_links: int = 6
    min_side: float = 1.0 / 64
    shrink: float = 0.7
    chart: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def sides_text(self) -> str:
        """``D``'s sides as a reader sees them: the chart set's (in ``y - y*``), or the
        box's."""
        sides = zip(self.lower, self.upper) if self.chart is None else zip(*self.chart)
        return " x ".join(f"[{a:.6g}, {b:.6g}]" for a, b in sides)

    def least(self) -> list[float]:
        """The width from which a side of a tile is still halved (:func:`split_tile`):
        twice ``min_side`` of ``D``'s side (0 on a degenerate side: never halved)."""
        return [2 * self.min_side * (b - a) for a, b in zip(self.lower, self.upper)]

    def most_tiles(self) -> int:
        """The most tiles the search can make: each side of a grid tile halved while it is
        at least :meth:`least` wide."""
        out = 1
        for a, b, c, w in zip(self.lower, self.upper, self.counts, self.least()):
            width, pieces = (b - a) / c, c
            while b > a and width >= w:
                width, pieces = width / 2, pieces * 2
            out *= pieces
        return out


def chart_hull(basis: Sequence[Sequence[float]], lo: Sequence[float],
               hi: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A box of ``z`` that holds ``L^-1 [lo, hi]`` (``L`` the doubles ``basis``, its
    inverse enclosed in ball arithmetic; the bounds rounded outward to doubles)."""
    from flint import arb_mat

    from .flow import mat_vec

    box = [ball_of(a, b) for a, b in zip(lo, hi)]
    z = mat_vec(arb_mat([list(r) for r in basis]).inv(), box)
    return (tuple(float.fromhex(dump_ball(v)[0]) for v in z),
            tuple(float.fromhex(dump_ball(v)[1]) for v in z))


def chart_plan(basis: Sequence[Sequence[float]], lo: Sequence[float], hi: Sequence[float],
               tiles: int, **kw: Any) -> ChainPlan:
    """The plan of the chart set ``y* + [lo, hi]``: the box of ``z`` that holds it
    (:func:`chart_hull`), ``tiles`` first tiles along its widest side and as many as
    make them about as wide along the others; ``kw`` the plan's other fields."""
    zlo, zhi = chart_hull(basis, lo, hi)
    widest = max(b - a for a, b in zip(zlo, zhi))
    if not math.isfinite(widest):
        raise ValueError("the box of z that holds the chart set is not finite")
    counts = tuple(max(1, math.ceil(tiles * (b - a) / widest - 1e-9)) for a, b in zip(zlo, zhi))
    return ChainPlan(zlo, zhi, counts, chart=(tuple(lo), tuple(hi)), **kw)


def outside_chart(basis: Sequence[Sequence[float]], tile: Sequence[tuple[float, float]],
                  chart: tuple[Sequence[float], Sequence[float]]) -> bool:
    """Every point of the tile of ``z`` is outside the chart box: ``L tile`` lies beyond
    ``[lo, hi]`` in some coordinate (proven in ball arithmetic; ``False`` if not)."""
    from flint import arb, arb_mat

    from .flow import mat_vec

    y = mat_vec(arb_mat([list(r) for r in basis]), [ball_of(a, b) for a, b in tile])
    return any(bool(v > arb(b)) or bool(v < arb(a)) for v, a, b in zip(y, *chart))


def _size(box: Sequence[tuple[float, float]], region: Sequence[tuple[float, float]]) -> float:
    """``max_i (hi_i - lo_i) / (S_hi_i - S_lo_i)``: how many ``S`` a box is wide."""
    return max((b - a) / (rb - ra) for (a, b), (ra, rb) in zip(box, region))


def _as_box(pairs: Sequence[Sequence[str]]) -> Box:
    return [(float.fromhex(a), float.fromhex(b)) for a, b in pairs]


def _inside(pairs: Sequence[Sequence[str]], region: Sequence[tuple[float, float]]) -> bool:
    return all(strictly_inside(load_ball(v), lo, hi) for v, (lo, hi) in zip(pairs, region))


def chart_checked(basis: Any, drops: ChainPlan, chains: Sequence[dict[str, Any]]
                  ) -> str | None:
    """``None`` if the plan's box of ``z`` holds the chart set ``D`` and every tile
    stored as ``outside`` is proven outside it again (module docstring); a plan without
    a chart set has no outside tiles."""
    chart = drops.chart
    if chart is None:
        return (None if not any(c.get("outside") for c in chains)
                else "a tile is stored outside D, but D is not a chart set")
    if basis is None:
        return "a chart set D needs the events path's chart basis L (problem.basis)"
    lo, hi = chart_hull(basis, *chart)
    if not all(a <= c and d <= b for a, b, c, d in zip(drops.lower, drops.upper, lo, hi)):
        return "the plan's box of z does not hold the chart set D (L^-1 of its box)"
    for k, c in enumerate(chains):
        if c.get("outside") and (c.get("links") or "error" in c
                                 or not outside_chart(basis, c["box"], chart)):
            return f"chain {k}: its tile is stored outside the chart set D, not proven so"
    return None


def chain_task(task: tuple[Any, Box, Box, int, float, Any, Any]) -> dict[str, Any]:
    """Worker: pursue one tile (module docstring); errors become data.

    Returns ``{"box", "links"}`` (the last link strictly inside ``S``, or with ``cover``
    = ``(wave, tiles)`` covered by ``S`` and those earlier proven tiles: then ``"wave"``
    is stored too, :mod:`.cover`), ``{"box", "links": [], "outside": True}`` for a grid
    tile outside a chart set ``D``, or, on failure, ``{"box", "links", "error"}``."""
    from .problems import enclose_image
    from .workers import die_with_parent

    die_with_parent()
    spec, tile, region, max_links, shrink, chart, cover = task
    if chart is not None and outside_chart(spec.basis, tile, chart):
        return {"box": tile, "links": [], "outside": True}
    links: list[list[list[str]]] = []
    cur: Box = list(tile)
    wave = {} if cover is None or cover[0] == 0 else {"wave": cover[0]}
    for k in range(max_links):
        try:
            image = enclose_image(spec, [ball_of(a, b) for a, b in cur])
        except (RuntimeError, ValueError) as exc:  # a failed proof step, not a crash
            return {"box": tile, "links": links, "error": f"return {k + 1}: {exc}"}
        stored = [dump_ball(v) for v in image]
        links.append(stored)
        nxt = _as_box(stored)
        if _inside(stored, region) or (wave and covered(nxt, region, cover[1])):
            return {"box": tile, "links": links, **wave}
        if k > 0 and _size(nxt, region) > shrink * _size(cur, region):
            return {"box": tile, "links": links,
                    "error": f"return {k + 1}: the image does not shrink "
                             f"({_size(cur, region):.3g} -> {_size(nxt, region):.3g} S)"}
        cur = nxt
    return {"box": tile, "links": links, "error": f"not inside S after {max_links} returns"}


def split_tile(tile: Box, least: Sequence[float] | None = None) -> list[Box]:
    """Halve every non-degenerate side, or with ``least`` only the sides at least that
    wide (:meth:`ChainPlan.least`: so no side goes below the plan's ``min_side``); the
    midpoint is one double, shared by both halves, so the pieces tile the tile exactly."""
    out: list[Box] = [[]]
    for k, (a, b) in enumerate(tile):
        if a == b or (least is not None and b - a < least[k]):
            out = [t + [(a, b)] for t in out]
            continue
        m = 0.5 * (a + b)
        out = [t + [side] for t in out for side in ((a, m), (m, b))]
    return out


def certify_chains(spec: Any, plan: ChainPlan, region: Sequence[tuple[float, float]], *,
                   scheduler: Any = None, workers: int | None = None,
                   progress: bool = True, start: Sequence[Box] | None = None,
                   report: Callable[[int, int, int, int, int], Any] | None = None,
                   waves: bool = True) -> list[dict[str, Any]]:
    """Pursue every tile of ``plan`` (or of ``start``, some of its grid tiles: a shard,
    :mod:`.shards`); a failed tile is split (:func:`split_tile`: each side while it is
    at least twice ``plan.min_side`` of ``D``'s); only failed tiles are split.  A
    full-dimensional ``D`` is pursued in waves, each wave's chains ending in ``S`` or in
    the tiles proven by the waves before (:mod:`.cover`); a ``D`` with a degenerate side
    (the hopper's level drops) into ``S`` alone.  Returns one result per final tile
    (those with ``"error"`` are not proven); the tiles always tile ``D`` (the union of
    ``start``).  ``report(level, run, final, proven, split)`` after each level (counted
    on through the waves): tiles run, of them final and proven, and split tiles queued
    next.  ``waves=False`` pursues every tile into ``S`` alone (the benchmark's
    baseline)."""
    reg: Box = [(float(a), float(b)) for a, b in region]
    first = grid(plan.lower, plan.upper, plan.counts) if start is None else start
    if not waves or not all(a < b for a, b in zip(plan.lower, plan.upper)):
        return _pursue(spec, plan, reg, [list(t) for t in first], None, 0,
                       scheduler, workers, progress, report)[0]
    by_wave: dict[int, list[Box]] = {}
    for t in first:
        by_wave.setdefault(wave_of(t, reg), []).append(list(t))
    done: list[dict[str, Any]] = []
    level = 0
    for w in sorted(by_wave):
        cover = (w, earlier_tiles(done, w))
        more, levels = _pursue(spec, plan, reg, by_wave[w], cover, level, scheduler,
                               workers, progress, report)
        level += levels
        done += more
    return done


def _pursue(spec: Any, plan: ChainPlan, reg: Box, pending: list[Box], cover: Any,
            level0: int, scheduler: Any, workers: int | None, progress: bool,
            report: Callable[[int, int, int, int, int], Any] | None
            ) -> tuple[list[dict[str, Any]], int]:
    """:func:`certify_chains` of the tiles ``pending``, all with one ``cover`` (levels
    reported from ``level0``): the results and the number of levels run."""
    from certify.orbit.sweep import run_tasks

    full = [(b - a) for a, b in zip(plan.lower, plan.upper)]
    least = plan.least()
    done: list[dict[str, Any]] = []
    level = 0
    wave = "" if cover is None else f"wave {cover[0]}, "
    while pending:
        results = run_tasks(chain_task, [(spec, t, reg, plan.max_links, plan.shrink,
                                          plan.chart if level == 0 else None, cover)
                                         for t in pending], scheduler=scheduler,
                            workers=workers, progress=progress,
                            desc=f"drop tiles ({wave}level {level})")
        pending = []
        final = proven = 0
        for res in results:
            tile = res["box"]
            narrow = all(b - a < w for (a, b), w, f in zip(tile, least, full) if f > 0)
            if "error" in res and not narrow:
                pending += split_tile(tile, least)
            else:
                done.append(res)
                final += 1
                proven += "error" not in res
        if report is not None:
            report(level0 + level, len(results), final, proven, len(pending))
        level += 1
    return done, level


def chains_tile(chains: Sequence[dict[str, Any]], lower: Sequence[float],
                upper: Sequence[float]) -> str | None:
    """``None`` if the chains' tiles tile ``D = [lower, upper]`` exactly (degenerate
    sides equal to ``D``'s, the others checked by :func:`.intervals.tiles`)."""
    free = [k for k, (a, b) in enumerate(zip(lower, upper)) if a < b]
    for j, c in enumerate(chains):
        box = c["box"]
        if len(box) != len(lower):
            return f"tile {j} has {len(box)} sides, the set {len(lower)}"
        for k, ((a, b), lo, hi) in enumerate(zip(box, lower, upper)):
            if k not in free and not (a == lo and b == hi):
                return f"tile {j} side {k} is not the set's degenerate side"
    return tiles([[c["box"][k] for k in free] for c in chains],
                 [(lower[k], upper[k]) for k in free])


def chain_links_inside(chain: dict[str, Any], region: Sequence[tuple[float, float]],
                       n: int, earlier: Any = None) -> str | None:
    """``None`` if the stored chain ends strictly inside ``S`` (shapes checked), or for
    a chain of a wave above 0 in ``S`` and the ``earlier`` tiles (the proven tiles of
    the waves below its own, :func:`.cover.earlier_tiles`; :func:`.cover.covered`)."""
    links = chain.get("links")
    if "error" in chain or not links:
        return chain.get("error", "no links")
    if any(len(link) != n for link in links):
        return f"a link needs {n} intervals"
    for link in links:  # each must be a real interval (load_ball rejects lo > hi)
        for v in link:
            load_ball(v)
    if chain_wave(chain) == 0:
        return None if _inside(links[-1], region) else "the last link is not inside the region"
    if earlier is None or not covered(_as_box(links[-1]), region, earlier):
        return (f"the last link is not covered by S and the tiles proven by waves below "
                f"{chain_wave(chain)}")
    return None


def recheck_task(task: tuple[Any, dict[str, Any]]) -> str | None:
    """Worker of ``verify``: recompute every link of one stored chain from the box
    before it; ``None`` if each recomputed enclosure lies in the stored link."""
    from .problems import enclose_image
    from .workers import die_with_parent

    die_with_parent()
    spec, chain = task
    cur = list(chain["box"])
    for k, link in enumerate(chain["links"]):
        try:
            image = enclose_image(spec, [ball_of(a, b) for a, b in cur])
        except (RuntimeError, ValueError) as exc:
            return f"return {k + 1}: recomputation failed: {exc}"
        if len(image) != len(link) or not all(
                within(dump_ball(v), s) for v, s in zip(image, link)):
            return f"return {k + 1}: a stored link does not contain the recomputed enclosure"
        cur = _as_box(link)
    return None
