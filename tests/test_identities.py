"""The exact audit of the paper's identities: verdicts, counterexamples, ground truths."""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np
import pytest
import sympy

from certify.identities import decide, run_audit, sign_certificate
from certify.identities.algebra import numerator
from certify.recheck import recheck_failures
from certify.symbolic import is_identically_zero, to_sympy
from symhop.hopper.model import LEGS, SIGNS, HopperModel, all_contacts, contact_name
from symhop.hopper.params import HopperParams
from symhop.models.hopper_identities import branches, identity_problem, make_setting
from symhop.models.hopper_printed import PAPER_CLAIMS
from symhop.verdict import Verdict

CLAIMS = {c.key: c for c in PAPER_CLAIMS}
CONTACTS = {contact_name(c): c for c in all_contacts()}
FOUR = frozenset(LEGS)


@pytest.fixture(scope="module")
def audit():
    return run_audit(identity_problem("small", "sign"))


_MODELS = {k: HopperModel(k) for k in ("small", "exact")}


@lru_cache(maxsize=None)
def _setting(kinematics: str, mode: str, branch_name: str, psi: str = "sign"):
    branch = next(b for b in branches(psi) if b.name == branch_name)
    return make_setting(_MODELS[kinematics], CONTACTS[mode], branch)


def test_table_covers_every_claim_mode_and_branch(audit):
    keys = {(v.claim, v.mode, v.branch) for v in audit.verdicts}
    assert len(all_contacts()) == 16
    assert keys == {(c.key, contact_name(m), b.name) for c in PAPER_CLAIMS
                    for m in all_contacts() for b in branches("sign")}
    assert {v.status for v in audit.verdicts} <= {Verdict.HOLDS, Verdict.FAILS, Verdict.HOLDS_IF}


def test_every_failure_is_reproduced_numerically_by_casadi(audit):
    fails = [v for v in audit.verdicts if v.status is Verdict.FAILS]
    assert len(fails) > 100
    assert all(v.counterexample is not None for v in fails)
    check = recheck_failures(audit)
    assert check.checked >= len(fails) and check.problems == []


@pytest.mark.slow
@pytest.mark.parametrize("kinematics, psi", [("exact", "sign"), ("small", "sat")])
def test_failures_reproduced_for_exact_kinematics_and_saturation(kinematics, psi):
    """Slow (minutes): the report runs the same re-check on both audits and prints it."""
    audit = run_audit(identity_problem(kinematics, psi))
    fails = [v for v in audit.verdicts if v.status is Verdict.FAILS]
    assert fails and all(v.counterexample is not None for v in fails)
    assert recheck_failures(audit).problems == []
    assert all(v.status is Verdict.HOLDS for v in audit.verdicts if v.claim == "eq14")


def test_chain_rule_eq14_holds_exactly_in_every_mode_and_branch(audit):
    verdicts = [v for v in audit.verdicts if v.claim == "eq14"]
    assert len(verdicts) == 32
    assert all(v.status is Verdict.HOLDS for v in verdicts)
    assert all(v.status is Verdict.HOLDS for v in audit.verdicts if v.claim == "eq28-29")


def test_leg_table_typo_fails_everywhere_with_the_other_rows_exact(audit):
    assert all(v.status is Verdict.FAILS for v in audit.verdicts if v.claim == "table-r1")
    assert all(v.status is Verdict.HOLDS for v in audit.verdicts if v.claim == "table-l1l2r2")
    v = next(v for v in audit.verdicts if v.claim == "table-r1")
    cx = v.counterexample
    printed = cx["z"] + 0.15 * cx["theta"] - 0.1 * cx["phi"]
    model = cx["z"] - 0.15 * cx["theta"] + 0.1 * cx["phi"]
    assert printed - model == pytest.approx(v.residual, abs=1e-12)


