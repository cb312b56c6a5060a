"""Hostile models for the event windows (bench/region_review/cascade_model.py): a
guard that jumps below zero where another event fires (the engine cascades, with a
saltation along the first event's direction), a model whose points the engine sends
into a trap mode (a guard negative and rising where the set enters a mode: the engine
fires it at once), and a cycle whose own sequence of events cannot be enclosed."""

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


def test_a_window_encloses_the_cascade_where_a_pending_guard_jumps_below_zero():
    """In the wedge ``y0 < w0 < y0 + K q0^2`` the engine fires l at k's crossing, and the
    return map (module docstring of the model) has ``dw'/dy = -gamma rho`` and
    ``dw'/dw = rho``; elsewhere ``0`` and ``(1 - gamma) rho``.  The certified DP must hold
    both pieces (without the cascade terms it was ``+-1.1e-16`` in ``dw'/dy``)."""
    alpha, gamma, rho = 0.02, 0.05, 0.9
    model = _model("build", alpha=alpha, gamma=gamma, rho=rho, K=5e4)
    dp = enclose_hybrid_box(_problem(model), [ball_of(-R, R)] * 3).dp
    for piece in (-gamma * rho, 0.0):
        assert dp[1, 0].contains(flint.arb(piece))
    for piece in (rho, (1 - gamma) * rho):
        assert dp[1, 1].contains(flint.arb(piece))


def test_the_closed_form_wedge_is_what_the_engine_does():
    """The closed form the test above checks against, checked against the engine: one
    start in the cascade wedge and one outside, by central differences in y."""
    from symhop.simulate import simulate

    alpha, gamma, rho, K = 0.02, 0.05, 0.9, 5e4
    model = _model("build", alpha=alpha, gamma=gamma, rho=rho, K=K)

    def w_after(y, w, q):  # one return, from the section s = 0.5 in mKL
        traj = simulate(model.system, np.array([0.5, y, w, q]), t_end=1.0 + 1e-9)
        return float(traj.final_state[2])

    q = 1e-4  # the wedge is K q0^2 = 4e-4 wide in w0; the start sits in its middle
    y, eps = CENTRE[0], 1e-9
    y0 = rho * (y - alpha / 4)
    inside = gamma / 4 + (y0 + 0.5 * K * (rho * q) ** 2) / rho  # w0 in the wedge
    outside = gamma / 4 + (y0 - 1e-4) / rho  # w0 < y0: l first, no cascade
    for w, want in ((inside, -gamma * rho), (outside, 0.0)):
        dwdy = (w_after(y + eps, w, q) - w_after(y - eps, w, q)) / (2 * eps)
        assert abs(dwdy - want) < 1e-4, (w, dwdy, want)


def test_a_box_whose_points_the_engine_sends_away_is_refused_at_its_entry():
    model = _model("build_trap")
    start = np.array([0.5, CENTRE[0] - R, CENTRE[1] + 0.5 * R, 0.9 * R])
    from symhop.simulate import simulate

    traj = simulate(model.system, start, t_end=3.0)
    assert "mTrap" in {model.system.modes[m].name for m in np.unique(traj.mode)}
    with pytest.raises(CrossingError, match="not proven >= 0 where the window enters"):
        enclose_hybrid_box(_problem(model), [ball_of(-R, R)] * 3)


def test_a_failed_sequence_box_is_reported_not_raised(tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", CLI, "orbit", "--model", f"{MODEL}:build", "--no-fd",
         "--certify-region", "--region-path", "events", "--region-half", "1e-3",
         "--certificate", str(tmp_path / "c.json")],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "Traceback" not in out.stderr
    assert "NOT CERTIFIED" in out.stdout + out.stderr
