"""Plain-simulation check of a hybrid region's enclosures (a check, not part of the proof).

Random points of a box of ``z`` (:class:`.hybrid_map.HybridRegion`) are mapped with the
float return map of the model (:func:`certify.orbit.model.return_map`, the engine with
its variational equations); each must land inside the stated enclosures: the image in
``z``, the return time and ``DP`` in ``z``, up to ``slack`` (the float map's own error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .cover import chain_wave, proves

__all__ = ["EnclosureCheck", "sample_boxes", "sample_chains", "sample_enclosures"]


@dataclass(frozen=True)
class EnclosureCheck:
    """``n`` float samples of a box; ``inside`` of them in every stated enclosure;
    ``worst`` the largest excess over an enclosure (``<= 0``: inside), ``failed`` the
    samples whose float map stopped (none on a box with a proven passage)."""

    n: int
    inside: int
    worst: float
    failed: int


def _excess(value: float, ball: Sequence[str]) -> float:
    lo, hi = float.fromhex(ball[0]), float.fromhex(ball[1])
    return math.inf if math.isnan(value) else max(lo - value, value - hi)  # NaN: outside


def sample_enclosures(model: Any, centre: Sequence[float], basis: Any,
                      stored: dict[str, Any], *, n: int = 1000, seed: int = 22,
                      slack: float = 1e-9, step: float | None = None) -> EnclosureCheck:
    """Check the stored enclosures of one box (a certificate's ``{"box", "image",
    "dp", "time"}`` entry, ``dp`` optional) against ``n`` float samples of it."""
    from certify.orbit.model import return_map
    from certify.orbit.returnmap import ReturnMapError

    rm = return_map(model, step=step)
    lm = np.asarray(basis, dtype=float)
    t = np.linalg.inv(lm)
    ys = np.asarray(centre, dtype=float)
    box = [(float.fromhex(a), float.fromhex(b)) if isinstance(a, str) else (a, b)
           for a, b in stored["box"]]
    lo, hi = np.array([a for a, _ in box]), np.array([b for _, b in box])
    rng = np.random.default_rng(seed)
    inside = failed = 0
    worst = -np.inf
    sec = model.section
    j = model.system.state_names.index(sec.state)
    x_star = np.insert(ys, j, sec.value)
    rm.coords(x_star)  # choose the chart: eliminate the section's state
    for _ in range(n):
        z = rng.uniform(lo, hi)
        y = ys + lm @ z
        try:
            mp = rm.evaluate(y, jacobian="dp" in stored, guess=sec.value)
        except ReturnMapError:
            failed += 1
            continue
        z1 = t @ (mp.y1 - ys)
        ex = [_excess(float(v), b) for v, b in zip(z1, stored["image"])]
        ex.append(_excess(mp.passage.time, stored["time"]))
        if "dp" in stored and mp.jacobian is not None:
            dz = t @ mp.jacobian @ lm
            ex += [_excess(float(dz[a, b]), stored["dp"][a][b])
                   for a in range(dz.shape[0]) for b in range(dz.shape[1])]
        e = max(ex)
        worst = max(worst, e)
        inside += e <= slack
    return EnclosureCheck(n, inside, float(worst), failed)


def sample_boxes(model: Any, problem: Any, boxes: Sequence[dict[str, Any]], n: int
                 ) -> dict[str, Any]:
    """:func:`sample_enclosures` of every box of a certificate (``n`` samples in all, at
    least one per box) in ``problem``'s coordinates (a :class:`.hybrid_map.HybridRegion`):
    ``{"samples", "inside", "failed", "worst_excess"}``."""
    per = max(1, n // max(1, len(boxes)))
    total = inside = failed = 0
    worst = -np.inf
    for b in boxes:
        chk = sample_enclosures(model, problem.centre, problem.basis, b, n=per)
        total, inside, failed = total + chk.n, inside + chk.inside, failed + chk.failed
        worst = max(worst, chk.worst)
    return {"samples": total, "inside": inside, "failed": failed,
            "worst_excess": float(worst)}


def sample_chains(model: Any, problem: Any, chains: Sequence[dict[str, Any]], plan: Any,
                  n: int, region: Sequence[tuple[float, float]], *, seed: int = 23,
                  slack: float = 1e-9) -> dict[str, Any]:
    """``n`` random starts in the set ``D`` of a chain plan (:class:`.chain.ChainPlan`:
    its chart box ``y* + [lo, hi]``, or its box of ``z``; shrunk by 1e-12 of its sides
    against rounding at its border), each followed by the float return map along the
    chain of the tile that holds it: ``P^j`` of the start must lie in link ``j``, up to
    ``slack``.  ``{"samples", "inside", "failed", "uncovered", "misplaced",
    "worst_excess"}``: ``uncovered`` starts lie in an unproven tile, ``misplaced`` ones
    in a tile stored outside ``D`` or in none (both against the proof)."""
    from certify.orbit.model import return_map
    from certify.orbit.returnmap import ReturnMapError

    def box(pairs: Sequence[Sequence[Any]]) -> np.ndarray:
        return np.array([[float.fromhex(v) if isinstance(v, str) else float(v) for v in p]
                         for p in pairs])

    rm, sec = return_map(model), model.section
    core = np.array(region, dtype=float).reshape(-1, 2)
    lm, ys = np.asarray(problem.basis, dtype=float), np.asarray(problem.centre, dtype=float)
    t = np.linalg.inv(lm)
    rm.coords(np.insert(ys, model.system.state_names.index(sec.state), sec.value))
    tiles = np.array([box(c["box"]) for c in chains]).reshape(len(chains), -1, 2)
    lo, hi = (np.array(v, dtype=float) for v in
              ((plan.lower, plan.upper) if plan.chart is None else plan.chart))
    lo, hi = lo + 1e-12 * (hi - lo), hi - 1e-12 * (hi - lo)
    rng = np.random.default_rng(seed)
    count = dict.fromkeys(("inside", "failed", "uncovered", "misplaced"), 0)
    worst = -np.inf
    for _ in range(n):
        d = rng.uniform(lo, hi)
        z = d if plan.chart is None else t @ d
        hit = np.flatnonzero(np.all((tiles[:, :, 0] <= z) & (z <= tiles[:, :, 1]), axis=1))
        c = chains[hit[0]] if hit.size else None
        if c is None or not proves(c):
            count["uncovered" if c is not None and "error" in c else "misplaced"] += 1
            continue
        try:
            e = _follow(rm, sec.value, ys, lm, t, z, c, chains, tiles, core, box)
        except ReturnMapError:
            count["failed"] += 1
            continue
        worst = max(worst, e)
        count["inside"] += e <= slack
    return {"samples": n, **count, "worst_excess": float(worst)}


def _follow(rm: Any, guess: float, ys: np.ndarray, lm: np.ndarray, t: np.ndarray,
            z: np.ndarray, c: dict[str, Any], chains: Sequence[dict[str, Any]],
            tiles: np.ndarray, region: np.ndarray, box: Any) -> float:
    """The float orbit of ``z`` along the chain ``c``, and on along the chain of the
    earlier tile its last link lands in (a chain of a wave above 0, :mod:`.cover`),
    until it lands in ``S``: the largest excess of a point over its link (``inf`` if
    it lands in no earlier proven tile)."""
    y, e = ys + lm @ z, -np.inf
    for _ in range(len(chains) + 1):  # each hop goes to a lower wave: it ends
        z1 = z
        for link in (box(v) for v in c["links"]):
            y = rm.evaluate(y, jacobian=False, guess=guess).y1
            z1 = t @ (y - ys)
            out = np.maximum(link[:, 0] - z1, z1 - link[:, 1])
            e = max(e, np.inf if np.isnan(out).any() else float(np.max(out)))  # NaN: outside
        w = chain_wave(c)
        if w == 0 or np.all((region[:, 0] <= z1) & (z1 <= region[:, 1])):
            return e
        hit = [int(k) for k in np.flatnonzero(np.all((tiles[:, :, 0] <= z1)
                                                     & (z1 <= tiles[:, :, 1]), axis=1))
               if proves(chains[int(k)]) and chain_wave(chains[int(k)]) < w]
        if not hit:
            return np.inf
        c = chains[hit[0]]
    return np.inf
