"""Benchmark: how a hopper drop tile's enclosure widens event by event on its first return.

A drop tile is the hopper at rest at 3.5 m with body angles ``(theta0, phi0)`` in
``centre +- w`` (``z`` and the rates fixed), carried by the events path's C^1 Lohner set
(compiled steps, order 14, tol 1e-15) through its touchdowns, stance and lift-offs to
the apex.  For each ``w`` the bench prints the widest radius of the set's box after
every event and where a window starts, and how the passage ends.  It shows where the
enclosure outgrows the set: at ``(0.3, 0.3)`` the touchdowns widen the set about 23
times at every ``w`` (the flow's own sensitivity), and the four-leg stance then shrinks
it at ``w = 1e-6`` but lets it run away at ``3e-6``, where the lift-offs' transversality
is lost.  The baseline is the same tile at the smaller ``w``, in the same process.

Run: ``nice .venv/bin/python bench/bench_region_stance.py [--centre 0.3,0.3]
[--widths 1e-6,3e-6]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def trace(problem: Any, w: float) -> None:
    """Carry the tile ``+- w`` through its first return, printing the set's radius."""
    from flint import arb

    from certify.region.crossing import CrossingError
    from certify.region.events import lohner_start
    from certify.region.passage import passage, start_set
    from certify.region.system_tapes import start_mode, system_tapes

    tp = system_tapes(problem.loop, problem.settings.backend)
    box = [arb(0), arb(0, w), arb(0, w), arb(0), arb(0)]
    xc, v0, dev, _, _ = start_set(problem.centre, problem.basis, tp, box)
    enc = lohner_start(xc, v0, dev)

    def show(what: str, s: Any) -> None:
        print(f"    {max(float(b.rad()) for b in s.box):9.2e}  {what}")

    print(f"  w = {w:g}: widest radius of the set's box")
    t0, w0 = time.process_time(), time.perf_counter()
    try:
        c, _, _ = passage(tp, enc, start_mode(tp, enc.box), problem.settings,
                          problem.max_events, observe=show)
        end = f"at the apex, radius {max(float(b.rad()) for b in c.image):.2e}"
    except CrossingError as exc:
        end = f"not proven: {exc}"
    print(f"    {end} ({time.process_time() - t0:.1f} s CPU, "
          f"{time.perf_counter() - w0:.1f} s wall, load {os.getloadavg()[0]:.1f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--centre", default="0.3,0.3", help="theta0,phi0 of the tile [rad]")
    ap.add_argument("--widths", default="1e-6,3e-6", help="half-widths w, comma-separated")
    args = ap.parse_args()
    try:
        th, ph = (float(v) for v in args.centre.split(","))
        widths = [float(v) for v in args.widths.split(",")]
    except ValueError:
        ap.error("--centre takes two numbers theta0,phi0 and --widths a comma-separated "
                 "list of numbers")
    if not all(w > 0 for w in widths):
        ap.error("--widths: every half-width must be > 0")

    from certify.region.hybrid_map import HybridRegion
    from certify.region.spec import Settings
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    st = Settings(order=14, h0=0.02, tol=1e-15, backend="compiled")
    problem = HybridRegion.of(spec, (3.5, th, ph, 0.0, 0.0), np.eye(5), settings=st)
    print(f"hopper drop tile ({th:g}, {ph:g}), events path, dp {problem.dp_method}:")
    for w in widths:
        trace(problem, w)


if __name__ == "__main__":
    main()
