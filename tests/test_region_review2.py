"""Hostile models for the event windows' cascade terms (bench/region_review/bag_model.py):
two pending guards that the engine fires in one bag where a third event fires, with an
interaction between the two in the flow (``z' = c`` once both have fired)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from symhop.models import load_model  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "bench" / "region_review" / "bag_model.py"
R = 1e-6
ALPHA, BETA, C, RHO, K = 0.02, 0.03, 0.2, 0.5, 1e4  # build_twin's values (gamma = 0)
CENTRE = (ALPHA / 4, 0.0, BETA / 4, C / 4, 0.0)  # the cycle on the section s = 0.5


def _model():
    return load_model(f"{MODEL}:build_twin")


def _z_after(model, y, w, q):
    from symhop.simulate import simulate

    start = np.array([0.5, y, w, CENTRE[2], CENTRE[3], q])
    traj = simulate(model.system, start, t_end=1.0 + 1e-9)
    return float(traj.final_state[4])


def test_the_engine_fires_the_bag_at_ks_crossing():
    """In the wedge ``y0 < w0 < y0 + K q0^2`` the engine fires l and j in one bag at k's
    crossing, so z grows from k's time: ``dz'/dy = -c rho``; outside it ``0``."""
    model = _model()
    q = 0.9e-6
    wedge = K * (RHO * q) ** 2 / RHO  # in w, at y = y*
    eps = 1e-11
    for w, want in ((0.5 * wedge, -C * RHO), (-0.5 * wedge, 0.0)):
        y = CENTRE[0]
        dzdy = (_z_after(model, y + eps, w, q) - _z_after(model, y - eps, w, q)) / (2 * eps)
        assert abs(dzdy - want) < 1e-4, (w, dzdy, want)


def test_a_chain_of_cascades_is_held():
    """k -> l -> j in three cascades (j's guard lower in mKL, not mK): the window's terms
    take j's jump from mKL, so the certified dz'/dy holds the engine's -c rho."""
    alpha, gamma, beta, c, rho, k = 0.02, 0.05, 0.03, 0.5, 0.9, 5e4
    model = load_model(f"{MODEL}:build_chain")
    centre = (alpha / 4, gamma / 4, beta / 4, c / 4, 0.0)
    dp = enclose_hybrid_box(HybridRegion.of(model, centre, np.eye(5)),
                            [ball_of(-R, R)] * 5).dp
    assert dp[3, 0].contains(flint.arb(-c * rho)) and dp[3, 0].contains(flint.arb(0.0))

    from symhop.simulate import simulate

    q = 0.9e-6
    q0, y = rho * q, centre[0]
    w = gamma / 4 + k * q0**2 / 2 / rho
    v = beta / 4 + k * q0**2 / 3 / rho

    def z_after(yy):
        traj = simulate(model.system, np.array([0.5, yy, w, v, centre[3], q]),
                        t_end=1.0 + 1e-9)
        return float(traj.final_state[4])

    eps = 1e-11
    assert abs((z_after(y + eps) - z_after(y - eps)) / (2 * eps) + c * rho) < 1e-4


def test_the_certified_dp_holds_the_bag():
    model = _model()
    dp = enclose_hybrid_box(HybridRegion.of(model, CENTRE, np.eye(5)),
                            [ball_of(-R, R)] * 5).dp
    assert dp[3, 0].contains(flint.arb(0.0))
    assert dp[3, 0].contains(flint.arb(-C * RHO))


def test_the_cli_certificate_holds_the_engines_jacobian(tmp_path):
    cert = tmp_path / "c.json"
    cli = "import sys; from symhop.cli import main; sys.exit(main())"
    out = subprocess.run(
        [sys.executable, "-c", cli, "orbit", "--model", f"{MODEL}:build_twin", "--no-fd",
         "--certify-region", "--region-path", "events", "--region-half", "1e-6",
         "--certificate", str(cert)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "CERTIFIED" in out.stdout and "NOT CERTIFIED" not in out.stdout, out.stdout
    check = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "region_review" / "bag_check.py"), str(cert),
         "build_twin"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "entries outside the certified DP: 0" in check.stdout, check.stdout


CLASH = ROOT / "bench" / "region_review" / "clash_model.py"


def _orbit(target: str, cert: Path) -> str:
    cli = "import sys; from symhop.cli import main; sys.exit(main())"
    out = subprocess.run(
        [sys.executable, "-c", cli, "orbit", "--model", target, "--no-fd", "--certify-region",
         "--region-path", "events", "--region-half", "1e-6", "--certificate", str(cert)],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "Traceback" not in out.stderr, out.stderr
    return out.stdout + out.stderr


def test_the_clash_models_engine_sends_points_of_s_to_the_trap():
    """A start of S (k fires first, q != 0) enters mK with its guard t at -1e4 q^2: the
    engine fires it at once and the point never returns."""
    from symhop.simulate import simulate

    model = load_model(f"{CLASH}:build")
    start = np.array([0.5, 0.005 - 0.5e-6, 0.0125 + 0.5e-6, 0.008, 0.02, 0.9e-6])
    traj = simulate(model.system, start, t_end=3.0)
    assert "mTrap" in {model.system.modes[m].name for m in np.unique(traj.mode)}


def test_without_the_decoy_the_trap_is_refused(tmp_path):
    out = _orbit(f"{CLASH}:build_plain", tmp_path / "c.json")
    assert "NOT CERTIFIED" in out and "not proven >= 0 where the window enters" in out


def test_a_name_clash_does_not_certify_the_trap(tmp_path):
    out = _orbit(f"{CLASH}:build", tmp_path / "c.json")
    assert "NOT CERTIFIED" in out, out


LOGZERO = ROOT / "bench" / "region_review" / "logzero_model.py"


def test_an_undecidable_exact_sign_is_a_reason_not_a_traceback(tmp_path):
    _orbit(f"{LOGZERO}:build", tmp_path / "c.json")


BAND = ROOT / "bench" / "region_review" / "band_model.py"


@pytest.mark.xfail(strict=True, reason="the windows' entry and cascade arguments take a "
                   "guard as firing at 0 (cascades: g in [lo, 0]); the engine's sh_bag "
                   "fires a falling guard anywhere in its band (|g| <= event_tol |g'| + "
                   "guard_tol), so a point whose l is 1e-10 s behind k enters mKL with "
                   "e = -M g_l below e's band and is sent to the trap")
def test_the_band_rules_bag_is_followed(tmp_path):
    cert = tmp_path / "c.json"
    out = _orbit(f"{BAND}:build", cert)
    assert "NOT CERTIFIED" not in out, out
    check = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "region_review" / "band_check.py"), str(cert)],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert "starts of S the engine traps: 0" in check.stdout, check.stdout
