"""Values computed from parameters only must be, read exactly, what CasADi's doubles give:
else the extracted polynomial is another function than the model's (refused), and a Gram
bomb is rejected by the cheap identity before any expensive cone test."""

from __future__ import annotations

import json
import textwrap
import time
from fractions import Fraction
from pathlib import Path

import casadi as ca
import pytest
from cli_run import run

from certify.sos.hybrid.casadi_poly import NUMBERS_READING
from certify.sos.hybrid.system import poly_of_casadi
from certify.sos.poly.polynomial import Poly

ROOT = Path(__file__).resolve().parents[1]

X, P = ca.SX.sym("x", 2), ca.SX.sym("p", 3)
SQUARES = X[0] ** 2 + X[1] ** 2

#: one mode, x' = -x, energy c(p) * (x0^2 + x1^2); C is the CasADi expression of c
MODEL = textwrap.dedent('''
    import casadi as ca
    import numpy as np

    from symhop.hybrid import HybridSystem, Mode
    from symhop.models.spec import ModelSpec, Parameter, StateDefaults


    def build():
        x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 1)
        c = C
        flow = ca.Function("f", [x, u, p], [-x], ["x", "u", "p"], ["xdot"])
        everywhere = ca.Function("everywhere", [x, p], [1 + 0 * x[0]])
        energy = ca.Function("E", [x, p], [c * (x[0] ** 2 + x[1] ** 2)], ["x", "p"], ["E"])
        system = HybridSystem("nm", ("a1", "a2"), (), ("q",),
                              modes=(Mode("m", flow, (everywhere,), energy=energy),),
                              guards=(), params=np.array([Q]))
        return ModelSpec("nm", system, (Parameter("q", Q),),
                         StateDefaults(("a1", "a2"), (1.0, 0.0)), polynomial=True)
''')


def _model(tmp_path, c: str, q: str) -> str:
    path = tmp_path / "nm.py"
    path.write_text(MODEL.replace("C\n", c + "\n").replace("Q", q))
    return f"{path}:build"


def _refused(c, values, needle):
    with pytest.raises(ValueError, match=needle) as err:
        poly_of_casadi(c * SQUARES, X, P, values, "function 'E'")
    assert "function 'E'" in str(err.value) and "refused" in str(err.value)


def test_log_of_a_negative_parameter_is_refused_not_read_as_a_complex_number():
    # CasADi: log(-1) = nan, so E is NaN everywhere; sympy: exp(log(-1)) = exp(i pi) = -1
    assert ca.Function("c", [P], [ca.exp(ca.log(P[0]))])([-1.0, 0, 0]).is_regular() is False
    _refused(ca.exp(ca.log(P[0])) + 2, [-1.0, 0.0, 0.0], "OP_LOG .* nan in CasADi")


def test_a_negative_zero_read_by_copysign_or_atan2_is_refused():
    # IEEE: copysign(1, -0.0) = -1 and atan2(-0.0, -1) = -pi; the rational 0 has no sign
    assert float(ca.Function("c", [P], [ca.copysign(1, P[0])])([-0.0, 0, 0])) == -1.0
    _refused(ca.copysign(1, P[0]), [-0.0, 0.0, 0.0], "OP_COPYSIGN .*-0.0")
    _refused(ca.atan2(P[0], P[1]) / ca.atan2(P[2], P[1]), [-0.0, -1.0, 0.0], "OP_ATAN2 .*-0.0")


def test_rounding_that_changes_a_sign_is_refused():
    # (1e16 + 1) - 1e16 - 1/2: +1/2 exactly, -0.5 in doubles (1e16 + 1 rounds to 1e16)
    _refused((P[0] + P[1]) - P[2] - 0.5, [1e16, 1.0, 1e16], "another sign in doubles")
    _refused(ca.if_else(P[0] + P[1] == P[2], -1, 1), [1e16, 1.0, 1e16], "OP_EQ .*another sign")


