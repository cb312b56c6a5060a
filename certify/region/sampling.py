"""Plain-simulation check of a certified region (a check, not part of the proof).

Random section states in the box ``S`` (the chart: every state but the section's) are
simulated with the float engine (:func:`symhop.simulate`) for a few returns, watched by
the model's section observer (:meth:`symhop.models.spec.ModelSpec.section_observer`:
the hopper's apexes); a start passes when the run completes and its last crossing is
much closer to the fixed point than the start was.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["SampleCheck", "sample_region"]


@dataclass(frozen=True)
class SampleCheck:
    """``n`` random starts in ``S``; ``passed`` of them converge (see the module doc)."""

    n: int
    passed: int
    worst_ratio: float  # max over starts of |last crossing - y*| / |start - y*| (inf norm)
    t_end: float
    starts: Any = None  # the n starts (n x k array, section chart), for figures

    def as_dict(self) -> dict[str, Any]:
        return {"samples": self.n, "converged": self.passed, "worst_ratio": self.worst_ratio,
                "t_end": self.t_end}


def sample_region(model: Any, target: Any, lower: Any, upper: Any, *, n: int = 1000,
                  t_end: float = 5.0, seed: int = 14, floor: float = 1e-12) -> SampleCheck:
    """Simulate ``n`` starts of the model spec ``model`` uniform in ``[lower, upper]``
    (section chart: the states but the section's, which is set to the section's value;
    the hopper's apex chart ``z, theta, phi, thetadot, phidot``); a start passes with
    >= 2 section crossings and a last one within ``max(1e-2 |start - y*|, floor)`` of
    ``y*``."""
    from symhop.simulate import simulate

    sec = model.the_section()
    gone = model.system.state_names.index(sec.state)
    observer = model.section_observer()
    rng = np.random.default_rng(seed)
    y_star = np.asarray(target, dtype=float)
    keep = [i for i in range(model.system.nx) if i != gone]
    passed, worst = 0, 0.0
    starts = []
    for _ in range(n):
        y = rng.uniform(lower, upper)
        starts.append(y)
        x = np.insert(y, gone, sec.value)
        traj = simulate(model.system, x, t_end, observers=(observer,))
        obs = [np.asarray(o.x)[keep] for o in traj.observations]
        d0 = float(np.max(np.abs(y - y_star)))
        if traj.status.value != "completed" or len(obs) < 2:
            worst = float("inf")
            continue
        d = float(np.max(np.abs(obs[-1] - y_star)))
        worst = max(worst, d / d0 if d0 > 0 else 0.0)
        passed += d <= max(1e-2 * d0, floor)
    return SampleCheck(n, passed, worst, t_end, np.array(starts))
