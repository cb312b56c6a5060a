"""The ``symhop-poly`` law: registered, polynomial in every contact mode, ramp, soft
saturation and contact properties, and the experiments it meets (and the one it does not)."""

import casadi as ca
import numpy as np
import pytest

from symhop.hopper import HopperParams, build_hopper, make_controller
from symhop.hopper.controllers import CONTROLLERS
from symhop.hopper.law_poly import PolySymhopController
from symhop.hopper.model import LEGS, SIGNS, HopperModel, all_contacts

P = HopperParams()
PV = P.vector()


def test_registered_without_switches():
    ctrl = make_controller("symhop-poly")
    assert CONTROLLERS["symhop-poly"] is PolySymhopController
    assert ctrl.name == "symhop-poly" and ctrl.switches(HopperModel()) == ()
    assert len(build_hopper(P, ctrl).system.modes) == 16  # one mode per contact set


def test_modes_are_exactly_polynomial():
    """The SOS layer extracts the closed loops exactly (it rejects tanh, so `symhop` fails);
    three modes here for time, all 16 in `symhop certify --controller symhop-poly`."""
    from certify.sos.models.claims import claims_polysystem as hopper_polysystem

    names = ["flight", "l1", "l1+l2+r1+r2"]
    ps, _ = hopper_polysystem(build_hopper(P, make_controller("symhop-poly")), names)
    assert [m.name for m in ps.modes] == names
    four = next(m for m in ps.modes if m.name == "l1+l2+r1+r2")
    # u = rho(c0) * (a_z + ...), rho quadratic and a_z cubic: the flow has degree 5
    assert max(max(sum(mono) for mono in f.terms) for f in four.flow) == 5
    with pytest.raises(ValueError, match="not polynomial"):
        hopper_polysystem(build_hopper(P, make_controller("symhop")), ["l1"])


def test_ramp_zero_at_touchdown_and_compression_keeps_its_sign():
    """u_i = 0 at c0_i = 0 whatever the state; c_i = c0_i (1 + v_i (2 - t_i) / (ramp u_max))
    has the sign of c0_i wherever the factor is positive (random states)."""
    model = HopperModel("small")
    ctrl = PolySymhopController()
    rng = np.random.default_rng(1)
    n = 400
    xs = np.column_stack([rng.uniform(0.3, 0.6, n), rng.uniform(-0.3, 0.3, n),
                          rng.uniform(-0.3, 0.3, n), rng.uniform(-3, 3, n),
                          rng.uniform(-2, 2, n), rng.uniform(-2, 2, n)])
    for contact in all_contacts():
        law = ctrl.law(model, contact, ())
        v = ctrl.commands(model, contact)
        for j, leg in enumerate(LEGS):
            if leg not in contact:
                assert law[j].is_zero()  # actuators in the air at rest
                continue
            c0 = ctrl.passive_compression(model, leg)
            t = c0 / (ctrl.ramp * model.par("u_max"))
            factor = 1 + v[leg] * (2 - t) / (ctrl.ramp * model.par("u_max"))
            f = ca.Function("f", [model.x, model.p], [c0, law[j], factor])
            c0v, uv, fv = (np.asarray(a).ravel() for a in f.map(n)(xs.T, PV))
            np.testing.assert_allclose(c0v + uv, c0v * fv, rtol=1e-12, atol=1e-15)
            ok = fv > 0
            assert np.all(np.sign(c0v[ok] + uv[ok]) == np.sign(c0v[ok]))
            # at touchdown: put the leg exactly at c0 = 0
            x0 = xs[0].copy()
            zf = ca.Function("z", [model.x, model.p], [c0])
            x0[0] += float(zf(x0, PV))
            assert abs(float(ca.Function("u", [model.x, model.p], [law[j]])(x0, PV))) < 1e-15


