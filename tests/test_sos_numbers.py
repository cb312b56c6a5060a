"""One reading of numbers: a certificate proves the model with the doubles that CasADi and
the exported C compute with, each converted exactly to a rational ("binary64 exact")."""

from __future__ import annotations

import json
import textwrap
from fractions import Fraction

import casadi as ca
from cli_run import run

from certify.sos.hybrid.casadi_poly import NUMBERS, parameter_values
from certify.sos.hybrid.system import poly_of_casadi
from certify.sos.poly.polynomial import Poly

#: E = (p3 - p1 - p2 + 1e-20) x^2 with p = 0.1, 0.2, 0.3: zero plus 1e-20 in decimals,
#: -2.7755e-17 in doubles (where the added 1e-20 does not change the sum)
MODEL = textwrap.dedent('''
    import casadi as ca
    import numpy as np

    from symhop.hybrid import HybridSystem, Mode
    from symhop.models.spec import ModelSpec, Parameter, StateDefaults


    def build():
        x, u, p = ca.SX.sym("x", 1), ca.SX.sym("u", 0), ca.SX.sym("p", 3)
        flow = ca.Function("f", [x, u, p], [-x], ["x", "u", "p"], ["xdot"])
        everywhere = ca.Function("everywhere", [x, p], [1 + 0 * x])
        energy = ca.Function("E", [x, p], [(p[2] - p[0] - p[1] + 1e-20) * x**2],
                             ["x", "p"], ["E"])
        system = HybridSystem("cancel", ("x",), (), ("p1", "p2", "p3"),
                              modes=(Mode("m", flow, (everywhere,), energy=energy),),
                              guards=(), params=np.array([0.1, 0.2, 0.3]))
        return ModelSpec("cancel", system, tuple(Parameter(n, v) for n, v in
                                                 zip(("p1", "p2", "p3"), (0.1, 0.2, 0.3))),
                         StateDefaults(("x",), (1.0,)), polynomial=True)
''')


def test_a_parameter_is_the_exact_rational_of_its_double():
    assert parameter_values([0.1, 9.81]) == [Fraction(0.1), Fraction(9.81)]
    assert Fraction(0.1) != Fraction(1, 10)
    x, p = ca.SX.sym("x", 1), ca.SX.sym("p", 3)
    e = poly_of_casadi((p[2] - p[0] - p[1] + 1e-20) * x[0] ** 2, x, p, [0.1, 0.2, 0.3])
    want = Fraction(0.3) - Fraction(0.1) - Fraction(0.2) + Fraction(1e-20)
    assert e == Poly(1, {(2,): want}) and want < 0
    assert float(Fraction(0.3) - Fraction(0.1) - Fraction(0.2)) == 0.3 - 0.1 - 0.2


def test_a_sum_that_is_zero_in_decimals_and_negative_in_doubles_is_not_certified(
        capsys, tmp_path):
    """The model's own CasADi energy at x = 1 is -2.78e-17: positivity E is refuted, and
    the certificate says how it read its numbers; verify checks that it says so."""
    model = tmp_path / "cancel.py"
    model.write_text(MODEL)
    out_file = tmp_path / "cancel_cert.json"
    target = f"{model}:build"
    code, out, _ = run(capsys, "certify", "--model", target, "--out", str(out_file))
    assert code == 0, out
    assert "positivity:E:m: refuted" in out, out
    data = json.loads(out_file.read_text())
    assert data["numbers"] == NUMBERS == "binary64 exact"
    pos = next(r for r in data["conditions"] if r["id"] == "positivity:E:m")
    assert pos["status"] == "refuted"
    code, out, _ = run(capsys, "verify", "--trust-model", str(out_file))
    assert code == 0 and out.startswith("verified: refuted 2"), out
    data["numbers"] = "decimal"
    out_file.write_text(json.dumps(data))
    code, out, _ = run(capsys, "verify", "--trust-model", str(out_file))
    assert code == 1 and "certificate.numbers: expected one of binary64 exact" in out, out
