"""`symhop verify` against a reviewer who edits a certificate.

Each edit below changes what the file claims; each must give exit 1 with a reason
that names it.  Reorderings that change nothing must still verify, and input that is
not a certificate at all gets one line on stderr and exit 2.  The certificate covers
both flight modes (with the switch guards between them: jump claims) and the
four-legged stance with psi = -1 (refuted decreases, bounds and lift-off).
"""

import json
import re

import pytest
from cli_run import run

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.files.verify import verify_data
from certify.sos.hybrid.system import PolyMode, PolySystem
from certify.sos.models.claims import claims_polysystem
from certify.sos.poly.polynomial import Poly
from symhop.cli import main
from symhop.hopper import HopperParams, build_hopper, make_controller

STANCE = "l1+l2+r1+r2|energy-"
MODES = ["flight|energy+", "flight|energy-", STANCE]


@pytest.fixture(scope="module")
def cert(tmp_path_factory):
    path = tmp_path_factory.mktemp("cert") / "paper.json"
    argv = ["certify", "--controller", "paper", "--out", str(path)]
    for m in MODES:
        argv += ["--mode", m]
    assert main(argv) == 0
    return json.loads(path.read_text())


def write(tmp_path, data, name="edited.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return str(path)


def records(d, **match):
    return [r for r in d["conditions"]
            if all(r["condition"].get(k, r.get(k)) == v for k, v in match.items())]


def verify(capsys, tmp_path, data, *extra):
    return run(capsys, "verify", write(tmp_path, data), *extra)


def test_the_certificate_verifies_bound_to_its_model(capsys, tmp_path, cert):
    code, out, err = verify(capsys, tmp_path, cert)
    assert code == 0, out
    assert out.splitlines()[-1].startswith("verified:") and "bound to its model" in out
    assert cert["origin"]["controller"] == "paper" and cert["origin"]["params"]["k"] == "1100.0"
    kinds = {r["condition"]["kind"] for r in cert["conditions"] if r["status"] == "certified"}
    assert {"jump", "positivity", "decrease", "leave"} <= kinds


# -- forgeries of a certificate -----------------------------------------------------------------
def forge_bound(d):
    """A refuted stroke bound made 'certified' by replacing its polynomial with 1, with a
    genuine proof of the replaced claim (what an attacker with the library would do)."""
    rec = next(r for r in records(d, kind="bound", status="refuted"))
    hopper = build_hopper(HopperParams(), make_controller("paper", "sign"))
    ps, functions = claims_polysystem(hopper, MODES)
    cond = Condition.from_json(rec["condition"], ps.nx)
    one = Poly.const(ps.nx, 1)
    forged_mode = ps.mode(cond.mode)
    names = forged_mode.constraint_names
    k = names.index(cond.constraint_name)
    forged = PolySystem(ps.name, ps.state_names, tuple(
        m if m.name != cond.mode else PolyMode(
            m.name, m.flow, m.domain, m.domain_names,
            m.constraints[:k] + (one,) + m.constraints[k + 1:], names) for m in ps.modes),
        ps.guards)
    fake = Condition("bound", cond.function, cond.mode, level=cond.level, constraint=one,
                     constraint_name=cond.constraint_name)
    new = decide_conditions(forged, [fake], functions, falsify=False).results[0]
    assert new.status == "certified"  # the forged claim itself is true: 1 >= 0
    rec.clear()
    rec.update(new.record)


def strings_for_flags(d):
    for r in d["conditions"]:
        r["condition"]["on_domain"] = "false"


def delete_failures(d):
    d["conditions"] = [r for r in d["conditions"] if r["status"] == "certified"]


def zero_lyapunov(d):
    for per in d["functions"].values():
        for m in per:
            per[m] = []
    for r in d["conditions"]:
        if r["condition"]["kind"] in ("positivity", "decrease", "jump"):
            r.update(status="certified", reason="exact identity and cone membership proven "
                     "(the claimed nonnegative quantity is identically zero)",
                     proof={"multipliers": [], "sos": {"basis": [], "gram": []}})
            r.pop("counterexample", None)


def claim_text_holds(d):
    rec = records(d, kind="decrease", status="refuted")[0]
    rec["claim"] = rec["claim"] + " (holds)"


def reason_text_holds(d):
    rec = records(d, kind="decrease", status="refuted")[0]
    rec["reason"] = "holds: the decrease is proven"


def float_exponent(d):
    d["functions"]["V1"][STANCE][0][0][0] = 2.5


def duplicate_guard(d):
    guards = d["system"]["guards"]
    guards[1]["name"] = guards[0]["name"]


@pytest.mark.parametrize("edit,match", [
    (forge_bound, "differs from the constraint of that name"),
    (strings_for_flags, r"on_domain: expected a boolean \(true or false\), got the string "
                        "'false'"),
    (delete_failures, "of the model is missing from the certificate"),
    (zero_lyapunov, "function 'V1' in mode .* differs from the model's"),
    (claim_text_holds, "claim text .* is not the condition's claim"),
    (reason_text_holds, "reason text 'holds: the decrease is proven' is not what the data"),
    (float_exponent, r"an exponent is a non-negative integer, got the number 2.5"),
    (duplicate_guard, "name .* listed 2 times"),
])
def test_a_meaning_changing_edit_is_rejected_with_its_reason(capsys, tmp_path, cert, edit,
                                                             match):
    data = json.loads(json.dumps(cert))
    edit(data)
    code, out, _ = verify(capsys, tmp_path, data)
    assert code == 1, out
    assert out.splitlines()[-1].startswith("rejected:")
    assert re.search(match, out), out


def test_a_duplicate_json_key_is_rejected(capsys, tmp_path, cert):
    text = json.dumps(cert)
    rec = records(cert, kind="decrease", status="refuted")[0]
    i = text.index(json.dumps(rec["id"]))
    text = text[:i] + '"ignored", "id": ' + text[i:]  # the same object gets "id" twice
    code, out, _ = run(capsys, "verify", write(tmp_path, text))
    assert code == 1 and "key 'id' appears twice" in out


def test_standalone_still_catches_internal_forgeries(capsys, tmp_path, cert):
    """Without the model: the forged bound, the zeroed V (vacuous) and the edited text."""
    for edit, match in [(forge_bound, "differs from the constraint of that name"),
                        (zero_lyapunov, "claimed certified, but vacuous: V1_.* = 0 is "
                                        "constant"),
                        (reason_text_holds, "reason text")]:
        data = json.loads(json.dumps(cert))
        edit(data)
        code, out, err = verify(capsys, tmp_path, data, "--standalone")
        assert code == 1 and re.search(match, out), out
        assert "STANDALONE" in err and "STANDALONE" in out


@pytest.mark.parametrize("edit,match", [
    (lambda d: records(d, kind="jump", status="certified")[0]["condition"].update(rate="1/2"),
     r"a jump condition does not use rate=1/2 \(its claim does not depend"),
    (lambda d: records(d, kind="positivity", status="certified")[0]["condition"].update(
        level="3"), "a positivity condition does not use level=3"),
    (lambda d: records(d, kind="decrease", status="refuted")[0]["counterexample"].pop("value"),
     "counterexample.value is missing: a refuting point states the quantity"),
    (lambda d: records(d, kind="leave", status="refuted")[0]["counterexample"].update(
        value="-1"), "counterexample.value: an equilibrium carries no value"),
], ids=["rate on a jump", "level on positivity", "point without value", "equilibrium value"])
def test_standalone_rejects_fields_a_claim_does_not_read(capsys, tmp_path, cert, edit, match):
    """A field the kind ignores, or a missing/extra value, is one clear
    message (standalone, where no model re-derives the claims)."""
    data = json.loads(json.dumps(cert))
    edit(data)
    code, out, _ = verify(capsys, tmp_path, data, "--standalone")
    assert code == 1 and re.search(match, out), out
    assert "'value'" not in out  # not the bare KeyError of before


def test_standalone_accepts_a_consistent_subset_and_says_what_that_means(capsys, tmp_path,
                                                                         cert):
    data = json.loads(json.dumps(cert))
    delete_failures(data)
    code, out, err = verify(capsys, tmp_path, data, "--standalone")
    assert code == 0 and "nothing ties its system, functions or claims to any model" in out
    assert "STANDALONE" in err


# -- more edits ------------------------------------------------------------------------------
def other_parameter(d):
    d["origin"]["params"]["k"] = "1200.0"


def no_origin(d):
    d["origin"] = None


def changed_margin(d):
    rec = records(d, kind="decrease", status="certified")[0]
    rec["condition"]["eps"] = "1/1000"


def unknown_key(d):
    d["conditions"][0]["verified_by"] = "a reviewer"


def no_witness(d):
    rec = next(r for r in records(d, kind="leave", status="certified") if "witness" in r)
    del rec["witness"]


def witness_outside(d):
    rec = next(r for r in records(d, kind="leave", status="certified") if "witness" in r)
    rec["witness"] = ["100"] + rec["witness"][1:]


def duplicate_claim(d):
    d["conditions"].append(json.loads(json.dumps(d["conditions"][0])))


def state_order(d):
    names = d["system"]["state_names"]
    names[0], names[1] = names[1], names[0]


def refuted_to_certified(d):
    rec = records(d, kind="decrease", status="refuted")[0]
    rec["status"] = "certified"


def other_cone(d):
    d["origin"]["cone"] = "dsos"


def counterexample_value(d):
    rec = records(d, kind="bound", status="refuted")[0]
    rec["counterexample"]["value"] = "-1"


@pytest.mark.parametrize("edit,match", [
    (other_parameter, "differs from the model's"),
    (no_origin, "names no model"),
    (changed_margin, "differs from the model's|identity fails"),
    (unknown_key, r"verified_by: unknown key"),
    (no_witness, "no point of the set was found"),
    (witness_outside, "witness is outside the claim's set"),
    (duplicate_claim, "appears 2 times"),
    (state_order, "state names .* are not the model's"),
    (refuted_to_certified, "certified without a proof"),
    (other_cone, "claims use the cone 'sos', the origin says 'dsos'"),
    (counterexample_value, "stored value differs"),
])
def test_other_edits_are_rejected(capsys, tmp_path, cert, edit, match):
    data = json.loads(json.dumps(cert))
    edit(data)
    code, out, _ = verify(capsys, tmp_path, data)
    assert code == 1, out
    assert re.search(match, out), out


# -- harmless edits ------------------------------------------------------------------------------
def reorder_everything(d):
    d["conditions"].reverse()
    d["system"]["modes"].reverse()
    d["system"]["guards"].reverse()
    for per in d["functions"].values():
        for poly in per.values():
            poly.reverse()
    m = d["system"]["modes"][0]
    m["domain"].reverse()
    m["domain_names"].reverse()
    for r in d["conditions"]:
        if r["status"] == "certified":
            r["proof"]["multipliers"].reverse()
    for k in list(d):  # key order
        d[k] = d.pop(k)


def test_harmless_reorderings_still_verify(capsys, tmp_path, cert):
    data = json.loads(json.dumps(cert))
    reorder_everything(data)
    code, out, _ = verify(capsys, tmp_path, data)
    assert code == 0, out


@pytest.mark.parametrize("kind", ["decrease", "bound", "leave"])
@pytest.mark.parametrize("label", ["undecided", "vacuous"])
def test_a_refutation_relabelled_weaker_is_rejected(capsys, tmp_path, cert, kind, label):
    """'undecided' and 'vacuous' are derived again: the counterexample search that a cold
    run makes is repeated, and a vacuous claim needs a proof and a derived vacuity."""
    data = json.loads(json.dumps(cert))
    rec = records(data, kind=kind, status="refuted")[0]
    rec.update(status=label, reason="not looked at")
    del rec["counterexample"]
    code, out, _ = verify(capsys, tmp_path, data)
    assert code == 1, out
    why = ("hides a refutation: the counterexample search finds the point" if label ==
           "undecided" else "its vacuous record has no proof")
    assert f"NOT VERIFIED {rec['id']} (claimed {label}): its" in out and why in out
    assert out.splitlines()[-1].startswith("rejected:")


def test_a_certified_claim_relabelled_vacuous_is_rejected(capsys, tmp_path, cert):
    """Its proof holds and its set has a point: certified, not vacuous."""
    data = json.loads(json.dumps(cert))
    rec = records(data, kind="decrease", status="certified")[0]
    rec.update(status="vacuous", reason="vacuous: nothing to see")
    code, out, _ = verify(capsys, tmp_path, data)
    assert code == 1 and "certified, not vacuous" in out, out


def test_the_reason_of_an_undecided_claim_is_not_repeated(capsys, tmp_path, cert):
    """An undecided claim's reason cannot be regenerated: a forged text is not shown."""
    data = json.loads(json.dumps(cert))
    forged = "PROVEN BY HAND, holds for every state"
    for rec in records(data, status="undecided")[:1]:
        rec.update(status="undecided", reason=forged)
    code, out, _ = verify(capsys, tmp_path, data, "--json")
    assert code == 0 and forged not in out
    checks = verify_data(data).checks
    assert [c for c in checks if c.status == "undecided"]
    assert all(forged not in c.reason for c in checks)


# -- input that is no certificate: one line on stderr, exit 2 --------------------------------
@pytest.mark.parametrize("content,match", [
    (None, "does not exist"),
    ("", "is empty"),
    ("certified 415, all good\n", "is not JSON"),
    ("TRUNCATE", "is not JSON"),
    ("DIR", "is a directory, not a file"),
    ("[1, 2]", "is not a symhop certificate"),
    (b"\xff\xfe\x00garbage", "not UTF-8 text"),
    ('{"format": "symhop-sos-certificate/3", "x": NaN}', "not a number a certificate may hold"),
])
def test_unreadable_input_gets_one_line_and_exit_2(capsys, tmp_path, cert, content, match):
    path = tmp_path / "input.json"
    if content == "TRUNCATE":
        text = json.dumps(cert)
        path.write_text(text[: len(text) // 2])
    elif content == "DIR":
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    code, out, err = run(capsys, "verify", str(path))
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and match in err, err