def test_soft_saturation_of_the_attitude_command():
    """sat(w) = w - w^3/(3A^2), A = knee u_max: odd, increasing exactly on |w| <= A up to
    sat(A) = u_max (knee 3/2), |sat| <= u_max exactly on |w| <= 2A, turning back beyond A
    and changing sign beyond sqrt(3) A (it is a saturation only on |w| <= A)."""
    model = HopperModel("small")
    ctrl = PolySymhopController()
    w = ca.SX.sym("w")
    sat = ca.Function("sat", [w, model.p], [ctrl.soft_sat(model, w)])
    a = ctrl.knee * P.u_max
    grid = np.linspace(-3 * a, 3 * a, 6001)
    s = np.asarray(sat(grid[None, :], PV)).ravel()
    np.testing.assert_allclose(s, -s[::-1], rtol=0, atol=1e-12)  # odd
    inner = np.abs(grid) <= a
    assert np.all(np.diff(s[inner]) > 0)  # increasing on |w| <= A
    assert abs(float(sat(a, PV)) - P.u_max) < 1e-15  # its peak is the stroke
    assert np.all(np.abs(s[np.abs(grid) <= 2 * a]) <= P.u_max + 1e-15)
    assert np.all(np.abs(s[np.abs(grid) > 2 * a + 1e-9]) > P.u_max)
    assert float(sat(1.5 * a, PV)) < float(sat(a, PV))  # turns back
    assert float(sat(1.8 * a, PV)) < 0  # and changes sign past sqrt(3) A


@pytest.fixture(scope="module")
def poly_hoppers():
    ctrl = make_controller("symhop-poly")
    return {kin: build_hopper(P, ctrl, kin) for kin in ("small", "exact")}


def _max_attitude_command(hopper, traj):
    """max |w_i| [m] over the stance samples of ``traj``: the soft saturation's input."""
    model, ctrl = hopper.model, hopper.controller
    out = 0.0
    for m in np.unique(traj.mode):
        contact = hopper.contact(int(m))
        if not contact:
            continue
        full = 1.0 if len(contact) == len(LEGS) else 0.0
        a_th = -(full * ctrl.kp_theta * model.s("theta") + ctrl.kd_theta * model.s("thetadot"))
        a_ph = -(full * ctrl.kp_phi * model.s("phi") + ctrl.kd_phi * model.s("phidot"))
        w = ca.vertcat(*[SIGNS[leg][0] * a_th + SIGNS[leg][1] * a_ph for leg in contact])
        idx = np.flatnonzero(traj.mode == m)
        f = ca.Function("w", [model.x, model.p], [w]).map(idx.size)
        out = max(out, float(np.max(np.abs(np.asarray(f(traj.x[idx].T, PV))))))
    return out


@pytest.mark.parametrize("test,kinematics", [("test1", "small"), ("test2", "small"),
                                             ("test1", "exact"), ("test2", "exact")])
def test_experiment_targets_met(poly_hoppers, test, kinematics):
    """Tests 1 and 2 meet the experiments' targets within 5 s, small-angle and exact
    kinematics: the last apex within 1% of z_m, |angles| < 0.01 rad and |rates| < 0.01
    rad/s to the end, no stroke or compression limit reached, and the soft saturation
    read only where it is one (|w_i| <= A).  Test 2 with exact kinematics failed for the
    law without it (stroke past u_max at 0.79 s, 0.104 m)."""
    from symhop.experiments import run_test

    run = run_test(test, hopper=poly_hoppers[kinematics])
    m = run.measures
    assert m.status == "completed" and m.targets_met, (m.status, m.message)
    assert abs(m.apex_heights[-1] - P.z_m) <= 0.01 * P.z_m
    assert max(m.final_attitude) < 0.01
    assert m.max_stroke <= P.u_max and m.max_compression <= P.c_max
    assert _max_attitude_command(run.hopper, run.traj) <= PolySymhopController().knee * P.u_max


@pytest.mark.parametrize("kinematics", ["small", "exact"])
def test_experiment_3_is_not_met(poly_hoppers, kinematics):
    """Test 3 (1 rad, 0.5 rad) is not met: landing on one corner spins the body past what
    the soft saturation covers (|w_i| > sqrt(3) A, where it has turned back and changed sign),
    and the stroke constraint stops the run in the first stance (docs/certifiable-laws.md)."""
    from symhop.experiments import run_test

    run = run_test("test3", hopper=poly_hoppers[kinematics])
    m = run.measures
    assert not m.targets_met
    assert m.status == "constraint" and "stroke" in m.message and m.n_hops == 1
    a = PolySymhopController().knee * P.u_max
    assert _max_attitude_command(run.hopper, run.traj) > 3**0.5 * a


def test_codegen_default_prefix_is_a_c_identifier(poly_hoppers):
    """`symhop codegen --controller symhop-poly` was rejected: the prefix had a '-'."""
    from symhop.codegen.export import check_prefix
    from symhop.codegen.hopper import default_prefix

    assert check_prefix(default_prefix(poly_hoppers["small"])) == "hopper_symhop_poly_small"
