"""`symhop verify` does bounded work: each size a certificate may state has a limit, and a
file beyond one is refused with one line naming the field and the accepted range."""

from __future__ import annotations

import json

import pytest
from cli_run import run

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.files import schema
from certify.sos.files.verify import verify_data
from certify.sos.hybrid.system import PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly


@pytest.fixture(scope="module")
def cert():
    """A small certificate: V = x^2 + y^2 on a damped oscillator (certified claims)."""
    x, y = Poly.variables(2)
    system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
    conds = [Condition("positivity", "V", "m", on_domain=False),
             Condition("decrease", "V", "m", on_domain=False)]
    res = decide_conditions(system, conds, {"V": {"m": x * x + y * y}})
    assert [r.status for r in res.results] == ["certified", "certified"]
    return res.certificate()


def edited(cert, edit):
    data = json.loads(json.dumps(cert))
    edit(data)
    return data


def bigger_exponent(d):
    d["functions"]["V"]["m"].append([[10**7, 0], "1"])


def bigger_degree(d):
    d["functions"]["V"]["m"].append([[40, 40], "1"])


def many_terms(d):
    d["functions"]["V"]["m"] = [[[0, 0], "1"]] * (schema.MAX_TERMS + 1)


def many_claims(d):
    d["conditions"] = d["conditions"] * (schema.MAX_CLAIMS // 2 + 1)


def big_gram(d):
    proof = d["conditions"][0]["proof"]
    n = schema.MAX_GRAM + 1
    proof["sos"]["basis"] = [[i % 60, 0] for i in range(n)]
    proof["sos"]["gram"] = [["0"] * 2 for _ in range(n)]


@pytest.mark.parametrize("edit,field,accepted", [
    (bigger_exponent, "certificate.functions.V.m[2][0][0]: exponent 10000000",
     f"accepted: 0 to {schema.MAX_EXPONENT}"),
    (bigger_degree, "certificate.functions.V.m[2][0]: monomial degree 80",
     f"accepted: 0 to {schema.MAX_DEGREE}"),
    (many_terms, "certificate.functions.V.m: ", f"accepted: at most {schema.MAX_TERMS}"),
    (many_claims, "certificate.conditions: ", f"accepted: at most {schema.MAX_CLAIMS}"),
    (big_gram, "certificate.conditions[0].proof.sos.basis: 401 basis monomials",
     f"accepted: at most {schema.MAX_GRAM}"),
])
def test_a_size_beyond_its_limit_is_refused_naming_the_field(cert, edit, field, accepted):
    ver = verify_data(edited(cert, edit), standalone=True)
    assert not ver.ok and not ver.checks
    line = next(e for e in ver.errors if field in e)
    assert "out of range" in line and accepted in line and "\n" not in line


def test_the_limits_leave_the_hopper_room():
    """The paper law's certificate (exponents and degrees 4, 27 terms, 672 claims, Gram
    side 11) is far inside every limit."""
    assert min(schema.MAX_EXPONENT, schema.MAX_DEGREE) >= 16
    assert schema.MAX_TERMS >= 1000 and schema.MAX_CLAIMS >= 10_000 and schema.MAX_GRAM >= 100


def test_the_command_refuses_a_huge_exponent_with_exit_1(capsys, tmp_path, cert):
    path = tmp_path / "big.json"
    path.write_text(json.dumps(edited(cert, bigger_exponent)))
    code, out, _ = run(capsys, "verify", "--standalone", str(path))
    assert code == 1
    assert "NOT VERIFIED: certificate.functions.V.m[2][0][0]: exponent 10000000 is out of " \
        f"range (accepted: 0 to {schema.MAX_EXPONENT})" in out
