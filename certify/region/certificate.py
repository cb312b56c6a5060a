"""A certified region of attraction by contraction, its certificate file and its check.

Claim.  ``S`` is a box of section coordinates tiled by sub-boxes ``B_i``.  For every
``i`` the enclosures give ``P(B_i)`` strictly inside ``S`` and ``||T DP T^-1||_inf
< q < 1`` for every ``DP`` in the ball matrix enclosing ``DP`` on ``B_i``.  ``P`` is
continuous and C^1 on the convex set ``S`` (each box's crossing is transversal), so
by the mean-value inequality ``|T (P(x) - P(y))|_inf <= q |T (x - y)|_inf``: ``P`` is a
contraction of ``S`` into itself, it has exactly one fixed point in ``S`` (Banach) and
every orbit of ``P`` started in ``S`` converges to it geometrically.  The fixed point
is the cycle's crossing, so every trajectory through ``S`` converges to the cycle.

Where ``q < 1`` fails but ``P(S)`` is inside ``S``, the claim may be made of ``P^k``
(``k <= MAX_POWER``): every factor of ``D(P^k)(x) = DP(P^{k-1} x) ... DP(x)`` lies in
the hull ``H`` of the boxes' DP enclosures (``P^j x`` stays in ``S``), so for ``x`` in
``B_i`` it lies in the ball product ``H^{k-1} DP_i``; with ``||T H^{k-1} DP_i T^-1||_inf
< q < 1`` for every ``i``, ``P^k`` is a contraction of ``S`` into itself, its fixed
point is ``P``'s (unique in ``S``), and every orbit of ``P`` converges to it.  The
products are taken in ``T``'s coordinates, where ``T DP T^-1`` is near block-diagonal.

The file stores every box with its enclosures as outward-rounded intervals.
:func:`verify_region` re-checks it without trusting floats: the tiling is checked in
rational arithmetic; containment and the norm bound are recomputed in ball arithmetic
from the stored intervals; and every enclosure is recomputed from the model and must lie
inside the stored one (so a shrunk enclosure, a moved or enlarged box is rejected).

A further set ``D`` (the hopper's level drops, a box of ``z``, or a box of the chart held
by a box of ``z``) is proven to converge by chains of sets into ``S`` (:mod:`.chain`);
the file stores every tile with its chain (or as proven outside a chart set), and
``verify`` re-checks the tiling exactly, re-proves every outside tile and recomputes
every link.
"""

from __future__ import annotations

import json
import math
import re
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .chain import ChainPlan, chain_links_inside, chart_checked, proves
from .contraction import MAX_POWER, norm_bound, norm_matrix, power_bounds
from .cover import chain_wave, earlier_by_wave, entered
from .intervals import ball_of, dump_ball, grid, load_ball, strictly_inside, tiles, within
from .parts import shard_name, stored_tiling
from .problems import BoxImage, enclose_box
from .schema import fields_checked, plan_checked, plan_json, spec_from_dict, too_large
from .workers import die_with_parent

__all__ = ["box_record", "grid", "certify_region", "verify_region", "RegionResult", "norm_bound",
           "box_task", "norm_matrix"]

FORMAT = "symhop.region/3"  # /3: the problem names its origin and the digest of its loop


def box_task(task: tuple[Any, list[tuple[float, float]]]) -> dict[str, Any]:
    """Worker: enclose one box (errors become data)."""
    die_with_parent()
    spec, box = task
    try:
        res: BoxImage = enclose_box(spec, [ball_of(a, b) for a, b in box])
    except (RuntimeError, ValueError) as exc:  # a failed proof step, not a crash
        return {"box": box, "error": str(exc)}
    return box_record(box, res)


def box_record(box: Any, res: BoxImage) -> dict[str, Any]:
    """A box and its enclosures as a certificate stores them (``dp`` left out of a C^0
    enclosure)."""
    out: dict[str, Any] = {"box": box, "image": [dump_ball(v) for v in res.image]}
    if res.dp is not None:
        n = res.dp.nrows()
        out["dp"] = [[dump_ball(res.dp[i, j]) for j in range(n)] for i in range(n)]
    return out | {"time": dump_ball(res.time)}


