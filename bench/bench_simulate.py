"""Benchmark: the 10 s uncontrolled tilted drop, symhop vs scipy's DOP853, in one script.

Both integrate the same closed-loop flows (CasADi functions) with one event function
per leg guard.  The baseline is ``solve_ivp(method="DOP853", rtol=1e-10, atol=1e-12)``
restarted at every event (``symhop.reference.simulate_scipy``).  symhop's compile
time (once per model, cached on disk) is reported separately from the run time.

Run: ``.venv/bin/python bench/bench_simulate.py [--repeat N]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from symhop import simulate
from symhop.hopper import build_hopper
from symhop.hopper.analysis import energy_drift
from symhop.reference import simulate_scipy
from symhop.simulate import kernel_for


def scipy_drift(hopper, xs: np.ndarray) -> float:
    system, p = hopper.system, hopper.system.params
    e = np.array([float(hopper.energy_function(system.mode_index(system.mode_of(x, p)))(x, p))
                  for x in xs])
    return float(np.max(np.abs(e - e[0])) / abs(e[0]))


def best_of(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--t-end", type=float, default=10.0)
    args = parser.parse_args()
    hopper = build_hopper()
    x0 = hopper.initial_state(2.0, 0.3, 0.1)
    start = time.perf_counter()
    kernel_for(hopper.system)
    print(f"symhop kernel build + compile (or cache load): {time.perf_counter() - start:.2f} s")

    t_ref, (_, xs, events) = best_of(
        lambda: simulate_scipy(hopper.system, x0, args.t_end, rtol=1e-10, atol=1e-12),
        max(1, args.repeat // 2))
    d_ref = scipy_drift(hopper, xs)
    print(f"scipy DOP853 rtol=1e-10 atol=1e-12: {t_ref * 1e3:9.2f} ms  drift {d_ref:.2e}  "
          f"events {len(events)}")
    print(f"{'symhop step':>14} {'time [ms]':>10} {'drift':>9} {'events':>7} {'speed-up':>9}")
    for step in (5e-4, 1e-3, 2e-3, 4e-3):
        t_ours, traj = best_of(lambda s=step: simulate(hopper.system, x0, args.t_end, step=s),
                               args.repeat)
        drift = energy_drift(hopper, traj)
        verdict = "drift <= baseline" if drift <= d_ref else "drift WORSE than baseline"
        print(f"{step:14.1e} {t_ours * 1e3:10.2f} {drift:9.2e} {len(traj.events):7d} "
              f"{t_ref / t_ours:8.1f}x  {verdict}")


if __name__ == "__main__":
    main()
