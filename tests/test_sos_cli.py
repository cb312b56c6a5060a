"""`symhop certify` and `symhop verify` on the hopper, as a user meets them.

Two modes keep this fast: flight and all four legs in contact with psi = -1.
"""

import json
import re
from fractions import Fraction as F

import pytest
from cli_run import run

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.models.claims import claims_polysystem
from symhop.cli import main
from symhop.hopper import HopperParams, build_hopper, make_controller

MODES = ["--mode", "flight|energy-", "--mode", "l1+l2+r1+r2|energy-"]


@pytest.fixture(scope="module")
def cert_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cert") / "paper.json"
    assert main(["certify", "--controller", "paper", *MODES, "--out", str(path)]) == 0
    return path


def test_certify_json_reports_the_paper_claims_truthfully(capsys):
    code, out, _ = run(capsys, "certify", "--controller", "paper", *MODES, "--json")
    assert code == 0
    data = json.loads(out)
    flight, stance = data["modes"]["flight|energy-"], data["modes"]["l1+l2+r1+r2|energy-"]
    # flight: V1dot = V2dot = 0 identically (MODEL.md item 4): non-strict decrease holds
    assert flight["decrease V1"] == flight["decrease V2"] == "certified"
    assert flight["mode left"] == "certified"  # zddot = -g: touchdown comes
    # stance, literal law: decrease is false and stance need not end
    assert stance["decrease V1"] == stance["decrease V2"] == "refuted"
    assert stance["mode left"] == "refuted"
    reasons = {r["id"]: r["reason"] for r in data["results"]}
    assert "identically zero" in reasons["decrease:V1:flight|energy-"]
    assert "equilibrium" in reasons["leave:W:l1+l2+r1+r2|energy-"]


def test_stance_equilibrium_is_the_analytic_one(cert_file):
    """With four legs eq 12 gives sum u_i = 2 u_LC, so the literal law doubles and
    reverses the springs: zddot = (4k (z - z0) - 2 k Gamma2 psi zdot)/M - g, at rest
    z* = z0 + M g / (4 k); the domain (all compressions = z* - z0 > 0, V < V*) holds.
    The parameters are the doubles the model computes with, each an exact rational."""
    data = json.loads(cert_file.read_text())
    rec = next(r for r in data["conditions"] if r["id"] == "leave:W:l1+l2+r1+r2|energy-")
    point = [F(v) for v in rec["counterexample"]["point"]]
    p = HopperParams()
    z_star = F(p.z0) + F(p.M) * F(p.g) / (4 * F(p.k))
    assert point == [z_star, 0, 0, 0, 0, 0]


def test_flight_decrease_is_not_strict():
    hopper = build_hopper(HopperParams(), make_controller("paper", "sign"))
    ps, functions = claims_polysystem(hopper, ["flight|energy-"])
    strict = Condition("decrease", "V1", "flight|energy-", eps=F(1, 1000))
    box = [[0.6, 4.0], [-0.3, 0.3], [-0.3, 0.3], [-5, 5], [-3, 3], [-3, 3]]
    assert decide_conditions(ps, [strict], functions, box=box).results[0].status == "refuted"


def test_verify_accepts_the_certificate_it_wrote(capsys, cert_file):
    code, out, _ = run(capsys, "verify", str(cert_file))
    assert code == 0 and out.startswith("verified:")


def _tamper(tmp_path, cert_file, edit):
    data = json.loads(cert_file.read_text())
    edit(data)
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(data))
    return path


def _first_gram(data):
    rec = next(r for r in data["conditions"] if r["status"] == "certified"
               and r["proof"]["sos"]["gram"])
    return rec["proof"]["sos"]["gram"]


def _bump(text):
    return str(F(text) + F(1, 10**9))


@pytest.mark.parametrize("edit,match", [
    (lambda d: _first_gram(d)[0].__setitem__(0, _bump(_first_gram(d)[0][0])),
     "identity fails|not PSD"),
    (lambda d: _first_gram(d)[0].__setitem__(1, _bump(_first_gram(d)[0][1])), "not symmetric"),
    (lambda d: d["system"]["modes"][0]["flow"][3].__setitem__(0, [[0] * 6, "-49/5"]),
     "multipliers|identity fails"),
    (lambda d: next(r for r in d["conditions"] if r["status"] == "refuted")
     ["counterexample"]["point"].__setitem__(0, "1/3"), "outside the set|not an equilibrium|"
     "not a counterexample"),
])
def test_verify_rejects_a_changed_entry(capsys, tmp_path, cert_file, edit, match):
    path = _tamper(tmp_path, cert_file, edit)
    code, out, _ = run(capsys, "verify", str(path))
    assert code == 1
    assert "NOT VERIFIED" in out
    assert re.search(match, out)


def test_verify_rejects_a_claim_without_proof(capsys, tmp_path, cert_file):
    def edit(d):
        rec = next(r for r in d["conditions"] if r["status"] == "undecided")
        rec["status"] = "certified"
    code, out, _ = run(capsys, "verify", str(_tamper(tmp_path, cert_file, edit)))
    assert code == 1 and "without a proof" in out


@pytest.mark.parametrize("argv,match", [
    (["certify", "--psi", "sat", "--mode", "l1"], "not polynomial"),
    (["certify", "--kinematics", "exact"], "kinematics must be 'small'"),
    (["certify", "--mode", "hover"], "mode must be one of"),
    (["certify", "--out", "cert.txt"], "--out must end in .json"),
])
def test_certify_bad_options_get_one_line_and_exit_2(capsys, argv, match):
    code, _, err = run(capsys, *argv)
    assert code == 2 and match in err


def test_verify_missing_file_is_bad_input(capsys, tmp_path):
    code, out, err = run(capsys, "verify", str(tmp_path / "none.json"))
    assert code == 2 and out == "" and "does not exist" in err


def test_refutations_hold_when_checked_with_casadi_independently(cert_file):
    """Each refuted decrease claim, re-evaluated in floating point with the hybrid
    system's own CasADi functions (flow, feedback, domain, constraints) and a CasADi
    gradient of V1 / V2: the point is in the set and Vdot > 0 there."""
    import casadi as ca
    import numpy as np

    hopper = build_hopper(HopperParams(), make_controller("paper", "sign"))
    system, model, p = hopper.system, hopper.model, hopper.system.params
    data = json.loads(cert_file.read_text())
    checked = 0
    for rec in data["conditions"]:
        cond = rec["condition"]
        if rec["status"] != "refuted" or cond["kind"] != "decrease":
            continue
        mode = system.modes[system.mode_index(cond["mode"])]
        x = np.array([float(F(v)) for v in rec["counterexample"]["point"]])
        u = mode.feedback(x, p)
        xdot = np.asarray(mode.flow(x, u, p)).ravel()
        v = getattr(model, cond["function"])()
        grad = ca.Function("g", [model.x, model.p], [ca.gradient(v, model.x)])
        vdot = float(np.dot(np.asarray(grad(x, p)).ravel(), xdot))
        assert vdot > 0
        assert all(float(h(x, p)) >= -1e-12 for h in mode.domain)
        assert all(float(c.function(x, p)) >= -1e-12 for c in mode.constraints)
        checked += 1
    assert checked >= 2