@dataclass(frozen=True)
class RegionResult:
    """The outcome of :func:`certify_region` (``as_dict`` is the certificate file)."""

    spec: Any
    region: list[tuple[float, float]]
    norm: np.ndarray
    boxes: list[dict[str, Any]]
    certified: bool
    contraction: float  # upper bound of the norm of DP (or D(P^k)) over S (nan: a box failed)
    reason: str
    seconds: float
    drops: ChainPlan | None = None  # the further set D pursued into S by chains
    chains: list[dict[str, Any]] = field(default_factory=list)  # one per tile of D
    chain_seconds: float = 0.0
    shard: dict[str, int] | None = None  # {"index", "count"}: a shard of D (.shards)

    @property
    def bounded(self) -> str:
        """What :attr:`contraction` bounds: ``DP``, or ``D(P^k)`` for a claim on ``P^k``."""
        found = re.search(r"D\(P\^\d+\)", self.reason)
        return found.group(0) if found else "DP"

    @property
    def drops_ok(self) -> bool:
        """``S`` is certified and every tile of ``D`` has a chain into it."""
        return (self.certified and self.drops is not None and bool(self.proven_tiles)
                and all("error" not in c for c in self.chains))

    @property
    def proven_tiles(self) -> list[dict[str, Any]]:
        """The tiles of ``D`` proven to converge (all of them only if :attr:`drops_ok`)."""
        return [c for c in self.chains if proves(c)] if self.certified else []

    @property
    def outside_tiles(self) -> int:
        """Grid tiles of the plan's box proven outside a chart set ``D`` (no chain)."""
        return sum(1 for c in self.chains if c.get("outside"))

    def as_dict(self) -> dict[str, Any]:
        out = {**head_json(self.spec, self.region, self.norm),
               "boxes": [_box_json(b) for b in self.boxes],
               "drops": None if self.drops is None else plan_json(self.drops),
               "chains": [_box_json(c) for c in self.chains],
               "drops_converge": self.drops_ok,
               "certified": self.certified, "contraction_bound": self.contraction,
               "reason": self.reason, "seconds": self.seconds,
               "chain_seconds": self.chain_seconds}
        if self.shard is not None:  # its chains tile the shard's tiles of D, not all D
            out["shard"] = dict(self.shard)
        return out


def head_json(spec: Any, region: Sequence[tuple[float, float]],
              norm: Any) -> dict[str, Any]:
    """The fields of a certificate that name its problem, its core and norm."""
    return {"format": FORMAT, "problem": spec.as_dict(),
            "coordinates": list(spec.coordinates),
            "region": [[float(a).hex(), float(b).hex()] for a, b in region],
            "norm_T": [[float(v).hex() for v in row] for row in np.asarray(norm, dtype=float)]}


def _box_json(b: dict[str, Any]) -> dict[str, Any]:
    out = dict(b)
    out["box"] = [[a.hex(), c.hex()] for a, c in b["box"]]
    return out


