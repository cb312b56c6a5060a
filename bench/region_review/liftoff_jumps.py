"""How far the hopper's lift-off guards jump where another leg lifts off (floats).

Each leg's lift-off guard ``c_i = z0 + u_i(x) - z_i`` carries its mode's law, so where
leg ``k`` lifts off from the four-leg stance, leg ``l``'s guard changes from the guard
of mode ``l1+l2+r1+r2`` to the guard of the mode without ``k``.  Where that jump is
not proven ``>= 0`` the event windows enclose the cascade it allows
(certify/region/saltation.py); this script measures how far it goes in floats at the
level gait's lift-off state and at random states around it (a measurement, not a
proof).

Usage: ``.venv/bin/python bench/region_review/liftoff_jumps.py [N]`` (default 2000).
"""

from __future__ import annotations

import sys

import numpy as np

from certify.orbit.model import analyse_model
from symhop import simulate
from symhop.models import load_model

LEGS = ("l1", "l2", "r1", "r2")
STANCE = "l1+l2+r1+r2"


def main(n: int) -> None:
    spec = load_model("hopper", {"controller": "symhop"})
    system = spec.system
    fp = analyse_model(spec, check_fd=False, check_step=False, certify=False).full
    apex = np.insert(np.asarray(fp.y, dtype=float), 3, 0.0)  # zdot = 0 at the apex
    run = simulate(system, apex, 2.0)
    liftoff = next(e for e in run.events if e.source == STANCE)
    state = simulate(system, apex, liftoff.time * (1 - 1e-12)).final_state  # just before
    guards = {g.name: g for g in system.guards}
    params = np.asarray(system.params, dtype=float)
    rng = np.random.default_rng(5)
    scale = np.array([1e-6, 1e-6, 1e-6, 1e-5, 1e-5, 1e-5])
    worst = (np.inf, None)
    for x in [state] + [state + scale * rng.standard_normal(6) for _ in range(n - 1)]:
        for k in LEGS:
            after = "+".join(leg for leg in LEGS if leg != k)
            for leg in (leg for leg in LEGS if leg != k):
                before = float(guards[f"{STANCE}:liftoff:{leg}"].function(x, params))
                now = float(guards[f"{after}:liftoff:{leg}"].function(x, params))
                if now - before < worst[0]:
                    worst = (now - before, (k, leg))
    print(f"{n} states at and around the level gait's lift-off (t = {liftoff.time:.6f} s): "
          f"the most negative jump of a lift-off guard where another leg lifts off is "
          f"{worst[0]:.3g} m (leg {worst[1][1]} where {worst[1][0]} lifts off)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
