"""Benchmark: rigorous region of attraction (certify.region) against a float baseline.

* Van der Pol (mu = 1), ``S = x* +- 0.02`` in 16 boxes on 2 workers: certify (ball
  arithmetic) and verify (recompute), against the float check a user would write: the
  return map of 16 sample points with ``scipy.integrate.solve_ivp`` (proves nothing).
* Hopper (symhop law), 2 workers: the core S (one box of half-width ``--hopper-box``
  around the apex fixed point, by contraction) and every level drop from 3.5 m with
  |theta0|, |phi0| <= ``--drops`` chained into it (C^0 enclosures, ``--drop-tiles`` tiles
  per side, split at most ``--split`` times, ``--shrink`` per return), against the float
  check a user would write: 1000 simulated drops (proves nothing).  The goal is
  r = 0.3 in < 10 min on 2 cores.

* Per-passage time of one hopper tile, ``--passages``: the same tile's return map
  enclosed with the arb tapes and with the compiled interval C, one after the other in
  this process (the compile and the first, cache-filling call are timed apart): the
  level-gait core (events path, Jordan chart, +-1e-6), the drop tile (0.3, 0.3) +-1e-6
  (events path) and the level drop tile +-3e-4 (contact path).

Run: ``.venv/bin/python bench/bench_region.py [--quick] [--passages [--order 14]]
[--hopper-box 1e-4] [--drops 3e-4] [--drop-tiles 1] [--split 0] [--shrink 0.7]`` (the
defaults are the report's run; the largest proven set is ``--drops 6e-4 --drop-tiles 2
--split 1 --shrink 8``).  Wall and CPU seconds (this process and its workers) are
printed with the load average before and after: on a shared machine the wall time is
noisy, the CPU time much less so.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

X_STAR = 2.00861986087484


def float_baseline(points: np.ndarray) -> float:
    start = time.perf_counter()

    def ev(t: float, s: np.ndarray) -> float:
        return float(s[1])

    ev.direction = -1  # type: ignore[attr-defined]
    for x in points:
        solve_ivp(lambda t, s: [s[1], (1 - s[0] ** 2) * s[1] - s[0]], [0, 10], [x, 0.0],
                  events=ev, rtol=1e-12, atol=1e-12, first_step=1e-3)
    return time.perf_counter() - start


def main() -> None:
    from certify.region import VanDerPol, certify_region, verify_region

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="Van der Pol with 4 boxes, no hopper")
    ap.add_argument("--passages", action="store_true",
                    help="only the per-passage times of hopper tiles, arb against compiled")
    ap.add_argument("--order", type=int, default=14,
                    help="Taylor order of the events-path passages (--passages)")
    ap.add_argument("--hopper-box", type=float, default=1e-4)
    ap.add_argument("--drops", type=float, default=3e-4)
    ap.add_argument("--split", type=int, default=0)
    ap.add_argument("--drop-tiles", type=int, default=1)
    ap.add_argument("--shrink", type=float, default=0.7)
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.1f} (2 cores)")
    if args.passages:
        passage_bench(args.order)
        print(f"load average at end: {os.getloadavg()[0]:.1f} (2 cores)")
        return
    n = 4 if args.quick else 16
    base = float_baseline(np.linspace(X_STAR - 0.02, X_STAR + 0.02, n))
    t0 = time.perf_counter()
    res = certify_region(VanDerPol(), [X_STAR - 0.02], [X_STAR + 0.02], [n], np.eye(1),
                         workers=2, progress=False)
    t_cert = time.perf_counter() - t0
    t0 = time.perf_counter()
    ok, _ = verify_region(res.as_dict(), workers=2, progress=False)
    t_ver = time.perf_counter() - t0
    print(f"van der pol, {n} boxes, 2 workers: certify {t_cert:.1f} s ({res.certified}, "
          f"|DP| <= {res.contraction:.3g}), verify {t_ver:.1f} s ({ok}); float sampling "
          f"baseline of {n} points {base:.2f} s (proves nothing)")
    if args.quick:
        return
    hopper_bench(args.hopper_box, args.drops, args.split, args.drop_tiles, args.shrink)
    print(f"load average at end: {os.getloadavg()[0]:.1f} (2 cores)")


def _cpu() -> float:
    """CPU seconds of this process and of its finished workers."""
    own, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _passage(label: str, make: Any, box: list[Any], repeats: int = 3) -> None:
    """Time one passage of ``box`` with each backend (``make(backend) -> (problem,
    enclose)``); the first call per backend fills the tape and library caches.  Each
    backend's passage is timed ``repeats`` times and its least CPU time printed (the
    others are the machine's noise), the same rule for both."""
    from certify.region.crossing import CrossingError

    out = []
    for backend in ("compiled", "arb"):
        problem, enclose = make(backend)
        t0 = time.perf_counter()
        try:
            enclose(problem, box)  # builds the tapes (and compiles, on a cold cache)
            first = time.perf_counter() - t0
            runs = []
            for _ in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                res = enclose(problem, box)
                runs.append((time.process_time() - c0, time.perf_counter() - t0))
        except CrossingError as exc:
            out.append(f"{backend} failed after {time.perf_counter() - t0:.1f} s: {exc}")
            continue
        cpu, wall = min(runs)
        width = max(float(v.rad()) for v in res.image)
        out.append(f"{backend} {cpu:.2f} s CPU (least of {len(runs)} runs, {wall:.2f} s wall; "
                   f"the first call {first:.1f} s), image half-width <= {width:.2g}")
    print(f"  {label}:\n    " + "\n    ".join(out))