def _judge(boxes: list[dict[str, Any]], region: Sequence[tuple[float, float]],
           t: np.ndarray) -> tuple[bool, float, str]:
    """Containment and contraction from stored intervals (ball arithmetic)."""
    from flint import arb_mat

    n, dps = len(region), []
    for k, b in enumerate(boxes):
        if "error" in b:
            return False, float("nan"), f"box {k}: {b['error']}"
        # zip() would silently accept an emptied image or DP (a false "verified")
        if len(b.get("image", ())) != n or len(b.get("dp", ())) != n or any(
                len(row) != n for row in b["dp"]):
            return False, float("nan"), (f"box {k}: the image needs {n} balls and DP "
                                         f"{n} x {n}")
        for v, (lo, hi) in zip(b["image"], region):
            if not strictly_inside(load_ball(v), lo, hi):
                return False, float("nan"), f"box {k}: its image is not inside the region"
        t_lo, t_hi = (float.fromhex(v) for v in b.get("time", ("nan", "nan")))
        if not (math.isfinite(t_lo) and math.isfinite(t_hi) and 0 <= t_lo <= t_hi):
            return False, float("nan"), (f"box {k}: its return time must be a finite "
                                         "interval of times >= 0")
        dps.append(arb_mat([[load_ball(e) for e in row] for row in b["dp"]]))
    power, bounds = power_bounds(dps, t)
    worst = max(float(q.upper()) for q in bounds) if bounds else 0.0
    if power == 1:
        return True, worst, "P(S) inside S and the norm of DP below 1 on S: a contraction"
    if power == 0:
        bad = next(k for k, q in enumerate(bounds) if not q < 1)
        return False, worst, (f"box {bad}: norm of DP not below 1 (bound "
                              f"{bounds[bad].str(4)}), nor of D(P^k) for k <= {MAX_POWER}")
    return True, worst, (f"P(S) inside S and the norm of D(P^{power}) below 1 on S: "
                         f"P^{power} a contraction")


def certify_region(spec: Any, lower: Sequence[float], upper: Sequence[float],
                   counts: Sequence[int], norm: np.ndarray, *, scheduler: Any = None,
                   workers: int | None = None, progress: bool = True,
                   drops: ChainPlan | None = None) -> RegionResult:
    """Enclose the return map over every sub-box of ``[lower, upper]`` and decide the
    contraction claim (module docstring).  ``drops``: a further set ``D`` pursued into
    a certified ``S`` by chains of sets (:mod:`.chain`; skipped if ``S`` is not
    certified: nothing would follow from them)."""
    from certify.orbit.sweep import run_tasks

    from .chain import certify_chains

    start = time.perf_counter()
    boxes = grid(lower, upper, counts)
    results = run_tasks(box_task, [(spec, list(b)) for b in boxes], scheduler=scheduler,
                        workers=workers, progress=progress, desc="region boxes")
    region = list(zip(lower, upper))
    ok, worst, reason = _judge(results, region, norm)
    seconds = time.perf_counter() - start
    chains: list[dict[str, Any]] = []
    if ok and drops is not None:
        chains = certify_chains(spec, drops, region, scheduler=scheduler, workers=workers,
                                progress=progress)
    return RegionResult(spec, region, np.asarray(norm, dtype=float), results, ok, worst,
                        reason, seconds, drops, chains,
                        time.perf_counter() - start - seconds)


def verify_region(doc: dict[str, Any], *, scheduler: Any = None, workers: int | None = None,
                  progress: bool = True, trust_model: bool = False,
                  core_checked: bool = False) -> tuple[bool, str]:
    """Re-check a certificate (module docstring): ``(verified, reason)``.  A malformed
    file (shapes, non-finite or singular numbers, values past :data:`LIMITS`) is not
    verified, with the reason; nor is one whose digest is not its origin's model's
    (``trust_model``: an origin outside the registry may be imported).
    ``core_checked``: the core's boxes, byte for byte with this problem, were already
    recomputed (a merge of shards, :mod:`.shards`): they are judged, not recomputed."""
    from .binding import BindingError

    try:
        return _verify_region(doc, scheduler=scheduler, workers=workers, progress=progress,
                              trust_model=trust_model, core_checked=core_checked)
    except BindingError as exc:
        return False, f"not bound to its model: {exc}"
    except (KeyError, TypeError, ValueError, ZeroDivisionError, OverflowError,
            IndexError) as exc:
        return False, f"malformed certificate: {type(exc).__name__}: {exc}"


