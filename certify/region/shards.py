"""A drop-set proof in shards: parts of the tiling proven apart, checked whole.

The set ``D`` of a :class:`.chain.ChainPlan` is first cut into the grid of
``plan.counts`` tiles (:func:`.intervals.grid`, in its order).  Shard ``i`` of ``N``
owns the grid tiles whose index ``k`` has ``k mod N == i`` (interleaved, so the dear
far-out tiles spread over the shards) and pursues them as :func:`.chain.certify_chains`
does: a failed tile is split, only where it fails, down to ``plan.min_side``.  Its
certificate is a full region certificate (the core ``S`` with its enclosures, the whole
plan, the problem with its loop digest) with a ``shard`` field ``{"index", "count"}``;
its chains tile exactly the shard's grid tiles (:func:`shard_covers`), which is what
``verify`` checks of a shard file in place of the tiling of ``D``.

The merge (:func:`merge_shards`) proves the union: every file verifies
(:func:`.certificate.verify_region`; a core byte-identical to one already recomputed is
not recomputed again), all name one problem (one loop digest), one core, one plan and one
``N``, and their indices are exactly ``0 .. N-1``.  The grid's edges, compared as
rationals, increase from ``D``'s lower to its upper corner, so its tiles tile ``D``;
each grid tile belongs to exactly one shard and is tiled by that shard's chains: the
chains of all shards tile ``D`` with no gap and no overlap.
"""

from __future__ import annotations

import bisect
import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Sequence

from .chain import ChainPlan, chains_tile
from .intervals import grid

__all__ = ["Shard", "parse_shard", "shard_tiles", "shard_covers", "shard_path",
           "shard_done", "core_digest", "proven_radius", "merge_shards", "MergeResult",
           "Progress"]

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


def parse_shard(text: str, n_tiles: int) -> tuple[list[int], int]:
    """``"I/N"`` (one shard) or ``"all/N"`` (every shard, one after the other) as
    ``(indices, N)``; a one-line ``ValueError`` otherwise.  ``N`` is at most the grid's
    ``n_tiles`` (a shard owns at least one tile)."""
    head, sep, tail = text.partition("/")
    try:
        count = int(tail)
        indices = list(range(count)) if head == "all" else [int(head)]
    except ValueError:
        indices, count = [], 0
    if not sep or count < 1 or any(not 0 <= i < count for i in indices):
        raise ValueError(f"--region-shard must be I/N or all/N with 0 <= I < N, got {text!r}")
    if count > n_tiles:
        raise ValueError(f"--region-shard {text}: {count} shards of {n_tiles} first drop "
                         f"tiles (--region-drop-tiles squared); at most {n_tiles}")
    return indices, count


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


def shard_path(certificate: str, shard: Shard) -> str:
    """``stem.shard-I-of-N.json`` next to ``certificate`` (``stem.json``)."""
    stem = certificate[: -len(".json")] if certificate.endswith(".json") else certificate
    return f"{stem}.shard-{shard.index}-of-{shard.count}.json"


def core_digest(doc: dict[str, Any]) -> str:
    """SHA-256 of the core as stored (region, norm and every box with its enclosures)."""
    core = {k: doc[k] for k in ("region", "norm_T", "boxes")}
    return hashlib.sha256(json.dumps(core, sort_keys=True).encode()).hexdigest()


def shard_done(path: str, head: dict[str, Any], plan: ChainPlan, shard: Shard) -> bool:
    """A cheap check that ``path`` holds this shard's finished certificate, so an
    interrupted run need not prove it again: same problem (and loop digest), core
    region and norm, plan and shard (``head``: those fields as this run writes them),
    certified, and its chains tile the shard's tiles.  Nothing is recomputed: the file
    is proven by ``symhop verify`` (or the merge), not by this check."""
    from .certificate import plan_json

    try:
        with open(path, encoding="utf-8") as fh:
            doc = json.load(fh)
        if not isinstance(doc, dict) or doc.get("certified") is not True:
            return False
        if any(doc.get(k) != v for k, v in head.items()):
            return False
        if doc.get("drops") != plan_json(plan) or doc.get("shard") != shard.as_dict():
            return False
        chains = [dict(c, box=[(float.fromhex(a), float.fromhex(b)) for a, b in c["box"]])
                  for c in doc["chains"]]
        return shard_covers(chains, plan, shard) is None
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return False