def passage_bench(order: int = 14) -> None:
    from flint import arb

    from certify.orbit.model import analyse_model
    from certify.region.contact_map import ContactRegion, enclose_contact_box
    from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box, region_chart
    from certify.region.spec import Settings
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    fp = analyse_model(spec, check_fd=False, check_step=False, certify=False).full
    chart = region_chart(np.asarray(fp.jacobian, dtype=float))

    def events(centre: Any, basis: Any) -> Any:
        def make(backend: str) -> Any:
            st = Settings(order=order, h0=0.02, tol=1e-15, backend=backend)
            return HybridRegion.of(spec, centre, basis, settings=st), enclose_hybrid_box
        return make

    print(f"one passage of a hopper tile (symhop law; events path: Taylor order {order}), "
          "each backend in this process:")
    _passage("core, events path, Jordan chart +-1e-6", events(fp.y, chart), [arb(0, 1e-6)] * 5)
    _passage("drop (0.3, 0.3) +-1e-6, events path", events((3.5, 0.3, 0.3, 0.0, 0.0),
                                                           np.eye(5)),
             [arb(0), arb(0, 1e-6), arb(0, 1e-6), arb(0), arb(0)])
    _passage("level drop +-3e-4, contact path", lambda b: (ContactRegion.of(spec, backend=b),
                                                           enclose_contact_box),
             [arb(3.5), arb(0, 3e-4), arb(0, 3e-4), arb(0), arb(0)])


def hopper_bench(w: float, r: float, split: int, tiles: int, shrink: float) -> None:
    from certify.orbit.model import analyse_model
    from certify.region import certify_region
    from certify.region.certificate import norm_matrix
    from certify.region.chain import ChainPlan
    from certify.region.contact_map import ContactRegion
    from certify.region.sampling import sample_region
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    problem = ContactRegion.of(spec)
    gait = analyse_model(spec, check_fd=False, check_step=False, certify=False)
    y = np.asarray(gait.full.y, dtype=float)
    lower, upper = problem.drops(r, {"height": 3.5})  # the level drops from 3.5 m
    plan = ChainPlan(lower, upper, (1, tiles, tiles, 1, 1),
                     min_side=1.0 / (tiles * 2 ** split), shrink=shrink)
    t0, c0 = time.perf_counter(), _cpu()
    res = certify_region(problem, list(y - w), list(y + w), [1] * 5,
                         norm_matrix(np.asarray(gait.full.jacobian, dtype=float)),
                         workers=2, progress=False, drops=plan)
    total, cpu = time.perf_counter() - t0, _cpu() - c0
    t0 = time.perf_counter()
    smp = sample_region(spec, y, np.array(plan.lower), np.array(plan.upper), n=1000)
    base = time.perf_counter() - t0
    print(f"hopper symhop, core box +-{w:g} (5-D): certified {res.certified} in "
          f"{res.seconds:.0f} s ({res.reason}); drops |theta0|, |phi0| <= {r:g}: proven "
          f"{res.drops_ok} ({len(res.proven_tiles)} of {len(res.chains)} tiles, "
          f"{res.chain_seconds:.0f} s); total {total:.0f} s wall, {cpu:.0f} s CPU on 2 "
          f"workers; float baseline: "
          f"1000 simulated drops {base:.0f} s, {smp.passed} converge (proves nothing)")


if __name__ == "__main__":
    main()
