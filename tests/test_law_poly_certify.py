"""`symhop certify --controller symhop-poly`: the law's own claims (E, V1, V2H), decided
exactly and re-checked by `symhop verify`.  Flight and the four-leg stance only (time)."""

import json
from fractions import Fraction as F

import casadi as ca
import numpy as np
import pytest

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.models.claims import claims_of, claims_polysystem, conditions
from symhop.cli import main
from symhop.hopper import HopperParams, build_hopper, make_controller
from symhop.models.hopper_claims import BOX

FOUR = "l1+l2+r1+r2"


@pytest.fixture(scope="module")
def hopper():
    return build_hopper(HopperParams(), make_controller("symhop-poly"))


@pytest.fixture(scope="module")
def flight_cert(tmp_path_factory):
    path = tmp_path_factory.mktemp("poly") / "poly.json"
    assert main(["certify", "--controller", "symhop-poly", "--mode", "flight",
                 "--out", str(path)]) == 0
    return path


def test_flight_claims_are_certified_and_verified(capsys, flight_cert):
    """In free flight H = V_LC is conserved and the rates are constant: E, V1, V2H do not
    change (decrease holds, not strictly), and touchdown comes (mode left)."""
    data = json.loads(flight_cert.read_text())
    by_id = {r["id"]: r["status"] for r in data["conditions"]}
    for f in ("E", "V1", "V2H"):
        assert by_id[f"positivity:{f}:flight"] == by_id[f"decrease:{f}:flight"] == "certified"
    assert by_id["leave:W:flight"] == "certified"
    assert data["origin"]["controller"] == "symhop-poly"
    capsys.readouterr()
    assert main(["verify", str(flight_cert)]) == 0
    assert capsys.readouterr().out.startswith("verified:")


def test_flight_verdicts_are_deterministic(capsys, flight_cert):
    assert main(["certify", "--controller", "symhop-poly", "--mode", "flight", "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    first = json.loads(flight_cert.read_text())
    assert ({r["id"]: r["status"] for r in again["results"]}
            == {r["id"]: r["status"] for r in first["conditions"]})


def test_four_leg_energy_decrease_is_refuted_by_an_exact_point(hopper):
    """E = e^2/2 does not decrease on four legs everywhere in the domain: the tilted body
    trades rotational and vertical energy.  The counterexample, re-evaluated with the hybrid
    system's own CasADi functions: in the domain and Edot > 0 there."""
    ps, functions = claims_polysystem(hopper, [FOUR])
    cond = Condition("decrease", "E", FOUR, valid=True)
    res = decide_conditions(ps, [cond], functions, box=BOX,
                            no_solve="test: refutation only").results[0]
    assert res.status == "refuted"
    point = np.array([float(F(v)) for v in res.record["counterexample"]["point"]])  # type: ignore[index]
    mode = hopper.system.modes[hopper.system.mode_index(FOUR)]
    model, p = hopper.model, hopper.system.params
    e = hopper.controller.energy_error(model, mode.contact)
    xdot = hopper.system.closed_loop_flow(mode)(model.x, model.p)
    edot = ca.Function("edot", [model.x, model.p], [ca.jtimes(0.5 * e**2, model.x, xdot)])
    assert float(edot(point, p)) > 0
    assert all(float(h(point, p)) >= 0 for h in mode.domain)


def test_four_leg_stance_has_the_analytic_rest_equilibrium(hopper):
    """The law is zero at rest (a_z ~ zdot, attitude terms ~ angles and rates), so the body
    can rest on its four springs at z* = z0 - M g / (4 k): the four-leg mode is not left
    from there, the refutation of its "mode left" claim, found exactly."""
    claims = claims_of(hopper)
    ps, functions = claims_polysystem(claims, [FOUR])
    leave = next(c for c in conditions(claims, ps, functions, claims.level)
                 if c.kind == "leave")
    # the claim's own refutation search (domain, constraints and the ball B), exact
    cex = leave.rule.refute(leave, ps, None, None, np.array(BOX), 0)  # type: ignore[arg-type]
    assert cex is not None and cex["kind"] == "equilibrium"
    p = HopperParams()
    z_star = F(p.z0) - F(p.M) * F(p.g) / (4 * F(p.k))  # the doubles, exactly
    assert p.z0 == 0.5 and [F(v) for v in cex["point"]] == [z_star, 0, 0, 0, 0, 0]
