"""Orbital stability: return maps, saltation, multipliers, certificates, basins, sweeps."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from certify.orbit import (
    ReturnMap,
    ReturnMapError,
    SubspaceError,
    classify,
    find_fixed_point,
    restrict,
    state_section,
)
from symhop.examples import bouncing_ball, switched_linear
from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.verdict import Verdict


def van_der_pol(mu: float = 1.0) -> HybridSystem:
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 1)
    f = ca.Function("vdp", [x, u, p], [ca.vertcat(x[1], p[0] * (1 - x[0] ** 2) * x[1] - x[0])])
    return HybridSystem("vdp", ("x1", "x2"), (), ("mu",), (Mode("m", f),), (), np.array([mu]))


def flight_modes(system):
    return [m.name for m in system.modes if not m.contact]



@pytest.mark.parametrize("e", [0.8, 0.5])
def test_bouncing_ball_apex_map_has_derivative_e_squared(e):
    ball = bouncing_ball(e)
    rmap = ReturnMap(ball, state_section(ball, "v"))
    y = rmap.coords(np.array([1.0, 0.0]))
    point = rmap.evaluate(y)
    assert point.y1[0] == pytest.approx(e**2, abs=1e-12)
    assert point.jacobian[0, 0] == pytest.approx(e**2, abs=1e-12)
    t_fall = np.sqrt(2 / 9.81)
    assert point.passage.time == pytest.approx(t_fall * (1 + e), abs=1e-12)
    np.testing.assert_allclose(rmap.jacobian_fd(y), point.jacobian, atol=1e-8)


def _vdp_reference(mu: float = 1.0):
    """Period and nontrivial multiplier by scipy alone: shooting on x1 = 0 (rising)
    and Liouville, ``lambda = exp(int_0^T div f dt)`` with ``div f = mu (1 - x1^2)``."""
    def rhs(_t, z):
        return [z[1], mu * (1 - z[0] ** 2) * z[1] - z[0], mu * (1 - z[0] ** 2)]

    def cross(_t, z):
        return z[0]
    cross.direction, cross.terminal = 1, True  # type: ignore[attr-defined]

    def shoot(v):
        first = solve_ivp(rhs, (0, 1.0), [0.0, v, 0.0], method="DOP853", rtol=1e-13, atol=1e-14)
        sol = solve_ivp(rhs, (1.0, 20.0), first.y[:, -1], method="DOP853", rtol=1e-13,
                        atol=1e-14, events=cross)
        return sol.t_events[0][0], sol.y_events[0][0]

    v = brentq(lambda v: shoot(v)[1][1] - v, 1.5, 3.0, xtol=1e-14)
    t, z = shoot(v)
    return v, t, np.exp(z[2])


def test_van_der_pol_period_and_multiplier_match_independent_integration():
    v_ref, t_ref, lam_ref = _vdp_reference()
    assert t_ref == pytest.approx(6.663286859323130, abs=1e-9)
    system = van_der_pol()
    rmap = ReturnMap(system, state_section(system, "x1", direction="rising"), step=1e-3)
    fp = find_fixed_point(rmap, np.array([0.0, 2.0]))
    assert fp.converged and fp.verdict == Verdict.HOLDS
    assert fp.period == pytest.approx(t_ref, abs=1e-9)
    assert fp.x[1] == pytest.approx(v_ref, abs=1e-9)
    assert fp.multipliers[0].real == pytest.approx(lam_ref, rel=1e-8)
    assert abs(fp.trivial - 1) < 1e-9 and fp.flow_invariance < 1e-9


def test_switched_linear_saltation_matches_finite_differences():
    """Different flows on the two sides of x1 = 0: the saltation is not the identity."""
    a1 = np.array([[-0.1, 1.0], [-1.0, -0.1]])
    a2 = np.array([[0.3, 2.0], [-0.5, 0.3]])
    system = switched_linear(a1, a2, np.array([1.0, 0.0]))
    rmap = ReturnMap(system, state_section(system, "x2", direction="falling", modes=["A1"]))
    y = rmap.coords(np.array([1.0, 0.0]))
    point = rmap.evaluate(y)
    assert point.passage.modes == ["A1", "A2", "A1"]
    salt = point.passage.events[0].saltations[0]
    assert not np.allclose(salt, np.eye(2))
    np.testing.assert_allclose(rmap.jacobian_fd(y), point.jacobian, rtol=1e-7, atol=1e-9)


def test_tilted_hopper_map_jacobian_matches_finite_differences(free_hopper):
    s = free_hopper.system
    rmap = ReturnMap(s, state_section(s, "zdot", modes=flight_modes(s)))
    y = rmap.coords(np.array([2.0, 0.05, 0.02, 0.0, 0.1, -0.2]))
    point = rmap.evaluate(y)
    assert len(point.passage.events) > 2 and point.passage.differentiable
    scale = max(1.0, float(np.abs(point.jacobian).max()))
    np.testing.assert_allclose(rmap.jacobian_fd(y), point.jacobian, rtol=0, atol=1e-7 * scale)


def test_uncontrolled_vertical_subsystem_multiplier_is_one(free_hopper):
    keep = [m.name for m in free_hopper.system.modes if len(m.contact) in (0, 4)]
    vertical = restrict(free_hopper.system, ("z", "zdot"), modes=keep)
    rmap = ReturnMap(vertical, state_section(vertical, "zdot", modes=flight_modes(vertical)))
    fp = find_fixed_point(rmap, np.array([3.5, 0.0]))
    assert fp.converged and fp.modes == ["flight", "l1+l2+r1+r2", "flight"]
    assert fp.multipliers.size == 1
    assert abs(fp.multipliers[0] - 1) < 1e-10
    assert fp.verdict == Verdict.UNDECIDED


def test_uncontrolled_full_model_pitch_and_roll_multipliers_are_far_outside(free_hopper):
    s = free_hopper.system
    rmap = ReturnMap(s, state_section(s, "zdot", modes=flight_modes(s)))
    fp = find_fixed_point(rmap, free_hopper.initial_state(3.5))
    assert fp.converged and fp.differentiable and fp.verdict == Verdict.FAILS
    moduli = np.abs(fp.multipliers)
    assert moduli[0] > 10 and moduli[1] > 10  # pitch and roll, one per axis
    assert np.sum(np.abs(moduli - 1) < 1e-9) == 1  # the vertical multiplier
    # flows of a Hamiltonian system: each axis' pair of multipliers has product 1
    assert np.prod(moduli) == pytest.approx(1.0, rel=1e-8)
    assert fp.flow_invariance < 1e-9


def test_restrict_refuses_a_subspace_that_is_not_invariant(free_hopper):
    with pytest.raises(SubspaceError, match="is not invariant"):
        restrict(free_hopper.system, ("z", "zdot"))
    with pytest.raises(SubspaceError, match="unknown state 'q'"):
        restrict(free_hopper.system, ("q",))


def test_return_map_validation_names_the_parameter():
    ball = bouncing_ball()
    with pytest.raises(ValueError, match="direction must be 'falling' or 'rising'"):
        state_section(ball, "v", direction="up")
    with pytest.raises(ValueError, match="state must be one of h, v"):
        state_section(ball, "w")
    with pytest.raises(ValueError, match="step must be a finite number > 0"):
        ReturnMap(ball, state_section(ball, "v"), step=-1)
    rmap = ReturnMap(ball, state_section(ball, "v", modes=["air"]), t_max=0.1)
    with pytest.raises(ReturnMapError, match="no crossing of the section"):
        rmap.evaluate(rmap.coords(np.array([1.0, 0.0])))


def test_classify_verdicts():
    assert classify(0.5, 1e-6) == Verdict.HOLDS
    assert classify(1.0 + 1e-9, 1e-6) == Verdict.UNDECIDED
    assert classify(3.0, 1e-6) == Verdict.FAILS


# -- certificates ---------------------------------------------------------------------

from fractions import Fraction  # noqa: E402

from certify.orbit.lyap import (  # noqa: E402
    exact_ldl_pivots,
    is_positive_definite,
    lyapunov_certificate,
)


def test_exact_ldl_decides_positive_definiteness():
    F = Fraction
    assert is_positive_definite([[F(2), F(1)], [F(1), F(2)]])
    assert not is_positive_definite([[F(1), F(2)], [F(2), F(1)]])  # eigenvalues 3, -1
    assert not is_positive_definite([[F(1), F(1)], [F(1), F(1)]])  # singular
    assert exact_ldl_pivots([[F(4), F(2)], [F(2), F(3)]]) == [F(4), F(2)]


def test_lyapunov_certificate_holds_for_a_contraction_and_fails_otherwise():
    a = np.array([[0.5, 2.0], [0.0, 0.3]])
    cert = lyapunov_certificate(a)
    assert cert.passed and cert.solver_status == "lyapunov equation (no solver)"
    assert 0 < cert.contraction < 1 and cert.robust_to > 0
    unstable = lyapunov_certificate(np.diag([1.01, 0.2]))
    assert not unstable.passed and "infeasible" in unstable.message
    # the SDP path (two pieces: one common P) certifies the same contraction
    both = lyapunov_certificate([a, a])
    assert both.passed and both.pieces == 2 and both.solver_status == "optimal"
    # each piece stable, but no common quadratic Lyapunov function (A A^T has radius > 1)
    assert not lyapunov_certificate([a, a.T]).passed


def test_lyapunov_certificate_validation():
    with pytest.raises(ValueError, match="jacobians must be finite 2x2"):
        lyapunov_certificate([np.eye(2), np.eye(3)])
    with pytest.raises(ValueError, match="denominator must be >= 1"):
        lyapunov_certificate(np.eye(2) * 0.5, denominator=0)
    # a complex Jacobian is another matrix once its imaginary part is dropped
    with pytest.raises(ValueError, match="must be real matrices, got a complex one"):
        lyapunov_certificate(np.array([[0.5, 0.1j], [0.0, 0.5]]))


# -- the hopper gait, basins and sweeps -------------------------------------------------

from certify.orbit.basin import basin_map  # noqa: E402
from certify.orbit.model import analyse_model, param_sweep, return_map  # noqa: E402
from certify.orbit.sweep import run_tasks  # noqa: E402
from symhop.models import load_model  # noqa: E402
from symhop.simulate import simulate  # noqa: E402

OURS = "symhop"


def test_gait_analysis_of_our_controller_reports_the_truth():
    spec = load_model("hopper", {"controller": OURS})
    hopper = spec.the_hopper
    gait = analyse_model(spec, check_step=False)
    fp = gait.full
    assert fp.converged and fp.modes[0] == "flight"
    assert fp.x[0] == pytest.approx(3.5, abs=1e-2)
    # central differences at eps = 1e-6 |y| see the map's own noise: its rms over nearby
    # starts is ~8e-13 in z (adaptive steps at rtol 1e-12), so ~2e-7 is the expected gap
    assert gait.fd_error < 1e-6
    assert fp.verdict == Verdict.HOLDS and np.all(np.abs(fp.multipliers) < 1)
    assert gait.certificate is not None and gait.certificate.passed
    # independently of the return map: a tilted start near the cycle, simulated plainly
    # for two periods, ends much closer to the nominal cycle than it started
    x0 = np.asarray(fp.x, dtype=float)
    tilted = x0.copy()
    tilted[1] += 1e-4
    t_end = 2 * fp.period
    a = simulate(hopper.system, x0, t_end).final_state
    b = simulate(hopper.system, tilted, t_end).final_state
    assert np.max(np.abs(b - a)) < 1e-5


def make_controller_named(name):
    from symhop.hopper import make_controller

    return make_controller(name)


def test_run_tasks_keeps_the_order_locally():
    import operator

    assert run_tasks(operator.neg, list(range(7)), workers=2, progress=False) == [
        -v for v in range(7)]
    with pytest.raises(ValueError, match="workers must be >= 1"):
        run_tasks(operator.neg, [1], workers=0)


def test_basin_3x3_same_results_locally_and_on_dask(free_hopper):
    from distributed import LocalCluster

    s = free_hopper.system
    rmap = ReturnMap(s, state_section(s, "zdot", modes=flight_modes(s)))
    target = find_fixed_point(rmap, free_hopper.initial_state(3.5)).x
    kw = dict(n=3, extent=0.2, t_end=2.0, progress=False)
    spec = load_model("hopper")
    local = basin_map(spec, target, workers=2, **kw)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster:
        remote = basin_map(spec, target, scheduler=cluster.scheduler_address, **kw)
    assert local.outcome.tolist() == remote.outcome.tolist()
    np.testing.assert_array_equal(local.distance, remote.distance)
    # the level drop stays on the (neutral) vertical cycle; tilted drops do not converge
    assert local.outcome[1, 1] == "converged"
    assert (local.outcome == "converged").sum() == 1


def test_param_sweep_validation():
    spec = load_model("hopper")
    with pytest.raises(ValueError, match="parameter must be one of"):
        param_sweep(spec, "mass", [1.0])
    with pytest.raises(ValueError, match="values must be a non-empty list"):
        param_sweep(spec, "k", [])


def test_our_controller_tilted_map_has_nontrivial_saltations_matching_fd():
    """Sequential touchdowns and lift-offs with force steps at the events."""
    rmap = return_map(load_model("hopper", {"controller": OURS}))
    y = rmap.coords(np.array([3.0, 0.1, -0.05, 0.0, 0.3, 0.2]))
    point = rmap.evaluate(y)
    assert len(point.passage.events) >= 4 and point.passage.differentiable
    scale = max(1.0, float(np.abs(point.jacobian).max()))
    np.testing.assert_allclose(rmap.jacobian_fd(y), point.jacobian, rtol=0, atol=1e-7 * scale)


def _corner(a=0.5, b=-0.3, c=0.7):
    """Two guards meeting at (1, 0): the order of the simultaneous pair matters."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 0)

    def flow(name, vy):
        return ca.Function(name, [x, u, p], [ca.vertcat(1.0 + 0.0 * x[0], vy + 0.2 * x[1])])
    g1 = ca.Function("g1", [x, p], [1 - x[0]])
    g2 = ca.Function("g2", [x, p], [1 - x[0] - x[1]])
    modes = (Mode("A", flow("fA", 0.0)), Mode("B", flow("fB", a)), Mode("C", flow("fC", b)),
             Mode("D", flow("fD", a + b + c)))
    guards = (Guard("A1", "A", "B", g1, "e1"), Guard("A2", "A", "C", g2, "e2"),
              Guard("B2", "B", "D", g2, "e2"), Guard("C1", "C", "D", g1, "e1"))
    return HybridSystem("corner", ("x", "y"), (), (), modes, guards)


