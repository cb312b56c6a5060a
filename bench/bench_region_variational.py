"""DP of a box by the variational lift against the C^1 Lohner set, in one process.

For each model and half-width ``r`` it encloses the return map over the box
``|z|_inf <= r`` around the float cycle (``z`` the events path's Jordan coordinates)
both ways, and prints the widest radius of an entry of the ``DP`` enclosure, the
rigorous bound on ``|DP|_inf`` that the contraction claim uses, and the CPU and wall
time of one passage.  The float column is the best any enclosure could do: the largest norm and
half the widest spread of one entry of the float ``DP`` at 40 random points of the box
(a measurement, not a proof).  A ``-`` marks a box that one passage could not take
whole (a certificate splits it).

Usage: ``.venv/bin/python bench/bench_region_variational.py [MODEL ...]`` (default
``van_der_pol rimless_wheel compass_gait``; the first call compiles each model's
interval C, about 10 s for the compass gait's lift).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace

import numpy as np
from flint import arb

from certify.orbit.model import analyse_model, return_map
from certify.region.certificate import norm_bound
from certify.region.crossing import CrossingError
from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box
from symhop.models import load_model

RADII = {"van_der_pol": (4e-3, 1e-2), "rimless_wheel": (1e-3, 1e-2),
         "compass_gait": (1e-6, 1.25e-4, 5e-4, 1e-3)}


def float_dp(spec, fp, problem, r: float, n: int = 40) -> tuple[float, float]:
    """``(max |DP_z|_inf, half the widest entry spread)`` of the float map on the box."""
    lm = np.array(problem.basis)
    t, ys = np.linalg.inv(lm), np.asarray(fp.y, dtype=float)
    rm, sec = return_map(spec), spec.section
    rm.coords(np.insert(ys, spec.system.state_names.index(sec.state), sec.value))
    rng = np.random.default_rng(1)
    dps = np.array([t @ rm.evaluate(ys + lm @ rng.uniform(-r, r, ys.size), jacobian=True,
                                    guess=sec.value).jacobian @ lm for _ in range(n)])
    return np.abs(dps).sum(axis=2).max(), (dps.max(axis=0) - dps.min(axis=0)).max() / 2


def one(problem, r: float) -> str:
    k = len(problem.centre)
    t, w = time.process_time(), time.perf_counter()
    try:
        res = enclose_hybrid_box(problem, [arb(0, r)] * k, split=0)
    except CrossingError:
        return f"{'-':>9} {'-':>8} {'-':>13}"
    cpu, wall = time.process_time() - t, time.perf_counter() - w
    rad = max(float(res.dp[a, b].rad()) for a in range(k) for b in range(k))
    bound = float(norm_bound(res.dp, np.eye(k)).upper())
    return f"{rad:9.3g} {bound:8.4f} {cpu:5.2f}/{wall:5.2f}s"


def main(names: list[str]) -> None:
    print(f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs; CPU/wall time per passage")
    print(f"{'model':14s} {'r':>8} | {'float |DP|':>10} {'spread':>8} | "
          f"{'Lohner rad':>9} {'bound':>8} {'CPU/wall':>13} | {'lift rad':>9} {'bound':>8} "
          f"{'CPU/wall':>13}")
    for name in names:
        spec = load_model(name)
        fp = analyse_model(spec, check_fd=False, check_step=False, certify=False).full
        lift = HybridRegion.at_cycle(spec, fp, "compiled", "variational")
        lohner = replace(lift, dp_method="lohner")
        one(lift, 1e-9)  # compile outside the timings
        one(lohner, 1e-9)
        for r in RADII.get(name, (1e-4, 1e-3)):
            nrm, spread = float_dp(spec, fp, lift, r)
            print(f"{name:14s} {r:8.2g} | {nrm:10.4f} {spread:8.3g} | {one(lohner, r)} | "
                  f"{one(lift, r)}")


if __name__ == "__main__":
    main(sys.argv[1:] or list(RADII))
