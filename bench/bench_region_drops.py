"""Benchmark: the cost of the hopper's level-drop proof, tile by tile, and its prediction.

* ``tiles``: single drop tiles from 3.5 m centred at tilt ``(c, c)`` for ``c`` in
  ``--centres`` at half-widths ``--widths``, each pursued by chains of C^0 enclosures
  into the core ``S`` (:func:`certify.region.chain.chain_task`, the function a proof
  runs per tile, in this process): wall and CPU seconds and the outcome (proven, or the
  reason it failed).  From the measured cost the prediction for ``|theta0|, |phi0| <=
  0.3`` is printed: ``(0.3 / w)^2`` tiles of half-width ``w`` times the cost per tile, on
  2 cores and on 40 workers, at the dearest measured cost of each width and at the cost
  of a tile proven near upright (``--proven-width``, ``--proven-cost``: the 6e-4 proof of
  docs/certified-gait.md); a prediction, assuming every tile of that width is proven at
  that cost, which the failures contradict far out.
* ``square``: a whole drop square ``|theta0|, |phi0| <= --radius`` in ``--tiles`` x
  ``--tiles`` tiles with the core ``+-1e-4``, through ``symhop orbit --certify-region``
  in shards (``--shards``), then ``symhop verify --merge`` of the shard files.

Run: ``.venv/bin/python bench/bench_region_drops.py tiles [--centres 0.1 0.2 0.3]
[--widths 1e-3 1e-4]`` and ``.venv/bin/python bench/bench_region_drops.py square
--radius 3e-4 --tiles 3 --shards 3``.  Wall and CPU seconds (this process and its
workers) are printed with the load average: on a shared machine the wall time is noisy,
the CPU time much less so.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

CORE = 1e-4  # the core S: +-1e-4 in every apex coordinate (docs/certified-gait.md)
GOAL = 0.3


def _cpu() -> float:
    """CPU seconds of this process and of its finished children."""
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def tiles(centres: list[float], widths: list[float], links: int, proven_width: float,
          proven_cost: float) -> None:
    from certify.orbit.model import analyse_model
    from certify.region.chain import chain_task
    from certify.region.contact_map import ContactRegion
    from symhop.models import load_model

    gait = analyse_model(load_model("hopper", {"controller": "symhop"}), check_fd=False,
                         check_step=False, certify=False)
    y = np.asarray(gait.full.y, dtype=float)
    region = [(v - CORE, v + CORE) for v in y]
    spec = ContactRegion.of(load_model("hopper", {"controller": "symhop"}))
    rows = []
    for w in widths:
        for c in centres:
            tile = [(3.5, 3.5), (c - w, c + w), (c - w, c + w), (0.0, 0.0), (0.0, 0.0)]
            t0, c0 = time.perf_counter(), _cpu()
            res = chain_task((spec, tile, region, links, 8.0, None, None))
            wall, cpu = time.perf_counter() - t0, _cpu() - c0
            outcome = "proven" if "error" not in res else f"failed: {res['error']}"
            rows.append((c, w, wall, cpu, "error" not in res))
            print(f"tile centre ({c:g}, {c:g}) rad, half-width {w:g}: {wall:.1f} s wall, "
                  f"{cpu:.1f} s CPU, {len(res['links'])} returns enclosed; {outcome}; "
                  f"load {os.getloadavg()[0]:.1f}", flush=True)
    failed = sum(1 for *_, ok in rows if not ok)
    print(f"with the current method: {failed} of {len(rows)} tiles fail; a tile that fails "
          "at every width measured is not proven by more tiles: r = 0.3 is not reached "
          "by splitting")
    for w in widths:
        cost = max(cpu for _, ww, _, cpu, _ in rows if ww == w)
        _predict(w, cost, "the dearest failure measured here: a lower bound")
    _predict(proven_width, proven_cost, "a proven tile near upright (docs/certified-gait.md)")


def _predict(w: float, cost: float, what: str) -> None:
    """``(0.3 / w)^2`` tiles of half-width ``w`` x ``cost`` CPU-s, on 2 cores and 40."""
    n = (GOAL / w) ** 2
    total = n * cost
    print(f"prediction, half-width {w:g}: (0.3 / {w:g})^2 = {n:.2g} tiles x {cost:.3g} "
          f"CPU-s per tile ({what}) = {total:.2g} CPU-s: {total / 2 / 3600:.3g} h on 2 "
          f"cores, {total / 40 / 3600:.3g} h on 40 workers (assumes every tile is proven "
          "at that cost, perfect scaling, no splits)")


def square(radius: float, n_tiles: int, shards: int, out: Path) -> None:
    cmd = [sys.executable, "-m", "symhop", "orbit", "--controller", "symhop",
           "--certify-region", "--region-z", f"{CORE:g}", "--region-tilt", f"{CORE:g}",
           "--region-rate", f"{CORE:g}", "--region-drops", f"{radius:g}",
           "--region-drop-tiles", str(n_tiles), "--region-split", "0", "--region-shrink",
           "8", "--workers", "2", "--region-samples", "0", "--certificate",
           str(out / "drops.json"), "--region-shard", f"all/{shards}"]
    files = [str(out / f"drops.shard-{i}-of-{shards}.json") for i in range(shards)]
    for what, argv in (("prove", cmd), ("verify --merge", [sys.executable, "-m", "symhop",
                                                            "verify", "--merge", *files])):
        print("$ " + " ".join(argv[1:]), flush=True)
        t0, c0, load = time.perf_counter(), _cpu(), os.getloadavg()[0]
        rc = subprocess.run(argv, check=False).returncode
        print(f"{what}: exit {rc}, {time.perf_counter() - t0:.0f} s wall, "
              f"{_cpu() - c0:.0f} s CPU, load {load:.1f} -> {os.getloadavg()[0]:.1f} "
              "(2 cores)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="what", required=True)
    t = sub.add_parser("tiles")
    t.add_argument("--centres", type=float, nargs="+", default=[0.1, 0.2, 0.3])
    t.add_argument("--widths", type=float, nargs="+", default=[1e-3, 1e-4])
    t.add_argument("--links", type=int, default=2)
    # the 6e-4 proof: 4 tiles of half-width 3e-4, ~110 CPU-s each in 2 returns
    t.add_argument("--proven-width", type=float, default=3e-4)
    t.add_argument("--proven-cost", type=float, default=110.0)
    s = sub.add_parser("square")
    s.add_argument("--radius", type=float, default=3e-4)
    s.add_argument("--tiles", type=int, default=3)
    s.add_argument("--shards", type=int, default=3)
    s.add_argument("--out", type=Path, default=Path("bench-region-drops"))
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.1f} (2 cores)")
    if args.what == "tiles":
        tiles(args.centres, args.widths, args.links, args.proven_width, args.proven_cost)
    else:
        args.out.mkdir(parents=True, exist_ok=True)
        square(args.radius, args.tiles, args.shards, args.out)
    print(f"load average at end: {os.getloadavg()[0]:.1f} (2 cores)")


if __name__ == "__main__":
    main()
