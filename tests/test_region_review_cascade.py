"""Hostile models for the event windows (bench/region_review/cascade_model.py; the
findings are in FINDINGS.md of the review branch): each test states what a sound proof
must do and is expected to fail until the window code handles the case."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.orbit.model import return_map  # noqa: E402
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


@pytest.mark.xfail(strict=True, reason="F1: a pending guard that jumps down at another "
                   "event (an engine cascade) is counted fired with the wrong saltation")
def test_the_window_dp_contains_the_maps_jacobian_where_the_engine_cascades():
    model = _model("build", alpha=0.02, gamma=0.05, rho=0.9, K=5e4)
    res = enclose_hybrid_box(_problem(model), [ball_of(-R, R)] * 3)
    lo = np.array([[float(res.dp[i, j].lower()) for j in range(3)] for i in range(3)])
    hi = np.array([[float(res.dp[i, j].upper()) for j in range(3)] for i in range(3)])
    rm = return_map(model)
    ys = np.array(CENTRE)
    rm.coords(np.insert(ys, 0, 0.5))

    def p(z):
        return rm.evaluate(ys + z, jacobian=False, guess=0.5).y1 - ys

    eps = 5e4 * 0.9 * (0.9 * R) ** 2 / 3  # inside the cascade wedge
    z = np.array([-0.5 * R, -0.5 * R + eps, 0.9 * R])
    h = eps / 20
    fd = np.column_stack([(p(z + h * e) - p(z - h * e)) / (2 * h) for e in np.eye(3)])
    assert np.all((lo - 1e-6 <= fd) & (fd <= hi + 1e-6)), fd


@pytest.mark.xfail(strict=True, reason="F2: a guard negative and rising where the set "
                   "enters a mode is quiet for the proof but fires in the engine")
def test_a_box_whose_points_the_engine_sends_away_is_not_enclosed():
    model = _model("build_trap")
    start = np.array([0.5, CENTRE[0] - R, CENTRE[1] + 0.5 * R, 0.9 * R])
    from symhop.simulate import simulate

    traj = simulate(model.system, start, t_end=3.0)
    assert "mTrap" in {model.system.modes[m].name for m in np.unique(traj.mode)}
    with pytest.raises(CrossingError):
        enclose_hybrid_box(_problem(model), [ball_of(-R, R)] * 3)


@pytest.mark.xfail(strict=True, reason="F3: a failed passage of the tiny box that fixes "
                   "the event sequence is a traceback, not NOT CERTIFIED")
def test_a_failed_sequence_box_is_reported_not_raised(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", CLI, "orbit", "--model", f"{MODEL}:build", "--no-fd",
         "--certify-region", "--region-path", "events", "--region-half", "1e-3",
         "--certificate", str(tmp_path / "c.json")],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "Traceback" not in out.stderr
    assert "NOT CERTIFIED" in out.stdout + out.stderr