def proven_radius(chains: Sequence[dict[str, Any]], plan: ChainPlan) -> Fraction:
    """The largest ``rho`` with ``|x - c|_inf <= rho`` (``c`` the centre of ``D``, on
    its non-degenerate sides) covered by the proven tiles, exactly, when the chains
    tile ``D``: the inf-distance from ``c`` to the nearest unproven tile, at most ``D``'s
    half-width."""
    free = [k for k, (a, b) in enumerate(zip(plan.lower, plan.upper)) if a < b]
    centre = [(Fraction(plan.lower[k]) + Fraction(plan.upper[k])) / 2 for k in free]
    best = min((Fraction(plan.upper[k]) - c for k, c in zip(free, centre)),
               default=Fraction(0))
    for c in chains:
        if "error" not in c:
            continue
        dist = Fraction(0)
        for k, m in zip(free, centre):
            a, b = Fraction(c["box"][k][0]), Fraction(c["box"][k][1])
            dist = max(dist, a - m if a > m else (m - b if b < m else Fraction(0)))
        best = min(best, dist)
    return best


@dataclass(frozen=True)
class MergeResult:
    """The outcome of :func:`merge_shards`."""

    ok: bool
    reason: str
    tiles: int = 0
    proven: int = 0
    radius: float = 0.0  # the proven centred square's half-width (rounded down)
    whole: bool = False  # every tile of D proven


def merge_shards(docs: Sequence[tuple[str, dict[str, Any]]], *, progress: bool = True,
                 trust_model: bool = False, workers: int | None = None,
                 scheduler: Any = None) -> MergeResult:
    """Verify every shard file and that together they tile ``D`` (module docstring).
    What needs no model is checked of all files first; then each is verified."""
    from .certificate import verify_region
    from .schema import plan_checked

    why = _consistent(docs)
    if why is not None:
        return MergeResult(False, why)
    first = docs[0][1]
    try:
        plan = plan_checked(first["drops"], len(first["region"]))
    except (KeyError, TypeError, ValueError) as exc:
        return MergeResult(False, f"{docs[0][0]}: malformed drop plan: {exc}")
    bad = grid_tiles_set(plan)
    if bad is not None:
        return MergeResult(False, f"the plan's grid does not tile the set D: {bad}")
    cores: set[str] = set()
    chains: list[dict[str, Any]] = []
    for name, doc in docs:
        digest = core_digest(doc)
        ok, reason = verify_region(doc, progress=progress, trust_model=trust_model,
                                   workers=workers, scheduler=scheduler,
                                   core_checked=digest in cores)
        if not ok:
            return MergeResult(False, f"{name}: rejected: {reason}")
        cores.add(digest)
        chains += [dict(c, box=[(float.fromhex(a), float.fromhex(b)) for a, b in c["box"]])
                   for c in doc["chains"]]
    if len(cores) != 1:  # equal region, norm and problem, yet other core boxes
        return MergeResult(False, f"the shards hold {len(cores)} different cores (boxes "
                                  "and enclosures of S); a merge needs one")
    proven = sum(1 for c in chains if "error" not in c)
    rho = proven_radius(chains, plan)
    whole = proven == len(chains)
    set_text = " x ".join(f"[{a:.6g}, {b:.6g}]" for a, b in zip(plan.lower, plan.upper))
    return MergeResult(True, (
        f"{len(docs)} shards tile the set D = {set_text} exactly ({len(chains)} tiles, "
        f"{proven} proven to enter the core S in chains); one core S (digest "
        f"{next(iter(cores))[:16]}), one loop digest {first['problem']['digest'][:16]}; "
        + ("D is proven whole" if whole else "D is NOT proven whole")
        + f": every start within {float(rho):.6g} of D's centre (inf-norm over its free "
          "sides) converges"), len(chains), proven, _down(rho), whole)


def _consistent(docs: Sequence[tuple[str, dict[str, Any]]]) -> str | None:
    """``None`` if the files are shards ``0 .. N-1`` of one ``N``, each once, naming one
    problem (loop digest), core region, norm and plan; else why not."""
    if not docs:
        return "no shard files"
    first_name, first = docs[0]
    seen: dict[int, str] = {}
    count = None
    for name, doc in docs:
        shard = doc.get("shard")
        if not (isinstance(shard, dict) and set(shard) == {"index", "count"}
                and all(type(v) is int for v in shard.values())):
            return f"{name}: not a shard certificate (no shard field {{index, count}})"
        for key in ("format", "problem", "region", "norm_T", "drops"):
            if doc.get(key) != first.get(key):
                return (f"{name}: its {key!r} differs from {first_name}'s (the shards must "
                        "prove one set of one model into one core)")
        count = shard["count"] if count is None else count
        if shard["count"] != count:
            return f"{name}: shard {shard['index']}/{shard['count']}, {first_name} is of {count}"
        if shard["index"] in seen:
            return f"{name}: shard {shard['index']}/{count} is also {seen[shard['index']]}"
        seen[shard["index"]] = name
    missing = sorted(set(range(count or 0)) - set(seen))
    if missing or len(seen) != count:
        return f"shards {missing} of {count} are missing (or an index is out of range)"
    return None