def test_simultaneous_events_with_order_dependent_saltation_give_the_one_sided_pieces():
    from certify.orbit import Section

    system = _corner()
    xs, ps = ca.SX.sym("x", 2), ca.SX.sym("p", 0)
    section = Section(ca.Function("s", [xs, ps], [2 - xs[0]]), modes=("D",))
    rmap = ReturnMap(system, section, eliminate="x", step=1e-2)
    nominal = rmap.passage(np.array([0.0, 0.0]), mode="A")
    assert not nominal.differentiable and "2 distinct saltation products" in nominal.reasons[0]
    pieces = sorted(p[1, 1] for p in nominal.pieces())
    eps = 1e-7
    sides = sorted((rmap.passage(np.array([0.0, s * eps]), mode="A", jacobian=False).x1[1]
                    - nominal.x1[1]) / (s * eps) for s in (1, -1))
    np.testing.assert_allclose(sides, pieces, rtol=1e-6)


def test_sampled_sublevel_estimate_for_our_gait():
    from certify.orbit.roa import sublevel_estimate
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": OURS})
    gait = analyse_model(spec, check_fd=False, check_step=False)
    assert gait.certificate is not None and gait.certificate.passed
    est = sublevel_estimate(spec, gait.full.y, gait.certificate.P, radii=(1e-3, 1e-2),
                            directions=2, workers=1, progress=False)
    # near the cycle the nonlinear map contracts V like its linearisation does
    assert est.radius == pytest.approx(1e-2)
    assert np.all(est.worst_ratio < gait.certificate.contraction + 1e-3)
    with pytest.raises(ValueError, match="radii must be positive and increasing"):
        sublevel_estimate(spec, gait.full.y, gait.certificate.P, radii=(0.1, 0.01))