def test_eq12_with_four_legs_sums_to_twice_u_lc():
    """Ground truth: the four 1/2 factors of eq 12 add up to 2 u_LC, exactly."""
    s = _setting("small", contact_name(FOUR), "psi=+1")
    m = s.model
    total = sum(s.law[i] for i in range(4))
    expr = to_sympy(total - 2 * s.u_parts()["u_LC"], [m.x, m.p])[0]
    assert is_identically_zero(expr)
    expr1 = to_sympy(total - s.u_parts()["u_LC"], [m.x, m.p])[0]
    assert not is_identically_zero(expr1)


def test_eq12_allocation_verdicts(audit):
    t = audit.table()
    four = contact_name(FOUR)
    assert t[("eq12-force", four, "psi=+1")].status is Verdict.FAILS
    holds = {v.mode for v in audit.verdicts if v.claim == "eq12-force"
             and v.status is Verdict.HOLDS}
    assert holds == {"l1+r2", "l2+r1"}  # only the diagonal pairs: 1/2 + 1/2, u_T cancels
    rank_ok = {v.mode for v in audit.verdicts if v.claim == "eq12-rank"
               and v.status is Verdict.HOLDS}
    assert rank_ok == {contact_name(c) for c in all_contacts() if len(c) >= 3}


def test_lyapunov_claims_hold_only_in_flight_or_under_the_assumption(audit):
    for key in ("eq25", "eq34-le"):
        rows = [v for v in audit.verdicts if v.claim == key]
        assert {v.mode for v in rows if v.status is Verdict.HOLDS} == {"flight"}
    t = audit.table()
    assert t[("eq27", contact_name(FOUR), "psi=+1")].status is Verdict.HOLDS_IF
    assert "thetadot = phidot = 0" in t[("eq27", contact_name(FOUR), "psi=+1")].condition
    assert t[("eq34-le", "l1+r2", "psi=+1")].status is Verdict.HOLDS_IF
    assert t[("eq34-le", contact_name(FOUR), "psi=+1")].status is Verdict.FAILS


def test_v1_does_not_see_the_angles(audit):
    assert all(v.status is Verdict.HOLDS for v in audit.verdicts if v.claim == "eq35-V1")


def test_exact_kinematics_reduces_trig_exactly():
    th = sympy.Symbol("theta")
    assert numerator(sympy.sin(th) ** 2 + sympy.cos(th) ** 2 - 1)[0] == 0
    assert numerator(sympy.sin(th) ** 2 - 1)[0] != 0
    s = _setting("exact", contact_name(FOUR), "psi=+1")
    assert decide(CLAIMS["eq14"], s).status is Verdict.HOLDS
    assert decide(CLAIMS["eq28-29"], s).status is Verdict.HOLDS
    v = decide(CLAIMS["table-l1l2r2"], s)
    assert v.status is Verdict.FAILS and v.counterexample is not None


def test_sign_certificate_uses_even_monomials_parameters_and_branch_factors():
    x, y, k, w = sympy.symbols("x y k w")
    gens = {x, y}
    assert sign_certificate(-k * (x**2 + y**4), gens, [])[0] == -1
    assert sign_certificate(x * y, gens, [])[0] == 0
    branch = x**2 - w
    assert sign_certificate(-k * y**2 * branch, gens, [(branch, 1)])[0] == -1
    assert sign_certificate(-k * y**2 * branch, gens, [])[0] == 0
    # a negative definite quadratic form with a cross term: principal minors
    assert sign_certificate(-(k * x**2 - 2 * k * x * y + 3 * k * y**2), gens, [])[0] == -1
    assert sign_certificate(-(x**2 - 4 * x * y + y**2), gens, [])[0] == 0  # indefinite


def test_four_legs_pull_the_angles_back_at_rest_but_v1_cannot_show_it(audit):
    t = audit.table()
    four = contact_name(FOUR)
    v = t[("eq35-restoring", four, "psi=+1")]
    assert v.status is Verdict.HOLDS and "3*d**2*phi**2" in v.detail
    assert t[("eq35-restoring", "l1", "psi=+1")].status is Verdict.FAILS
    assert t[("eq35-rest", four, "psi=+1")].counterexample["thetadot"] == 0.0


