"""Hostile models for the event windows (bench/region_review/cascade_model.py): a
guard that jumps below zero where another event fires (the engine cascades, with a
saltation the window's terms do not contain), a model whose points the engine sends
into a trap mode, and a cycle whose own sequence of events cannot be enclosed.

The trap model's guard is negative and rising where the set enters a mode: the proof
counts such a guard quiet (it does not fall through zero), the engine fires it at once.
This model is refused by the window's jump check; the rule itself is unchanged
(:func:`certify.region.events.classify`), and a model that meets it outside a window
is not caught here."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.crossing import CrossingError  # noqa: E402
from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from symhop.models import load_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "bench" / "region_review" / "cascade_model.py"
R = 1e-6
CLI = "import sys; from symhop.cli import main; sys.exit(main())"
CENTRE = (0.005, 0.0125, 0.0)  # the cycle on the section at alpha, gamma = 0.02, 0.05


def _model(builder, **overrides):
    return load_model(f"{MODEL}:{builder}", overrides=overrides)


def _problem(model):
    return HybridRegion.of(model, CENTRE, np.eye(3))


def test_a_window_where_a_pending_guard_may_jump_below_zero_is_refused():
    """Without the check the window certified this box with a DP that misses the
    engine's (finite differences in the cascade wedge: -0.045 against +-1e-16)."""
    model = _model("build", alpha=0.02, gamma=0.05, rho=0.9, K=5e4)
    with pytest.raises(CrossingError, match="may jump below zero"):
        enclose_hybrid_box(_problem(model), [ball_of(-R, R)] * 3)


def test_a_box_whose_points_the_engine_sends_away_is_refused_by_the_jump_check():
    model = _model("build_trap")
    start = np.array([0.5, CENTRE[0] - R, CENTRE[1] + 0.5 * R, 0.9 * R])
    from symhop.simulate import simulate

    traj = simulate(model.system, start, t_end=3.0)
    assert "mTrap" in {model.system.modes[m].name for m in np.unique(traj.mode)}
    with pytest.raises(CrossingError, match="may jump below zero"):
        enclose_hybrid_box(_problem(model), [ball_of(-R, R)] * 3)


def test_a_failed_sequence_box_is_reported_not_raised(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", CLI, "orbit", "--model", f"{MODEL}:build", "--no-fd",
         "--certify-region", "--region-path", "events", "--region-half", "1e-3",
         "--certificate", str(tmp_path / "c.json")],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "Traceback" not in out.stderr
    assert "NOT CERTIFIED" in out.stdout + out.stderr