def _verify_region(doc: dict[str, Any], *, scheduler: Any, workers: int | None,
                   progress: bool, trust_model: bool, core_checked: bool) -> tuple[bool, str]:
    from .binding import BindingError

    if doc.get("format") != FORMAT:
        return False, (f"written in format {doc.get('format')!r}; this verifier reads {FORMAT} "
                       "(certify the region again)")
    why = too_large(doc)
    if why is not None:
        return False, f"malformed certificate: {why}"
    try:
        spec = spec_from_dict(doc["problem"], trust_model)
        region = [(float.fromhex(a), float.fromhex(b)) for a, b in doc["region"]]
        t = np.array([[float.fromhex(v) for v in row] for row in doc["norm_T"]])
        boxes = [dict(b, box=[(float.fromhex(a), float.fromhex(c)) for a, c in b["box"]])
                 for b in doc["boxes"]]
        drops = None if doc.get("drops") is None else plan_checked(doc["drops"], len(region))
        chains = [dict(c, box=[(float.fromhex(a), float.fromhex(b)) for a, b in c["box"]])
                  for c in doc.get("chains", [])]
    except BindingError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        return False, f"malformed certificate: {exc}"
    if not (np.all(np.isfinite(t)) and t.shape == (len(region), len(region))
            and abs(np.linalg.det(t)) > 0):
        return False, "malformed certificate: norm_T must be a finite invertible matrix"
    if not all(np.isfinite(v) for lo_hi in region for v in lo_hi):
        return False, "malformed certificate: the region must be finite"
    why = tiles([b["box"] for b in boxes], region)
    if why is not None:
        return False, f"the boxes do not tile the region: {why}"
    ok, worst, reason = _judge(boxes, region, t)
    if not ok:
        return False, "the stored enclosures do not prove the claim: " + reason
    if doc.get("certified") is not True:
        return False, "the file's 'certified' field is not the re-derived verdict (true)"
    if doc.get("reason") != reason:  # the text a reader sees is the re-derived one
        return False, (f"the file's 'reason' {doc.get('reason')!r} is not the re-derived "
                       f"{reason!r}")
    if doc.get("coordinates") != list(spec.coordinates):
        return False, (f"the file's coordinates {doc.get('coordinates')!r} are not the "
                       f"problem's {list(spec.coordinates)!r}")
    stated = doc.get("contraction_bound")
    if (not isinstance(stated, (int, float)) or isinstance(stated, bool)
            or stated != worst):
        return False, (f"the file's contraction_bound {stated!r} is not the re-derived "
                       f"{worst!r}")
    why = fields_checked(doc, spec, boxes, chains)
    if why is not None:
        return False, why
    proven, why = _stored_chains(doc, drops, chains, region)
    if why is None and drops is not None:
        why = chart_checked(getattr(spec, "basis", None), drops, chains)
    if why is not None:
        return False, why
    from certify.orbit.sweep import run_tasks

    from .chain import recheck_task

    why = None if core_checked else _recomputed(spec, boxes, scheduler=scheduler,
                                                workers=workers, progress=progress)
    if why is not None:
        return False, why
    again = run_tasks(recheck_task, [(spec, c) for c in proven], scheduler=scheduler,
                      workers=workers, progress=progress, desc="verify chains")
    index = [k for k, c in enumerate(chains) if proves(c)]  # each one's index in the file
    for k, bad in zip(index, again):
        if bad is not None:
            return False, f"chain {k}: {bad}"
    extra = "" if drops is None else _chains_text(doc, drops, chains, proven, spec)
    origin = json.loads(spec.origin)
    return True, ("tiling exact, claim re-derived from the stored enclosures, every "
                  "enclosure recomputed from the model and inside the stored one" + extra
                  + f"; bound to model {origin['model']!r} ({origin['target']}, controller "
                  f"{origin['controller']!r}), loop digest {spec.digest[:16]}")