def _down(q: Fraction) -> float:
    """The largest double ``<= q``."""
    v = float(q)
    return v if Fraction(v) <= q else math.nextafter(v, -math.inf)


class Progress:
    """Lines on stderr with the time left, from the measured cost per tile: after every
    level of splits and every shard, ``left = tiles still queued x wall seconds per tile
    so far`` (a first-level tile's split children are counted as they appear)."""

    def __init__(self, total_tiles: int, enabled: bool,
                 write: Callable[[str], Any] | None = None) -> None:
        self.queued = total_tiles  # first tiles of the shards still to run
        self.done = 0
        self.start = time.perf_counter()
        self.enabled = enabled
        self.write = write or (lambda s: print(s, file=sys.stderr, flush=True))

    def level(self, shard: Shard, level: int, run: int, final: int, proven: int,
              pending: int, first: int) -> None:
        """After one level of ``shard``: ``run`` tiles pursued, ``final`` of them final
        (``proven`` proven), ``pending`` split tiles next; ``first`` its first tiles."""
        self.done += run
        self.queued -= first
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        per = elapsed / max(1, self.done)
        left = (pending + self.queued) * per
        self.write(f"shard {shard} level {level}: {proven} of {final} final tiles proven, "
                   f"{pending} split tiles next, {self.queued} first tiles in later "
                   f"shards; {per:.1f} s per tile, about {_clock(left)} left")


    def reporter(self, shard: Shard, first: int) -> Callable[[int, int, int, int, int], None]:
        """The ``report`` of :func:`.chain.certify_chains` for ``shard`` (``first``
        tiles)."""
        def report(level: int, run: int, final: int, proven: int, pending: int) -> None:
            self.level(shard, level, run, final, proven, pending, first if level == 0 else 0)
        return report


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def prove_shards(spec: Any, lower: Sequence[float], upper: Sequence[float],
                 counts: Sequence[int], norm: Any, plan: ChainPlan, indices: Sequence[int],
                 count: int, certificate: str, *, scheduler: Any = None,
                 workers: int | None = None,
                 progress: bool = True) -> tuple[Any, list[dict[str, Any]]]:
    """Prove the shards ``indices`` of ``count`` and write each one's certificate to
    :func:`shard_path` (atomically, when complete).  A shard whose file is already
    :func:`shard_done` is skipped; the core ``S`` is proven once in the run (not at
    all when every shard is done).  Returns the core's :class:`.certificate.RegionResult`
    (``None`` if not needed) and one record per shard: ``{"shard", "path", "skipped",
    "tiles", "proven", "seconds"}``."""
    from symhop.io import write_text

    from .certificate import RegionResult, certify_region, head_json
    from .chain import certify_chains

    region = list(zip(lower, upper))
    head = head_json(spec, region, norm)
    shards = [Shard(i, count) for i in indices]
    todo = [s for s in shards if not shard_done(shard_path(certificate, s), head, plan, s)]
    records = [{"shard": str(s), "path": shard_path(certificate, s), "skipped": True,
                "tiles": None, "proven": None, "seconds": 0.0}
               for s in shards if s not in todo]
    if not todo:
        return None, records
    core = certify_region(spec, lower, upper, counts, norm, scheduler=scheduler,
                          workers=workers, progress=progress)
    if not core.certified:
        return core, records
    bar = Progress(sum(len(shard_tiles(plan, s)) for s in todo), progress)
    for s in todo:
        start = time.perf_counter()
        first = shard_tiles(plan, s)
        chains = certify_chains(spec, plan, region, scheduler=scheduler, workers=workers,
                                progress=progress, start=first,
                                report=bar.reporter(s, len(first)))
        seconds = time.perf_counter() - start
        res = RegionResult(core.spec, core.region, core.norm, core.boxes, core.certified,
                           core.contraction, core.reason, core.seconds, plan, chains,
                           seconds, shard=s.as_dict())
        path = shard_path(certificate, s)
        write_text(path, json.dumps(res.as_dict(), indent=1) + "\n")
        records.append({"shard": str(s), "path": path, "skipped": False,
                        "tiles": len(chains), "proven": len(res.proven_tiles),
                        "seconds": seconds})
    return core, records


def load_shards(paths: Sequence[str]) -> list[tuple[str, dict[str, Any]]]:
    """The files as JSON (``ValueError`` naming the first unreadable one)."""
    out = []
    for p in paths:
        try:
            doc = json.loads(Path(p).read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ValueError(f"--merge: cannot read {p} as JSON: {exc}") from None
        if not isinstance(doc, dict):
            raise ValueError(f"--merge: {p} is not a region certificate")
        out.append((p, doc))
    return out