def test_sublevel_samples_the_model_it_analysed():
    """`orbit --kinematics exact --roa` used to sample the small-angle map (RoaTask had no
    kinematics): the task now carries the spec, so a worker evaluates the exact map."""
    from certify.orbit.model import return_map
    from certify.orbit.roa import RoaTask, roa_cell
    from symhop.models import load_model

    exact = load_model("hopper", {"controller": OURS, "kinematics": "exact"})
    small = load_model("hopper", {"controller": OURS})
    y = np.array([3.5, 0.3, 0.2, 0.0, 0.0])  # a tilted apex, where the kinematics differ
    sampled = np.asarray(roa_cell(RoaTask(exact, tuple(y))))
    maps = {}
    for name, spec in (("exact", exact), ("small", small)):
        rmap = return_map(spec)
        rmap.coords(np.asarray(spec.section.guess))
        maps[name] = rmap(y)
    np.testing.assert_array_equal(sampled, maps["exact"])
    assert np.max(np.abs(maps["exact"] - maps["small"])) > 1e-6  # the maps: ~1e-12 accurate


def test_chunks_cover_every_task_once_in_order():
    from certify.orbit.sweep import chunks

    for n_tasks, workers in ((0, 2), (1, 2), (7, 2), (10_000, 2), (100, 64)):
        parts = chunks(n_tasks, workers)
        assert [i for part in parts for i in part] == list(range(n_tasks))
        assert all(1 <= len(part) <= 64 for part in parts)
    assert len(chunks(10_000, 2)) >= 32  # enough chunks to balance two workers


def test_the_basin_runs_on_any_model_with_a_start_family():
    """The same basin code as the hopper's, on Van der Pol with starts over (x, y): every
    start but the unstable equilibrium at the origin reaches the limit cycle."""
    from dataclasses import replace

    from certify.orbit.model import analyse_model
    from symhop.models import StartFamily

    spec = load_model("van_der_pol")
    spec = replace(spec, starts=(StartFamily("plane", ("x", "y"), 2.0),), source=None)
    cycle = analyse_model(spec, check_fd=False, check_step=False, certify=False).full
    basin = basin_map(spec, cycle.x, n=3, t_end=40.0, workers=1, progress=False)
    assert basin.axes == ("x", "y") and basin.model == "van_der_pol"
    expected = np.full((3, 3), "converged", dtype=object)
    expected[1, 1] = "not_converged"  # the origin: no section crossing at all
    assert basin.outcome.tolist() == expected.tolist()
