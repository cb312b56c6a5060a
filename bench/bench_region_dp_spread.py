"""How much a model's float DP varies over boxes around its cycle, in the region proof's
norm: what an enclosure of DP over a box could at best be (a measurement, not a proof).

For each half-width ``r`` it samples ``n`` points ``y* + L z``, ``z`` uniform in
``[-r, r]^k`` (``L`` the real Jordan basis of the float Jacobian, as the events path's
``S``), and prints the largest ``|L^-1 DP L|_inf`` found and the widest spread of one
entry of ``L^-1 DP L``.  Compare with the widths of a certificate's stored DP enclosures.

Usage: ``.venv/bin/python bench/bench_region_dp_spread.py [MODEL] [N]`` (default
``compass_gait``, 40).
"""

from __future__ import annotations

import sys

import numpy as np

from certify.orbit.model import analyse_model, return_map
from certify.region.jordan import region_chart
from symhop.models import load_model

RADII = (1e-4, 1e-3, 3e-3, 1e-2)


def main(name: str, n: int) -> None:
    spec = load_model(name)
    fp = analyse_model(spec, check_fd=False, check_step=False, certify=False).full
    ys = np.asarray(fp.y, dtype=float)
    lm = region_chart(np.asarray(fp.jacobian, dtype=float))
    t = np.linalg.inv(lm)
    rm = return_map(spec)
    sec = spec.section
    rm.coords(np.insert(ys, spec.system.state_names.index(sec.state), sec.value))
    rng = np.random.default_rng(1)
    print(f"{name}: spectral radius {max(abs(np.linalg.eigvals(fp.jacobian))):.3g}")
    for r in RADII:
        dzs = []
        for _ in range(n):
            z = rng.uniform(-r, r, ys.size)
            mp = rm.evaluate(ys + lm @ z, jacobian=True, guess=sec.value)
            dzs.append(t @ mp.jacobian @ lm)
        d = np.array(dzs)
        print(f"  +-{r:g}: max |T DP T^-1|_inf {np.abs(d).sum(axis=2).max():.3f}, widest "
              f"entry spread {(d.max(axis=0) - d.min(axis=0)).max():.3g} ({n} points)")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "compass_gait",
         int(sys.argv[2]) if len(sys.argv) > 2 else 40)
