"""The model protocol and the zoo: each model against its closed form or the literature
(the compass gait: tests/test_models_compass.py)."""

import json
import pickle

import numpy as np
import pytest
from cli_run import run
from scipy.integrate import solve_ivp

from certify.orbit.model import analyse_model, return_map
from symhop.models import REGISTRY, ModelError, load_model


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_every_zoo_model_loads_checks_and_pickles(name):
    spec = load_model(name)
    assert spec.system.param_names == tuple(p.name for p in spec.parameters)
    x0 = spec.initial_state()
    assert x0.shape == (spec.system.nx,)
    spec.check_picklable()
    again = pickle.loads(pickle.dumps(spec))
    assert again.system.name == spec.system.name
    np.testing.assert_array_equal(again.system.params, spec.system.params)


def test_van_der_pol_multiplier_is_liouvilles_exp_of_the_divergence():
    """For a planar flow the nontrivial multiplier is exp of the integral of div f over a
    period; here the integral is computed by an independent scipy run."""
    spec = load_model("van_der_pol")
    res = analyse_model(spec, check_fd=False, check_step=False, certify=False)
    fp = res.full
    assert fp.converged and fp.stability == "asymptotically stable"
    mu = spec.param("mu")

    def rhs(t, s):
        x, y, _ = s
        return [y, mu * (1 - x * x) * y - x, mu * (1 - x * x)]

    sol = solve_ivp(rhs, (0.0, fp.period), [*fp.x, 0.0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sol.y[:2, -1], fp.x, atol=1e-8)  # the orbit closes
    assert abs(fp.multipliers[0]) == pytest.approx(np.exp(sol.y[2, -1]), rel=1e-7)
    assert abs(fp.multipliers[0]) == pytest.approx(8.597e-4, rel=1e-3)
    assert fp.period == pytest.approx(6.6632868593, rel=1e-9)


def test_restricted_vertical_hopper_exports_its_energy(tmp_path):
    """`restrict` composes each mode's energy with the embedding (it used to copy the
    6-state function into the 2-state mode, so the C export failed in mode0_E)."""
    from certify.orbit.subsystem import restrict
    from symhop.codegen import build_functions

    system = load_model("hopper").system
    keep = [m.name for m in system.modes if len(m.contact) in (0, 4)]
    vertical = restrict(system, ("z", "zdot"), modes=keep)
    fs = build_functions(vertical, "vertical")
    assert sum(b.kind == "energy" for b in fs.blocks) == len(vertical.modes)
    full = system.modes[system.mode_index("flight")].energy
    sub = vertical.modes[vertical.mode_index("flight")].energy
    assert full is not None and sub is not None
    x = np.array([1.2, 0.0, 0.0, -3.0, 0.0, 0.0])
    assert float(sub([1.2, -3.0], system.params)) == pytest.approx(float(full(x, system.params)))


@pytest.mark.parametrize("ref,match", [
    ("no_such_model", "unknown model 'no_such_model'"),
    ("missing/file.py:build", "model file 'missing/file.py' does not exist"),
    ("symhop.models.van_der_pol:nothing", "has no callable 'nothing'"),
    ("symhop.no_module:build", "cannot import module 'symhop.no_module'"),
])
def test_bad_model_references_name_the_problem(ref, match):
    with pytest.raises(ModelError, match=match):
        load_model(ref)


def test_options_and_parameters_are_checked_by_name():
    with pytest.raises(ModelError, match="takes no option 'kinematics'"):
        load_model("van_der_pol", {"kinematics": "exact"})
    with pytest.raises(ModelError, match="unknown parameter 'nu' of model 'van_der_pol'"):
        load_model("van_der_pol", overrides={"nu": 1.0})
    with pytest.raises(ModelError, match=r"'mu' = -1.0 is outside its accepted range \(0, 100\]"):
        load_model("van_der_pol", overrides={"mu": -1.0})
    assert load_model("van_der_pol", overrides={"mu": 2.0}).param("mu") == 2.0


def test_orbit_cli_on_van_der_pol(capsys):
    code, out, _ = run(capsys, "orbit", "--model", "van_der_pol", "--no-fd", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["model"] == "van_der_pol" and data["full"]["chart"] == ["y"]
    assert data["full"]["multiplier_moduli"][0] == pytest.approx(8.597e-4, rel=1e-3)


def test_return_map_of_the_hopper_spec_is_its_apex_map():
    from certify.orbit.hopper import apex_map

    spec = load_model("hopper", {"controller": "symhop"})
    a, b = return_map(spec), apex_map(spec.the_hopper)
    x = spec.initial_state({"height": 3.0, "theta0": 0.1})
    np.testing.assert_array_equal(a(a.coords(x)), b(b.coords(x)))


# -- the zoo against closed forms and the literature ----------------------------------------

def test_bouncing_ball_apex_map_is_e_squared_h():
    spec = load_model("bouncing_ball", overrides={"e": 0.7})
    rmap = return_map(spec)
    point = rmap.evaluate(rmap.coords(np.array([2.0, 0.0])))
    assert point.y1[0] == pytest.approx(0.49 * 2.0, rel=1e-12)
    assert point.jacobian[0, 0] == pytest.approx(0.49, rel=1e-9)


def test_rimless_wheel_orbit_cli_matches_the_closed_form(capsys):
    """`symhop orbit --model rimless_wheel --json`: the cycle's post-impact speed is
    cot(2 alpha) sqrt(4 (g/l) sin alpha sin gamma), its mid-stance speed follows by energy,
    and the multiplier is cos(2 alpha)^2 (module docstring of the model)."""
    from symhop.models.rimless_wheel import closed_form

    code, out, _ = run(capsys, "orbit", "--model", "rimless_wheel", "--param", "gamma=0.1",
                       "--no-fd", "--json")
    assert code == 0
    data = json.loads(out)
    spec = load_model("rimless_wheel", overrides={"gamma": 0.1})
    exact = closed_form(*(spec.param(n) for n in ("alpha", "gamma", "g", "l")))
    full = data["full"]
    assert full["converged"] and full["stability"] == "asymptotically stable"
    assert full["state"]["thetadot"] == pytest.approx(exact["midstance_speed"], abs=1e-10)
    assert full["multipliers"][0][0] == pytest.approx(exact["multiplier"], abs=1e-10)
    impacts = [e for e in data["cycle_events"] if e["guards"] == ["impact"]]
    assert len(impacts) == 1
    after = impacts[0]["state_after"]
    assert after["thetadot"] == pytest.approx(exact["post_impact_speed"], abs=1e-10)
    assert after["theta"] == pytest.approx(spec.param("gamma") - spec.param("alpha"), abs=1e-12)


def test_rimless_wheel_simulation_settles_on_the_closed_form_speed(capsys):
    from symhop.models.rimless_wheel import closed_form

    code, out, _ = run(capsys, "simulate", "--model", "rimless_wheel", "--init", "thetadot=0.9",
                       "--t-end", "45", "--json")
    assert code == 0
    data = json.loads(out)
    spec = load_model("rimless_wheel")
    exact = closed_form(*(spec.param(n) for n in ("alpha", "gamma", "g", "l")))
    # the speed error shrinks by cos(2 alpha)^2 = 1/2 per impact: 40+ impacts reach 1e-12
    assert data["n_events"] > 40 and data["last_event"]["guards"] == ["impact"]
    speed = data["last_event"]["state_after"]["thetadot"]
    assert speed == pytest.approx(exact["post_impact_speed"], abs=1e-10)


def _no_nan(constant):
    raise AssertionError(f"not JSON: {constant}")


def test_bouncing_ball_orbit_collapses_to_rest_not_a_user_error(capsys):
    # e < 1: the only fixed point of the apex map is the rest state h = 0, where the map
    # is undefined (Zeno); Newton's step lands a rounding error below the floor, which is
    # Newton's doing, not the user's: exit 1 (no cycle) with the reason, never exit 2
    code, out, err = run(capsys, "orbit", "--model", "bouncing_ball", "--no-fd")
    assert code == 1 and err == ""
    assert "no fixed point found" in out and "zeno" in out
    code, out, _ = run(capsys, "orbit", "--model", "bouncing_ball", "--json")
    data = json.loads(out, parse_constant=_no_nan)
    assert code == 1 and data["full"]["converged"] is False
    assert data["unmeasured"]["fd_relative_error"] == "no fixed point"
    # a sweep's JSON is strict too: the hopper's apex height of another model is null
    code, out, _ = run(capsys, "sweep", "param", "--model", "bouncing_ball", "--name", "e",
                       "--values", "1", "--json", "--workers", "1", "--no-progress")
    data = json.loads(out, parse_constant=_no_nan)
    assert code == 0 and data["results"][0]["apex"] is None
    assert data["results"][0]["stability"] == "neutral" and "results[0].apex" in data["unmeasured"]


def test_slip_conserves_energy_and_runs_a_symmetric_gait():
    spec = load_model("slip")
    res = analyse_model(spec, check_fd=False, check_step=False, certify=False)
    fp = res.full
    assert fp.converged
    moduli = sorted(abs(z) for z in fp.multipliers)
    # energy conservation: a family of gaits, the multiplier 1; the law regulates the rest
    assert moduli[-1] == pytest.approx(1.0, abs=1e-8) and moduli[-2] < 1.0
    assert fp.x[spec.system.state_names.index("yd")] == pytest.approx(0.0, abs=1e-10)
    from certify.orbit.model import cycle_events

    events = {e["guards"][0]: e["state_after"] for e in cycle_events(spec, fp)}
    td, lo = events["touchdown"], events["liftoff"]
    assert lo["s"] == pytest.approx(-td["s"], abs=1e-9)  # lift-off angle = -touchdown angle
    assert lo["yd"] == pytest.approx(-td["yd"], abs=1e-9) and lo["y"] == pytest.approx(td["y"])
    from symhop.models.analysis import energy_drift
    from symhop.simulate import simulate

    traj = simulate(spec.system, spec.initial_state(), 3.0, step=spec.step)
    drift = energy_drift(spec, traj)
    assert drift is not None and drift < 1e-11
