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
    from certify.orbit import ReturnMap, state_section

    spec = load_model("hopper", {"controller": "symhop"})
    system = spec.system
    flight = [m.name for m in system.modes if not m.contact]
    a = return_map(spec)
    b = ReturnMap(system, state_section(system, "zdot", modes=flight), eliminate="zdot")
    x = spec.initial_state({"height": 3.0, "theta0": 0.1})
    np.testing.assert_array_equal(a(a.coords(x)), b(b.coords(x)))
    assert spec.section is not None and spec.section.title == "apex"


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
    # a sweep's JSON is strict too; e = 1 is a continuum of cycles (neutral)
    code, out, _ = run(capsys, "sweep", "param", "--model", "bouncing_ball", "--name", "e",
                       "--values", "1", "--json", "--workers", "1", "--no-progress")
    data = json.loads(out, parse_constant=_no_nan)
    assert code == 0 and data["results"][0]["converged"]
    assert data["results"][0]["stability"] == "neutral"


def test_a_zeno_accumulation_is_no_cycle_in_the_sweep_as_in_orbit(capsys):
    """e < 1: the apexes shrink by e^2 per bounce, so Newton near rest meets any absolute
    tolerance; the residual stays e^2-1 of the orbit's size: a collapse, never a cycle."""
    code, out, _ = run(capsys, "sweep", "param", "--model", "bouncing_ball", "--name", "e",
                       "--values", "0.5,0.8,0.95", "--json", "--workers", "1", "--no-progress")
    data = json.loads(out, parse_constant=_no_nan)
    assert code == 0 and data["converged"] == 0
    assert [r["converged"] for r in data["results"]] == [False] * 3
    # the collapse test itself, at a tolerance Newton meets near rest
    from certify.orbit import find_fixed_point

    spec = load_model("bouncing_ball", overrides={"e": 0.95})
    fp = find_fixed_point(return_map(spec), np.array([1.0, 0.0]), tol=1e-10)
    assert not fp.converged and "collapses toward a point" in fp.message


@pytest.mark.parametrize("model,params", [
    ("rimless_wheel", {"gamma": 0.1}),
    ("van_der_pol", {"mu": 2.0}),
    ("hopper", {"K_E": 0.004}),
])
def test_sweep_and_orbit_give_the_same_fixed_point_and_verdict(model, params):
    """One path: a sweep's cell is the orbit analysis without the FD check and the
    certificate; same Newton, same resolution, same verdict."""
    from certify.orbit.model import OrbitTask, analyse_model, orbit_cell

    options = {"controller": "symhop"} if model == "hopper" else {}
    spec = load_model(model, options, params)
    gait = analyse_model(spec, check_fd=False, certify=False, subsystems=False)
    (name, value), = params.items()
    cell = orbit_cell(OrbitTask(spec.with_params({name: value}),
                                tuple(spec.seed()), spec.step))
    assert gait.full.converged and cell.converged
    assert cell.verdict == gait.full.verdict
    np.testing.assert_array_equal([v for _, v in cell.state], gait.full.x)
    assert cell.spectral_radius == gait.full.spectral_radius
    assert cell.resolution == gait.full.resolution


@pytest.mark.parametrize("mu,exact", [(3.0, 6.99e-16), (10.0, 3.7e-136)])
def test_van_der_pol_multiplier_far_below_the_maps_resolution_is_liouvilles(capsys, mu,
                                                                            exact):
    """A of the map resolves ~1e-12 only; the planar cycle's multiplier is
    exp(int div f dt), integrated with the orbit (reference: 30-digit mpmath)."""
    code, out, _ = run(capsys, "orbit", "--model", "van_der_pol", "--param", f"mu={mu}",
                       "--no-fd", "--json")
    full = json.loads(out)["full"]
    assert code == 0 and full["multiplier_source"].startswith("exp of the integral")
    assert full["multiplier_moduli"][0] == pytest.approx(exact, rel=5e-3)
    assert full["multiplier_resolution"] < 1e-3 * exact


def test_a_multiplier_below_the_runs_error_bound_is_reported_as_a_bound(capsys):
    code, out, _ = run(capsys, "orbit", "--controller", "symhop", "--json")
    assert code == 0
    full = json.loads(out)["full"]
    bound = full["multiplier_resolution"]
    assert 0 < bound < 1e-9
    for m, below in zip(full["multiplier_moduli"], full["multiplier_below"]):
        assert (m is None) == (below is not None)
        assert m is None or m > bound
        assert below is None or below == bound
    assert None in full["multiplier_moduli"]  # the 5th multiplier, ~1e-13, is a bound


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


