"""The engine's own rules: the shipped tableau, the configuration, bounded output."""

from __future__ import annotations

import numpy as np
import pytest

from symhop import simulate
from symhop.engine import DEFAULT, ConfigError, EngineConfig, Status
from symhop.engine.build import engine_sources, tableau_header
from symhop.examples import bouncing_ball


def test_the_shipped_tableau_is_scipys_dop853():
    assert engine_sources()["sh_tableau.h"] == tableau_header()


@pytest.mark.parametrize("field,value,match", [
    ("rtol", 0.0, "rtol must be a finite number > 0"),
    ("rtol", 1e-17, "rtol must be >= 1e-15"),
    ("fixed_step", -1.0, "fixed_step must be None or a finite number > 0"),
    ("max_samples", 1, "max_samples must be an integer >= 2"),
    ("interp_points", 17, "interp_points must be <= 16"),
])
def test_bad_settings_are_named(field, value, match):
    with pytest.raises(ConfigError, match=match):
        DEFAULT.with_(**{field: value})
    with pytest.raises(ConfigError, match="unknown engine setting 'rtoll'"):
        DEFAULT.with_(rtoll=1.0)


def test_samples_stay_bounded_on_a_long_run():
    cfg = EngineConfig(max_samples=64, max_events=10_000)
    traj = simulate(bouncing_ball(1.0), [1.0, 0.0], 500.0, config=cfg)
    assert traj.status is Status.COMPLETED and len(traj.events) > 500
    assert len(traj.t) <= 64 and traj.t[-1] == 500.0
    assert traj.stats is not None and traj.stats.sample_stride > 1
    assert np.all(np.diff(traj.t) >= 0)


def test_an_error_target_that_cannot_be_met_is_a_status_not_completed():
    # h_min far above what rtol 1e-12 needs on the ball's bounces
    cfg = DEFAULT.with_(h_min=0.5)
    traj = simulate(bouncing_ball(0.8), [1.0, 0.0], 3.0, config=cfg)
    assert traj.status is Status.STEP_SIZE
    assert "cannot be met" in traj.message


def test_the_grid_output_samples_the_dense_output_exactly():
    cfg = DEFAULT.with_(sample_dt=0.01)
    traj = simulate(bouncing_ball(0.8), [1.0, 0.0], 0.4, config=cfg)
    t = traj.t[1:-1]
    np.testing.assert_allclose(t, 0.01 * np.arange(1, t.size + 1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.x[1:-1, 0], 1.0 - 0.5 * 9.81 * t**2, rtol=0, atol=1e-12)


def test_a_two_sample_buffer_survives_thousands_of_decimations():
    """The stride doubled at every compaction and overflowed to 0 (SIGFPE in the C
    example, which keeps 2 samples); it is capped now."""
    cfg = EngineConfig(max_samples=2, max_events=100_000)
    traj = simulate(bouncing_ball(1.0), [1.0, 0.0], 2000.0, config=cfg)
    assert traj.status is Status.COMPLETED and len(traj.t) == 2 and traj.t[-1] == 2000.0


@pytest.mark.parametrize("nx, npar, modes, match", [
    (3, 2, None, r"w\(x\[2\], p\[2\]\) -> scalar .* sizes \(3, 2\)"),
    (2, 0, None, r"sizes \(2, 0\)"),
    (2, 2, ("flight",), r"unknown mode\(s\) flight; the modes are air"),
])
def test_an_observer_of_the_wrong_shape_is_named_before_code_generation(nx, npar, modes,
                                                                          match):
    import casadi as ca

    from symhop.engine import Observer

    x, p = ca.SX.sym("x", nx), ca.SX.sym("p", npar)
    bad = Observer("apex", ca.Function("w", [x, p], [x[0]]), modes=modes)
    with pytest.raises(ValueError, match=match):
        simulate(bouncing_ball(0.8), [1.0, 0.0], 1.0, observers=[bad])


def test_an_observer_with_a_vector_output_is_refused():
    import casadi as ca

    from symhop.engine import Observer

    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    bad = Observer("both", ca.Function("w", [x, p], [x]))
    with pytest.raises(ValueError, match=r"outputs \(2,\)"):
        simulate(bouncing_ball(0.8), [1.0, 0.0], 1.0, observers=[bad])
