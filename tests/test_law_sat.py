"""The ``symhop-sat`` law: saturations as mode splits per contact set, polynomial per mode,
bounded by construction, and the three experiments met on the engine of ``symhop simulate``."""

import casadi as ca
import numpy as np
import pytest

from symhop.hopper import HopperParams, build_hopper, make_controller
from symhop.hopper.controllers import CONTROLLERS
from symhop.hopper.law_sat import SatSymhopController
from symhop.hopper.model import LEGS, HopperModel, all_contacts

P = HopperParams()
PV = P.vector()


@pytest.fixture(scope="module")
def sat_hopper():
    return build_hopper(P, make_controller("symhop-sat"))


def test_modes_split_only_where_a_saturation_acts(sat_hopper):
    """3 branches per leg in contact, none in the air: sum_C 3^|C| = 4^4 = 256 modes; the
    linear branch has the contact set's name; guards only to existing branches."""
    assert CONTROLLERS["symhop-sat"] is SatSymhopController
    system = sat_hopper.system
    assert len(system.modes) == 256
    names = [m.name for m in system.modes]
    assert {"flight", "l1", "l1|l1+", "l1|l1-", "l1+l2+r1+r2|l1-|l2+|r1-|r2-"} <= set(names)
    for contact in all_contacts():
        modes = [m for m in system.modes if m.contact == contact]
        assert len(modes) == 3 ** len(contact)
    flight = system.modes[system.mode_index("flight")]
    assert len(flight.domain) == 4  # no switch row in the air
    four = system.modes[system.mode_index("l1+l2+r1+r2")]
    assert len(four.domain) == 4 + 8  # contact rows, then (hi, lo) of each leg's stroke
    # a touchdown enters the new leg's rest branch (-u_max), the others' carried
    g = next(g for g in system.guards if g.name == "l1+r1|l1+:touchdown:l2")
    assert g.target == "l1+l2+r1|l1+|l2-"
    g = next(g for g in system.guards if g.name == "l1+l2|l1+|l2-:liftoff:l2")
    assert g.target == "l1|l1+"
    # from a saturated branch only back to the linear one (the (+, +) branch is empty)
    out = [g.target for g in system.guards_from("l1|l1+") if g.event.startswith("switch")]
    assert out == ["l1"]


def test_every_mode_is_polynomial_and_bounded_by_construction(sat_hopper):
    """In every mode and branch, on random states of its domain, for each leg with
    0 <= c0_i <= 2 ramp u_max (where 0 <= rho_i <= 1; the domain also holds states with
    c0_i <= -ramp u_max / 2, a leg far above the ground, where rho_i < 0):
    |u_i| <= rho_i u_max <= u_max and c_i > 0 for a pressed leg; a saturated leg's input is
    the ramp times a constant."""
    from certify.sos.models.claims import claims_polysystem as hopper_polysystem

    system, model = sat_hopper.system, sat_hopper.model
    ctrl = sat_hopper.controller
    rng = np.random.default_rng(3)
    n = 1500
    xs = np.column_stack([rng.uniform(0.25, 0.55, n), rng.uniform(-0.4, 0.4, n),
                          rng.uniform(-0.4, 0.4, n), rng.uniform(-8, 8, n),
                          rng.uniform(-30, 30, n), rng.uniform(-30, 30, n)])
    seen = 0
    for m in system.modes:
        rows = ca.vertcat(*[h(model.x, model.p) for h in m.domain])
        c0 = ca.vertcat(*[ctrl.poly.passive_compression(model, leg) for leg in LEGS])
        f = ca.Function("f", [model.x, model.p], [rows, m.feedback(model.x, model.p), c0])
        hv, uv, c0v = (np.asarray(a) for a in f.map(n)(xs.T, PV))
        inside = np.all(hv >= 0, axis=0)
        for j, leg in enumerate(LEGS):
            ramp_ok = inside & (c0v[j] >= 0) & (c0v[j] <= 2 * ctrl.ramp * P.u_max)
            seen += int(ramp_ok.sum()) if leg in m.contact else 0
            assert np.all(np.abs(uv[j, ramp_ok]) <= P.u_max + 1e-15)
            pressed = ramp_ok & (c0v[j] > 0) & (leg in m.contact)
            assert np.all(c0v[j, pressed] + uv[j, pressed] > 0)
    assert seen > 1000, seen  # states of legs in contact checked
    names = ["l1+l2+r1+r2", "l1+l2+r1+r2|l1-|l2+|r1-|r2-", "l1|l1+"]
    ps, _ = hopper_polysystem(sat_hopper, names)
    deg = {m.name: max(max(sum(mono) for mono in f.terms) for f in m.flow) for m in ps.modes}
    # linear four-leg branch: rho_i * F * Kp theta, F = prod of four ramps: degree 11;
    # every leg saturated: u_i = -+rho_i u_max, degree 2
    assert deg == {names[0]: 11, names[1]: 2, names[2]: 2}


