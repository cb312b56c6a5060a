"""The paper's experiments: measurements against analytic cases, the literal law's
failure at the first touchdown, and the targets of the symhop controller (pinned)."""

import math

import pytest

from symhop.experiments import (
    ANGLE_TOL,
    APEX_TOL,
    RATE_TOL,
    TESTS,
    continue_past_touchdown,
    experiment_named,
    first_touchdown,
    measure,
    run_test,
)
from symhop.hopper import HopperParams

P = HopperParams()


def test_uncontrolled_level_drop_measures_analytic_values():
    """No control, level drop from 3.5 m: energy is conserved, so every apex is 3.5 m,
    the angles stay 0, no stroke, and the largest compression is the root of
    2 k c^2 - M g c - M g (3.5 - z0) = 0 (four springs take the fall)."""
    run = run_test("test1", "none")
    m = run.measures
    assert m.status == "completed" and m.n_hops == 3
    assert m.apex_heights == pytest.approx([3.5] * 3, abs=1e-9)
    assert m.apex_from == (0.0, 0) and m.attitude_from == (0.0, 0)
    assert m.max_stroke == 0.0
    mg = P.M * P.g
    c = (mg + math.sqrt(mg**2 + 8 * P.k * mg * (3.5 - P.z0))) / (4 * P.k)
    assert m.max_compression == pytest.approx(c, rel=1e-4)


def test_literal_law_retracts_at_touchdown_by_half_gamma2_zdot():
    """psi = sign, level drop: at touchdown the spring terms are 0 and eq 12 gives each
    leg u = -Gamma2 psi zdot / 2 with |psi| = 1: the compression is -+Gamma2 |zdot|/2,
    the run stops as Zeno, and restarting 1 us later does not help."""
    run = run_test("test1", "paper", "sign")
    assert run.measures.status == "zeno"
    td = first_touchdown(run)
    zdot = -math.sqrt(2 * P.g * (3.5 - P.z0))
    assert td["time"] == pytest.approx(math.sqrt(2 * (3.5 - P.z0) / P.g), abs=1e-9)
    for leg in ("l1", "l2", "r1", "r2"):
        assert abs(td[f"c_{leg}"]) == pytest.approx(0.5 * P.Gamma2 * abs(zdot), rel=1e-6)
        assert td[f"c_{leg}"] < 0
    assert continue_past_touchdown(run).measures.status == "zeno"


@pytest.mark.parametrize("kinematics", ["small", "exact"])
def test_symhop_meets_every_target_on_test3_within_5s(kinematics):
    """The hardest test, (theta0, phi0) = (1, 0.5) rad, default 5 s: apexes within 1%,
    attitude within 0.01 rad and 0.01 rad/s from the 3rd hop on, stroke < u_max,
    compression < c_max."""
    m = run_test("test3", "symhop", kinematics=kinematics).measures
    assert m.targets_met, m
    assert max(abs(a - P.z_m) for a in m.apex_heights) <= APEX_TOL * P.z_m
    angle, rate = m.final_attitude
    assert angle < ANGLE_TOL and rate < RATE_TOL
    assert m.converged[1] <= 3 and m.converged[0] < 4.2
    assert m.max_stroke < P.u_max and m.max_compression < P.c_max


def test_symhop_meets_every_target_on_test2_by_the_second_hop():
    m = run_test("test2", "symhop").measures
    assert m.targets_met
    assert m.converged[1] <= 2
    assert m.apex_heights[-1] == pytest.approx(P.z_m, rel=1e-4)


def test_the_three_tests_are_the_papers():
    assert [(t.theta0, t.phi0) for t in TESTS] == [(0, 0), (0.5, 0), (1, 0.5)]
    with pytest.raises(ValueError, match="test must be one of"):
        experiment_named("test4")


def test_validation_names_the_argument():
    run = run_test("test1", "none", t_end=0.1)
    with pytest.raises(ValueError, match="apex_tol"):
        measure(run.hopper, run.traj, apex_tol=0.0)
    with pytest.raises(ValueError, match="t_end"):
        run_test("test1", "none", t_end=-1.0)
    with pytest.raises(ValueError, match="dt"):
        continue_past_touchdown(run, dt=0.0)