def _chains_text(doc: dict[str, Any], drops: ChainPlan, chains: list[dict[str, Any]],
                 proven: list[dict[str, Any]], spec: Any) -> str:
    """What a verified file's chains prove, for verify's message: ``D`` in the problem's
    coordinates, or for a chart set in ``y - y*`` of the section's chart."""
    names = (f"({', '.join(spec.coordinates)})" if drops.chart is None
             else f"y - y*, y = ({', '.join(spec.chart)})")
    part = f"D = {drops.sides_text()} in {names}"
    part = part if "shard" not in doc else f"shard {shard_name(doc)} of {part}"
    out = sum(1 for c in chains if c.get("outside"))
    return (f"; {part}: {len(proven)} of {len(chains) - out} tiles proven to enter "
            f"{entered(proven)} by "
            f"chains of up to {max((len(c['links']) for c in proven), default=0)} returns, "
            "every link recomputed"
            + (f" ({out} tiles of the box that holds D proven outside it)" if out else ""))


def _recomputed(spec: Any, boxes: list[dict[str, Any]], *, scheduler: Any,
                workers: int | None, progress: bool) -> str | None:
    """``None`` if every box's enclosures, recomputed from ``spec``, lie in the stored
    ones; else the first box that fails."""
    from certify.orbit.sweep import run_tasks

    fresh = run_tasks(box_task, [(spec, b["box"]) for b in boxes], scheduler=scheduler,
                      workers=workers, progress=progress, desc="verify boxes")
    for k, (old, new) in enumerate(zip(boxes, fresh)):
        if "error" in new:
            return f"box {k}: recomputation failed: {new['error']}"
        if len(new["image"]) != len(old["image"]):
            return f"box {k}: the recomputed image has another dimension"
        pairs = list(zip(old["image"], new["image"])) + [(old["time"], new["time"])]
        pairs += [(o, nw) for ro, rn in zip(old["dp"], new["dp"]) for o, nw in zip(ro, rn)]
        for o, nw in pairs:
            if not within(nw, o):
                return f"box {k}: a stored enclosure does not contain the recomputed one"
    return None


def _stored_chains(doc: dict[str, Any], drops: ChainPlan | None,
                   chains: list[dict[str, Any]],
                   region: Sequence[tuple[float, float]]) -> tuple[list[dict[str, Any]],
                                                                   str | None]:
    """The chains claimed proven, after the checks that need no model: the tiles tile
    ``D`` exactly, each proven chain ends strictly inside ``S`` (or, of a wave above 0,
    in ``S`` and the tiles proven by the waves below, :mod:`.cover`), and the stored
    ``drops_converge`` is the re-derived verdict."""
    if drops is None:
        if chains or doc.get("drops_converge"):
            return [], "chains are stored without the set D they cover"
        return [], None
    why = stored_tiling(doc, drops, chains)  # D, or a shard's grid tiles of D (.parts)
    if why is not None:
        return [], why
    full = [b - a for a, b in zip(drops.lower, drops.upper)]
    for k, c in enumerate(chains):
        if len(c["links"]) > drops.max_links:
            return [], (f"chain {k} has {len(c['links'])} links, the plan's max_links is "
                        f"{drops.max_links}")
        # the search stops splitting a tile at min_side of D's side (chain.certify_chains)
        if any(b - a < drops.min_side * f * (1 - 1e-9) for (a, b), f in zip(c["box"], full)
               if f > 0):
            return [], f"chain {k}: its tile is narrower than the plan's min_side"
    proven = [c for c in chains if proves(c)]
    for c in chains:  # every stored wave is an integer >= 0
        chain_wave(c)
    earlier = earlier_by_wave(chains)  # one array for all waves: many waves cost no memory
    for k, c in enumerate(chains):  # k: the chain's index in the file
        if not proves(c):
            continue
        bad = chain_links_inside(c, region, len(region), earlier(chain_wave(c)))
        if bad is not None:
            return [], f"chain {k}: {bad}"
    outside = [c for c in chains if c.get("outside")]  # chain.chart_checked proves them
    if doc.get("drops_converge") is not (len(proven) + len(outside) == len(chains)
                                         and len(proven) > 0):
        return [], "the file's 'drops_converge' field is not the re-derived verdict"
    return proven, None
