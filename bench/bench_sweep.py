"""Benchmark of the basin sweep: one process, all local cores, and a Dask LocalCluster.

Prints the wall time of the same ``N x N`` basin map of the ``symhop`` gait (or of the
uncontrolled hopper if ``symhop`` is not registered) for each engine and checks the
three give identical outcomes and distances equal to rounding.
``python bench/bench_sweep.py [N] [--controller NAME] [--skip-serial]`` (default 15, the
symhop gait).  ``--param`` instead times one process's ``sweep param`` cell (Newton, then
the accuracy check that gives the multipliers their error bound) against Newton alone on
the same values, in this process, with CPU and wall time and the load.  A large basin
is ``N = 100 --controller none`` (``symhop sweep basin --n 100``, whose default law is
``none``); the Dask row runs the sweep through a scheduler address, as ``symhop sweep
basin --scheduler ADDRESS`` does.
"""

from __future__ import annotations

import os
import time

import numpy as np


def main(n: int = 15, controller: str | None = None, serial: bool = True) -> int:
    from distributed import LocalCluster

    from certify.orbit.basin import basin_map
    from certify.orbit.fixedpoint import find_fixed_point
    from certify.orbit.model import return_map
    from symhop.hopper.controllers import CONTROLLERS
    from symhop.models import load_model

    name = controller or ("symhop" if "symhop" in CONTROLLERS else "none")
    spec = load_model("hopper", {"controller": name})
    target = find_fixed_point(return_map(spec), spec.seed()).x
    kw = dict(n=n, extent=1.0, t_end=12.0, progress=False)
    cores = os.cpu_count() or 1
    runs = {}
    start = time.perf_counter()
    if serial:
        runs["1 process"] = basin_map(spec, target, workers=1, **kw)
    runs[f"{cores} local processes"] = basin_map(spec, target, **kw)
    with LocalCluster(n_workers=cores, threads_per_worker=1, dashboard_address=None) as cl:
        runs[f"dask LocalCluster ({cores} workers)"] = basin_map(
            spec, target, scheduler=cl.scheduler_address, **kw)
    print(f"{n}x{n} basin of the {name} gait ({n * n} drops of 12 s), {cores} cores, load "
          f"average {os.getloadavg()[0]:.1f}:")
    for label, b in runs.items():
        print(f"  {label:32s} {b.wall_time:7.2f} s  ({b.counts()})")
    first = next(iter(runs.values()))
    same = all(np.array_equal(first.outcome, b.outcome) for b in runs.values())
    diff = max(float(np.nanmax(np.abs(first.distance - b.distance))) for b in runs.values())
    # outcomes must agree exactly; distances agree to rounding (a sum over a frozenset of
    # legs in a controller iterates in string-hash order, which differs by process)
    print(f"identical outcomes across engines: {same}; max distance difference {diff:.1e}; "
          f"total {time.perf_counter() - start:.1f} s")
    return 0 if same and diff < 1e-9 else 1

def param_cells(n: int = 10, controller: str = "symhop") -> int:
    """A sweep cell (:func:`certify.orbit.model.orbit_cell`) against its Newton alone."""
    from certify.orbit.fixedpoint import find_fixed_point
    from certify.orbit.model import OrbitTask, orbit_cell, return_map
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": controller})
    base = spec.param("K_E")
    specs = [spec.with_params({"K_E": float(v)}) for v in np.linspace(0.25, 2.5, n) * base]
    guess = tuple(spec.seed())
    orbit_cell(OrbitTask(specs[0], guess, None))  # compiles outside the timing
    rows: dict[str, tuple[float, float]] = {}
    for _ in range(2):  # alternate, keep the faster round of each (load varies)
        for label, fn in (("Newton alone", lambda q: find_fixed_point(return_map(q),
                                                                      np.asarray(guess))),
                          ("sweep cell (Newton + accuracy check)",
                           lambda q: orbit_cell(OrbitTask(q, guess, None)))):
            wall, cpu = time.perf_counter(), time.process_time()
            for q in specs:
                fn(q)
            took = (time.perf_counter() - wall, time.process_time() - cpu)
            rows[label] = min(rows.get(label, took), took)
    print(f"{n} K_E values of the {controller} gait, one process, load average "
          f"{os.getloadavg()[0]:.1f}:")
    for label, (wall, cpu) in rows.items():
        print(f"  {label:38s} wall {wall:6.2f} s  cpu {cpu:6.2f} s")
    return 0


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=15)
    parser.add_argument("--controller", default=None)
    parser.add_argument("--skip-serial", action="store_true")
    parser.add_argument("--param", action="store_true", help="time sweep param cells")
    a = parser.parse_args()
    if a.param:
        raise SystemExit(param_cells(a.n if a.n != 15 else 10, a.controller or "symhop"))
    raise SystemExit(main(a.n, a.controller, not a.skip_serial))