def test_parameter_values_the_doubles_agree_with_extract_as_before():
    e = poly_of_casadi((ca.exp(ca.log(P[0])) + ca.sqrt(P[1])) * SQUARES, X, P,
                       [2.0, 4.0, 0.0])
    assert e == Poly(2, {(2, 0): Fraction(4), (0, 2): Fraction(4)})
    e = poly_of_casadi(ca.copysign(1, P[0]) * SQUARES, X, P, [-2.0, 0.0, 0.0])
    assert e == Poly(2, {(2, 0): Fraction(-1), (0, 2): Fraction(-1)})
    # rounding that keeps the sign: the exact reading, as before (0.3 - 0.1 - 0.2 < 0)
    e = poly_of_casadi((P[2] - P[0] - P[1]) * X[0] ** 2, X, P, [0.1, 0.2, 0.3])
    assert e == Poly(2, {(2, 0): Fraction(0.3) - Fraction(0.1) - Fraction(0.2)})


def test_certify_refuses_a_copysign_of_minus_zero_with_one_line(capsys, tmp_path):
    target = _model(tmp_path, "ca.copysign(1, p[0])", "-0.0")
    out_file = tmp_path / "cert.json"
    code, out, err = run(capsys, "certify", "--model", target, "--no-cache", "--jobs", "1",
                         "--out", str(out_file))
    assert code == 2 and "certified" not in out
    assert "OP_COPYSIGN" in err and len(err.strip().splitlines()) == 1
    assert not out_file.exists()


def test_the_psd_work_bound_leaves_room_for_the_paper_certificate_and_stops_a_bomb():
    from certify.sos.exact.gram import MAX_PSD_WORK, psd_work
    from certify.sos.poly.polynomial import to_fraction

    paper = json.loads((ROOT / "reports" / "certificate_paper_sos.json").read_text())
    grams = [r["proof"]["sos"]["gram"] for r in paper["conditions"]
             if isinstance(r.get("proof"), dict) and r["proof"].get("sos", {}).get("gram")]
    largest = max(psd_work([[to_fraction(v) for v in row] for row in g], MAX_PSD_WORK)
                  for g in grams)
    assert 0 < largest * 100 < MAX_PSD_WORK  # 125 814 in the committed certificate: ~800x room
    bomb = [[Fraction(10**300 + i + j) for j in range(300)] for i in range(300)]
    assert psd_work(bomb, MAX_PSD_WORK) > MAX_PSD_WORK
    # distinct denominators multiply once FLINT clears them: 40 x 40 of 10 digits is costly
    spread = [[Fraction(1, 10**9 + 40 * i + j) for j in range(40)] for i in range(40)]
    assert psd_work(spread, MAX_PSD_WORK) > MAX_PSD_WORK


def test_a_gram_bomb_is_rejected_by_the_identity_before_any_cone_test(capsys, tmp_path):
    target = _model(tmp_path, "2.0", "1.0")
    cert = tmp_path / "cert.json"
    code, out, _ = run(capsys, "certify", "--model", target, "--no-cache", "--jobs", "1",
                       "--out", str(cert))
    assert code == 0 and "positivity:E:m: certified" in out and NUMBERS_READING in out
    data = json.loads(cert.read_text())
    rec = next(r for r in data["conditions"] if r["status"] == "certified"
               and r["proof"]["sos"]["basis"])
    n = 300  # a 300 x 300 Gram of 300-digit integers: the PSD test alone would take hours
    basis = [[i, s - i] for s in range(40) for i in range(s + 1)][:n]
    big = 10**300
    rec["proof"]["sos"] = {"basis": basis, "gram": [[str(n * big if i == j else big + i + j)
                                                     for j in range(n)] for i in range(n)]}
    bomb = tmp_path / "bomb.json"
    bomb.write_text(json.dumps(data))
    start = time.process_time()
    code, out, _ = run(capsys, "verify", "--standalone", str(bomb))
    assert code == 1 and "identity fails" in out
    assert out.strip().splitlines()[-1].endswith(f"] ({NUMBERS_READING})")
    assert time.process_time() - start < 60  # seconds, not the hours of the PSD test