def test_saturation_branches_and_validation():
    assert len(branches("sat")) == 12
    with pytest.raises(ValueError, match="psi must be one of"):
        branches("tanh")
    model = HopperModel("small")
    b = next(b for b in branches("sat") if b.name == "psi=lin,lin,lin")
    s = make_setting(model, FOUR, b)
    assert decide(CLAIMS["eq14"], s).status is Verdict.HOLDS
    assert decide(CLAIMS["eq12-force"], s).status is Verdict.FAILS


def test_cli_prints_json_for_a_claim_and_rejects_unknown_keys(capsys):
    import json

    from symhop.cli import main

    assert main(["identities", "--claim", "eq35-V1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {v["status"] for v in data["verdicts"]} == {"holds"}
    assert len(data["verdicts"]) == 32
    assert main(["identities", "--claim", "eq99"]) == 2
    assert "--claim must be one of" in capsys.readouterr().err


def test_text_table_has_one_row_per_claim(audit):
    from certify.identities import format_text

    text = format_text(audit)
    for c in PAPER_CLAIMS:
        assert f"\n{c.key:14s} " in text
    assert "16=l2+r1+r2" in text


def test_four_leg_counterexample_residual_is_u_lc_itself(audit):
    """Ground truth: with four legs sum(u_i) - u_LC = 2 u_LC - u_LC = u_LC."""
    v = audit.table()[("eq12-force", contact_name(FOUR), "psi=+1")]
    s = _setting("small", v.mode, v.branch)
    f = ca.Function("u_lc", [s.model.x, s.model.p], [s.u_parts()["u_LC"]])
    x = [v.counterexample[n] for n in ("z", "theta", "phi", "zdot", "thetadot", "phidot")]
    assert float(f(x, HopperParams().vector())) == pytest.approx(v.residual, rel=1e-9)


def test_allocation_crosses_the_axes_with_four_legs():
    """Exact: with all legs down, eq 12 gives pitch moment 2 u_T2 and roll moment -2 u_T1
    (u_T1 splits left/right, which is the roll axis of the paper's own leg table)."""
    s = _setting("small", contact_name(FOUR), "psi=-1")
    m, parts = s.model, s.u_parts()
    pitch = sum(SIGNS[g][0] * s.law[LEGS.index(g)] for g in LEGS)
    roll = sum(SIGNS[g][1] * s.law[LEGS.index(g)] for g in LEGS)
    assert is_identically_zero(to_sympy(pitch - 2 * parts["u_T2"], [m.x, m.p])[0])
    assert is_identically_zero(to_sympy(roll + 2 * parts["u_T1"], [m.x, m.p])[0])


def test_lie_derivative_matches_sympy_and_finite_differences():
    """The claims' V1dot (CasADi AD along the closed-loop flow) equals sympy's gradient
    times the flow and a central difference of V1 along the flow."""
    s = _setting("small", "l1+r2", "psi=+1")
    m = s.model
    xs = sympy.symbols("x_0:6")  # the CasADi names of model.x
    v1dot = to_sympy(s.dot(m.V1()), [m.x, m.p])[0]
    v1 = to_sympy(m.V1(), [m.x, m.p])[0]
    flow = to_sympy(s.flow, [m.x, m.p])
    by_hand = sum(sympy.diff(v1, q) * flow[i] for i, q in enumerate(xs))
    assert is_identically_zero(v1dot - by_hand)
    x = np.array([0.45, 0.05, -0.03, -2.0, 1.5, -0.7])
    p = HopperParams().vector()
    fv1 = ca.Function("v1", [m.x, m.p], [m.V1()])
    ff = ca.Function("F", [m.x, m.p], [s.flow])
    fd = ca.Function("v1dot", [m.x, m.p], [s.dot(m.V1())])
    h = 1e-6
    step = np.asarray(ff(x, p)).ravel()
    central = (float(fv1(x + h * step, p)) - float(fv1(x - h * step, p))) / (2 * h)
    assert float(fd(x, p)) == pytest.approx(central, rel=1e-6)