@pytest.mark.parametrize("test", ["test1", "test2", "test3"])
def test_experiment_targets_met(sat_hopper, test):
    """All three experiments meet their targets (small-angle kinematics): apexes within
    1% of z_m, |angles| < 0.01 rad and |rates| < 0.01 rad/s to the end, the stroke and
    compression within the model's limits; and no sample lies outside its mode's domain
    (a switch that starts acting at a contact change is taken at once)."""
    from symhop.experiments import run_test

    run = run_test(test, hopper=sat_hopper)
    m = run.measures
    assert m.status == "completed" and m.targets_met, (m.status, m.message)
    assert all(abs(h - P.z_m) <= 0.01 * P.z_m for h in m.apex_heights[-2:])
    assert max(m.final_attitude) < 0.01
    assert m.max_stroke <= P.u_max and m.max_compression <= P.c_max
    system, traj = sat_hopper.system, run.traj
    worst = 0.0
    for k in np.unique(traj.mode):
        mode = system.modes[int(k)]
        idx = np.flatnonzero(traj.mode == k)
        rows = ca.Function("h", [sat_hopper.model.x, sat_hopper.model.p],
                           [ca.vertcat(*[h(sat_hopper.model.x, sat_hopper.model.p)
                                         for h in mode.domain])]).map(idx.size)
        worst = min(worst, float(np.min(np.asarray(rows(traj.x[idx].T, PV)))))
    assert worst > -1e-9, worst
    if test == "test3":  # the saturations act (the reason this law exists)
        assert any("|" in system.modes[int(k)].name for k in np.unique(traj.mode))


def test_a_legs_switch_is_taken_before_its_lift_off_in_one_bag(sat_hopper):
    """A bag with a leg's saturation switch and its lift-off must end in the same mode in
    the engine's row order: the switch has no guard once the leg is up, so its rows come
    first (a lift-off first raised "has no guard for event 'switch:l1_hi'")."""
    from symhop.devs import Supervisor

    system = sat_hopper.system
    sup = Supervisor(system, "flight")
    four = "l1+l2+r1+r2"
    rows = [g.event for g in system.guards_from(four)]
    assert rows.index("switch:l1_hi") < rows.index("liftoff:l1")
    bag = [e for e in rows if e in ("liftoff:l1", "switch:l1_hi")]
    assert sup.delta_ext(four, 0.0, bag) == "l2+r1+r2"
    # laws whose switches act in every mode keep the historical order (contacts first)
    paper = build_hopper(P, make_controller("paper")).system
    events = [g.event for g in paper.guards_from("l1+r2|energy-")]
    assert events.index("liftoff:l1") < events.index("switch:energy")


def test_existing_laws_keep_their_modes():
    """A law without per-contact branches builds as before: every switch in every mode."""
    paper = build_hopper(P, make_controller("paper")).system
    assert len(paper.modes) == 32
    assert paper.mode_index("l1+r2|energy-") >= 0
    assert len(paper.modes[paper.mode_index("flight|energy+")].domain) == 5
    assert len(build_hopper(P, make_controller("symhop-poly")).system.modes) == 16
    assert HopperModel().kinematics == "small"


@pytest.mark.slow
@pytest.mark.parametrize("kinematics", ["small", "exact"])
def test_angle_saturated_meets_all_three(kinematics):
    """``symhop-sat-angle`` (904 modes; its engine compile takes 6-22 min on the 2-core
    machine, hence slow): all three experiments met with both kinematics, where
    ``symhop-sat`` misses test 3 with the exact kinematics (docs/certifiable-laws.md)."""
    from symhop.experiments import run_test

    hopper = build_hopper(P, make_controller("symhop-sat-angle"), kinematics)
    assert len(hopper.system.modes) == 904
    for test in ("test1", "test2", "test3"):
        m = run_test(test, hopper=hopper).measures
        assert m.targets_met, (test, m.status, m.message)
        assert m.max_stroke <= P.u_max and m.max_compression <= P.c_max


def test_clarabel_refuses_a_block_it_cannot_allocate():
    """The four-leg linear modes of symhop-sat (degree 11) ask for a Gram block of size
    924; Clarabel's dense factor for it, 8 (n(n+1)/2)^2 bytes, is the 1461024180000 bytes
    whose failed allocation aborted `symhop certify`. It is now refused (the claim is then
    undecided with that reason); the hopper's largest block so far (210) is not."""
    from certify.sos.solve.clarabel_direct import MAX_DENSE_BYTES, dense_bytes

    assert dense_bytes([("zero", 5), ("psd", 924), ("psd", 3)]) == 1461024180000
    assert dense_bytes([("psd", 924)]) > MAX_DENSE_BYTES >= dense_bytes([("psd", 210)])
