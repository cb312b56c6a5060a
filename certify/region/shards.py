"""A drop-set proof in shards: parts of the tiling proven apart, checked whole.

The set ``D`` of a :class:`.chain.ChainPlan` is first cut into the grid of
``plan.counts`` tiles (:func:`.intervals.grid`, in its order).  Shard ``i`` of ``N``
owns the grid tiles whose index ``k`` has ``k mod N == i`` (interleaved, so the dear
far-out tiles spread over the shards) and pursues them as :func:`.chain.certify_chains`
does: a failed tile is split, only where it fails, down to ``plan.min_side``.  Its
certificate is a full region certificate (the core ``S`` with its enclosures, the whole
plan, the problem with its loop digest) with a ``shard`` field ``{"index", "count"}``;
its chains tile exactly the shard's grid tiles (:func:`.parts.shard_covers`), which is what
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

import hashlib
import json
import math
import sys
import time
from dataclasses import dataclass, replace
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Sequence

from .chain import ChainPlan, proves
from .parts import Shard, grid_tiles_set, proven_radius, shard_covers, shard_tiles

__all__ = ["Shard", "parse_shard", "shard_tiles", "shard_covers", "shard_path",
           "shard_done", "core_digest", "proven_radius", "merge_shards", "MergeResult",
           "Progress"]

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
    from .schema import plan_json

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
    proven = sum(1 for c in chains if proves(c))
    outside = sum(1 for c in chains if c.get("outside"))
    rho = proven_radius(chains, plan)
    whole = proven + outside == len(chains)
    set_text = plan.sides_text()
    if plan.chart is not None:  # D in the chart; its radius stays one of the box of z
        held = replace(plan, chart=None).sides_text()
        set_text += (f" (y - y*), held by the box of z {held} ({outside} of its tiles "
                     "proven outside D)")
    return MergeResult(True, (
        f"{len(docs)} shards tile the set D = {set_text} exactly ({len(chains)} tiles, "
        f"{proven} proven to enter the core S in chains); one core S (digest "
        f"{next(iter(cores))[:16]}), one loop digest {first['problem']['digest'][:16]}; "
        + ("D is proven whole" if whole else "D is NOT proven whole")
        + f": every start within {float(rho):.6g} of D's centre (inf-norm over its free "
          f"sides{', in z' if plan.chart is not None else ''}) converges"), len(chains),
        proven, _down(rho), whole)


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