def _rimless_impact_time_error(step):
    """max_k |t_k - k T| over 1000 strides of the steady rolling gait, started at its
    post-impact state: T = int dtheta / thetadot over a stride (energy), by quad."""
    from scipy.integrate import quad

    from symhop.models.rimless_wheel import closed_form
    from symhop.simulate import simulate

    spec = load_model("rimless_wheel")
    alpha, gamma, g, l = (spec.param(n) for n in ("alpha", "gamma", "g", "l"))  # noqa: E741
    w = closed_form(alpha, gamma, g, l)["post_impact_speed"]
    th0 = gamma - alpha
    period, _ = quad(lambda th: 1 / np.sqrt(w * w + 2 * g / l * (np.cos(th0) - np.cos(th))),
                     th0, gamma + alpha, epsabs=0.0, epsrel=1e-13, limit=200)
    n = 1000
    traj = simulate(spec.system, [th0, w], (n + 0.5) * period, step=step)
    times = np.array([e.time for e in traj.events if e.guards == ("impact",)])
    assert times.size == n
    return float(np.max(np.abs(times - period * np.arange(1, n + 1))))


def test_the_adaptive_default_times_1000_rimless_wheel_impacts_at_least_as_well_as_a_fixed_step():
    """The zoo runs adaptive by default (the model's spec has no step); the old fixed
    step 5e-4 s is no more accurate on the impact times (closed form: the stride time)."""
    assert load_model("rimless_wheel").step is None
    adaptive, fixed = _rimless_impact_time_error(None), _rimless_impact_time_error(5e-4)
    print(f"1000 rimless-wheel impacts: max |t_k - k T| adaptive {adaptive:.2e} s, "
          f"fixed 5e-4 s {fixed:.2e} s")
    assert adaptive <= fixed and adaptive < 1e-9


def test_simulate_uses_the_tolerance_and_refuses_it_with_a_fixed_step(capsys):
    finals = []
    for rtol in ("1e-3", "1e-12"):
        code, out, _ = run(capsys, "simulate", "--model", "compass_gait", "--rtol", rtol,
                           "--json")
        assert code == 0 and json.loads(out)["step"] is None
        finals.append(json.loads(out)["final_state"])
    assert finals[0] != finals[1]
    code, _, err = run(capsys, "simulate", "--model", "compass_gait", "--step", "1e-3",
                       "--rtol", "1e-6")
    assert code == 2 and "--rtol sets the adaptive engine's error target" in err


BAD_RESET = '''
import casadi as ca
import numpy as np
from symhop.hybrid import Guard, HybridSystem, Mode
from symhop.models.spec import ModelSpec, Parameter, StateDefaults

def build(controller="none"):
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 1)
    fall = ca.Function("f", [x, u, p], [ca.vertcat(x[1], -9.81)], ["x", "u", "p"], ["xdot"])
    ground = ca.Function("ground", [x, p], [x[0]])
    below = ca.Function("below", [x, p], [ca.vertcat(x[0] - 8, -p[0] * x[1])])
    system = HybridSystem("bad_reset", ("h", "v"), (), ("e",),
                          modes=(Mode("air", fall, (ground,)),),
                          guards=(Guard("impact", "air", "air", ground, "impact", below),),
                          params=np.array([0.8]))
    return ModelSpec("bad_reset", system, (Parameter("e", 0.8, "1", 0, 1),),
                     StateDefaults(("h", "v"), (1.0, 0.0)))
'''


def test_a_reset_that_leaves_the_domain_is_a_model_error_not_zeno(capsys, tmp_path):
    path = tmp_path / "bad_reset.py"
    path.write_text(BAD_RESET)
    code, out, _ = run(capsys, "simulate", "--model", f"{path}:build", "--json")
    data = json.loads(out)
    assert code == 0 and data["status"] == "failed"
    assert "the reset of impact at t = 0.4515" in data["message"]
    assert "leaves the domain of mode 'air'" in data["message"] and "h=-8" in data["message"]


def test_zeno_messages_never_say_before_t_0(capsys):
    code, out, _ = run(capsys, "orbit", "--model", "bouncing_ball", "--no-fd")
    assert code == 1 and "before t = 0 s" not in out


def test_apexes_come_from_the_observer_on_runs_longer_than_the_sample_budget(capsys):
    code, out, _ = run(capsys, "simulate", "--t-end", "20000", "--json")
    data = json.loads(out)
    # every hop has its apex: one per touchdown bag (the last flight may be cut short)
    assert code == 0 and len(data["apex_heights"]) > 10_000
    hops = data["n_events"] // 2
    assert abs(len(data["apex_heights"]) - hops) <= 1
    assert data["apex_heights"][-1] == pytest.approx(3.5, abs=1e-6)


def test_the_small_angle_warning_is_timed_at_the_located_crossing():
    from symhop.hopper.analysis import summarize
    from symhop.simulate import simulate

    spec = load_model("hopper")
    traj = simulate(spec.system, spec.initial_state({"theta0": 0.3}), 3.0,
                    observers=spec.observers())
    (warning,) = summarize(spec.the_hopper, traj)["warnings"]
    theta = traj.state("theta")
    late = traj.t[np.flatnonzero(np.abs(theta) > 0.5)[0]]
    crossing = next(o for o in traj.observations if o.name.startswith("small_angle"))
    assert warning["time"] == crossing.time < late
    assert abs(crossing.x[1]) == pytest.approx(0.5, abs=1e-9)  # theta is at the limit there
