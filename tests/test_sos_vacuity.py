"""Vacuous claims: a proven identity that says nothing is reported vacuous, never
certified (certify/sos/claims/vacuity.py)."""

import json
from fractions import Fraction as F

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import Template, decide_conditions
from certify.sos.files.verify import verify_data
from certify.sos.hybrid.system import PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly


def test_a_zero_lyapunov_function_is_vacuous_not_certified():
    """V = 0 with eps = 0: positivity and decrease hold and say nothing."""
    x, y = Poly.variables(2)
    system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
    conds = [Condition("positivity", "V", "m", on_domain=False),
             Condition("decrease", "V", "m", on_domain=False)]
    run_ = decide_conditions(system, conds, {"V": {"m": Poly.zero(2)}})
    assert [r.status for r in run_.results] == ["vacuous", "vacuous"]
    assert all("V_m = 0 is constant" in r.reason for r in run_.results)
    data = json.loads(json.dumps(run_.certificate()))
    assert verify_data(data, standalone=True).counts() == {"vacuous": 2}
    data["conditions"][0]["status"] = "certified"
    ver = verify_data(data, standalone=True)
    assert not ver.ok and "claimed certified, but vacuous" in ver.checks[0].reason


def test_a_searched_lyapunov_function_is_never_certified_when_constant():
    """With eps = 0 the joint program admits V = 0; whatever the solver returns, a
    constant V must not come back certified."""
    x, y = Poly.variables(2)
    system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
    conds = [Condition("positivity", "V", "m", on_domain=False),
             Condition("decrease", "V", "m", on_domain=False)]
    run_ = decide_conditions(system, conds, templates={"V": Template(2, 0)})
    v = run_.functions["V"]["m"]
    for r in run_.results:
        assert (r.status == "certified") == (v.constant_value() is None)


def test_an_empty_sublevel_set_makes_a_bound_vacuous():
    """``x <= 1/2`` on ``{V <= -1}`` holds because the set is empty (V = x^2 >= 0)."""
    (x,) = Poly.variables(1)
    system = PolySystem("line", ("x",), (PolyMode("m", (-x,), (), (), (F(1, 2) - x,),
                                                  ("upper",)),))
    cond = Condition("bound", "V", "m", level=F(-1), constraint=F(1, 2) - x,
                     constraint_name="upper")
    res = decide_conditions(system, [cond], {"V": {"m": x * x}}).results[0]
    assert res.status == "vacuous" and "no point of the set was found" in res.reason
