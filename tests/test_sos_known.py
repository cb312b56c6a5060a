"""Known-answer tests of the SOS certifier on textbook systems.

Every "certified" below is re-checked by the exact verifier from the JSON alone, and
every expected failure is a system where the claim is false or has no certificate of
the given form, for the reason cited next to it.
"""

import json
from fractions import Fraction as F

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import Template, decide_conditions
from certify.sos.files.verify import verify_data
from certify.sos.hybrid.system import PolyGuard, PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly


def reverify(run):
    return verify_data(json.loads(json.dumps(run.certificate())), standalone=True)


def linear(a, nvars=2):
    xs = Poly.variables(nvars)
    return tuple(sum((xs[j].scale(F(str(a[i][j]))) for j in range(nvars)), Poly.zero(nvars))
                 for i in range(nvars))


# --- a polynomial system with a known SOS Lyapunov function ---------------------------------
def sostools_demo2():
    """SOSTOOLS sosdemo2 (Prajna, Papachristodoulou, Parrilo, SOSTOOLS user's guide,
    "Lyapunov function search"): x1' = -x1^3 - x1 x3^2, x2' = -x2 - x1^2 x2,
    x3' = -x3 - 3 x3/(x3^2 + 1) + 3 x1^2 x3.  The field is multiplied by x3^2 + 1 > 0,
    which keeps the sign of Vdot; the guide reports a quadratic V with x1^2, x2^2, x3^2
    terms only (about 5.5 x1^2 + 4.1 x2^2 + 1.8 x3^2)."""
    x1, x2, x3 = Poly.variables(3)
    d = x3 * x3 + 1
    f = ((-x1 ** 3 - x1 * x3 * x3) * d, (-x2 - x1 * x1 * x2) * d,
         (-x3 - x1 * 0 + 3 * x1 * x1 * x3) * d - 3 * x3)
    return PolySystem("sosdemo2", ("x1", "x2", "x3"), (PolyMode("m", f),))


def test_sostools_demo2_quadratic_lyapunov_function_is_found_and_proven():
    system = sostools_demo2()
    conds = [Condition("positivity", "V", "m", eps=F(1, 100), on_domain=False),
             Condition("decrease", "V", "m", on_domain=False)]
    run = decide_conditions(system, conds, templates={"V": Template(2, 2)})
    assert [r.status for r in run.results] == ["certified", "certified"]
    v = run.functions["V"]["m"]
    # the guide's structural answer: V >= 3 x3-weight on x1 (the x1^2 x3^2 terms of Vdot
    # are 2 (3 c - a) x1^2 x3^2 (x3^2 + 1) for V = a x1^2 + b x2^2 + c x3^2)
    assert v.coeff((2, 0, 0)) >= 3 * v.coeff((0, 0, 2)) > 0
    assert reverify(run).ok


@pytest.mark.parametrize("a,expected", [(3, "certified"), (F(299, 100), "refuted")])
def test_sostools_demo2_candidate_wrong_by_a_small_margin_fails(a, expected):
    # a = 3 c is the exact boundary derived in the docstring; a = 2.99 leaves the
    # positive term 0.02 x1^2 x3^4 that dominates far out: the claim is false there, and
    # the search (boxes growing to 1000) must find such a point, not give up undecided
    x1, x2, x3 = Poly.variables(3)
    cand = {"V": {"m": x1 * x1 * a + x2 * x2 + x3 * x3}}
    run = decide_conditions(sostools_demo2(),
                            [Condition("decrease", "V", "m", on_domain=False)], cand)
    res = run.results[0]
    assert res.status == expected, res.reason
    if expected == "refuted":
        point = [F(v) for v in res.record["counterexample"]["point"]]
        vdot = cand["V"]["m"].lie(sostools_demo2().modes[0].flow).evaluate(point)
        assert vdot > 0  # independently: V increases at the stored point
    assert reverify(run).ok


# --- a decay rate wrong by 1 % must fail, the true one must pass -------------------------
@pytest.mark.parametrize("rate,certified", [(F(55, 100), True), (F(56, 100), False)])
def test_decay_rate_of_a_damped_oscillator(rate, certified):
    """x' = y, y' = -x - y and V = x^T P x with A^T P + P A = -I, P = [[3/2, 1/2],
    [1/2, 1]] (Lyapunov equation, Khalil, Nonlinear Systems, Thm 4.6), so
    Vdot = -|x|^2 <= -V / lambda_max(P), and the best rate is exactly
    1 / lambda_max(P) = 4 / (5 + sqrt 5) = 0.5528: 0.55 holds, 0.56 is false."""
    x, y = Poly.variables(2)
    system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
    v = {"V": {"m": x * x * F(3, 2) + x * y + y * y}}
    assert (v["V"]["m"].lie(system.modes[0].flow) + x * x + y * y).is_zero()
    run = decide_conditions(system,
                            [Condition("decrease", "V", "m", rate=rate, on_domain=False)], v)
    r = run.results[0]
    assert r.passed is certified
    if not certified:
        assert r.status == "refuted"  # an exact counterexample point
    assert reverify(run).ok


# --- switched linear systems (Branicky 1998; Liberzon 2003, Sec. 1.1 and 2.1) -------------
A1 = [[-0.1, 1], [-10, -0.1]]
A2 = [[-0.1, 10], [-1, -0.1]]


def quadrant_switching(a1_on_odd_quadrants: bool) -> PolySystem:
    """A1 where x1 x2 >= 0 (quadrants 1, 3) and A2 where x1 x2 <= 0, or the reverse.

    Both A_i are Hurwitz (eigenvalues -0.1 +- i sqrt 10).  Branicky, "Multiple Lyapunov
    functions and other analysis tools for switched and hybrid systems", IEEE TAC 43(4),
    1998, and Liberzon, "Switching in Systems and Control", 2003: one of the two
    quadrant rules is unstable and the other asymptotically stable.  Which is which is
    pinned below by integration (A1 on quadrants 1, 3 is the stable one).
    """
    x1, x2 = Poly.variables(2)
    s = x1 * x2
    h1, h2 = (s, -s) if a1_on_odd_quadrants else (-s, s)
    return PolySystem("branicky", ("x1", "x2"),
                      (PolyMode("A1", linear(A1), (h1,)), PolyMode("A2", linear(A2), (h2,))),
                      (PolyGuard("A1->A2", "A1", "A2", h1), PolyGuard("A2->A1", "A2", "A1", h2)))


def simulate_norm(a1_on_odd_quadrants: bool) -> float:
    a1, a2 = np.array(A1), np.array(A2)

    def f(t, x):
        odd = x[0] * x[1] >= 0
        return (a1 if odd == a1_on_odd_quadrants else a2) @ x

    sol = solve_ivp(f, (0, 20), [1.0, 0.5], max_step=1e-2, rtol=1e-9, atol=1e-12)
    return float(np.linalg.norm(sol.y[:, -1]))


def pwq_conditions(eps=F(1, 1000)):
    conds = []
    for m in ("A1", "A2"):
        conds += [Condition("positivity", "V", m, eps=eps), Condition("decrease", "V", m, eps=eps)]
    return conds + [Condition("jump", "V", "A1", guard="A1->A2"),
                    Condition("jump", "V", "A2", guard="A2->A1")]


def test_branicky_quadrant_switching_ground_truth_by_integration():
    assert simulate_norm(True) < 1e-6      # decays
    assert simulate_norm(False) > 1e3      # grows (the step only changes how fast)


@pytest.mark.parametrize("cone", ["sos", "sdsos", "dsos"])
def test_stable_quadrant_switching_has_a_piecewise_quadratic_certificate(cone):
    run = decide_conditions(quadrant_switching(True), pwq_conditions(),
                            templates={"V": Template(2, 2)}, cone=cone)
    assert all(r.status == "certified" for r in run.results), [r.reason for r in run.results]
    v1, v2 = run.functions["V"]["A1"], run.functions["V"]["A2"]
    # continuity across both axes (the guard sets): V1 - V2 is a multiple of x1 x2
    assert (v1 - v2).support() in ([], [(1, 1)])
    assert reverify(run).ok


@pytest.mark.parametrize("degree", [2, 4, 6])
def test_unstable_quadrant_switching_is_not_certified(degree):
    # degree 6 goes through the rounding on the face too: it must not certify a false claim
    run = decide_conditions(quadrant_switching(False), pwq_conditions(),
                            templates={"V": Template(degree, 2)})
    assert not any(r.passed for r in run.results)
    assert all("not a refutation" in r.reason for r in run.results)


def test_no_common_quadratic_lyapunov_function_but_a_piecewise_one():
    """A common quadratic V for A1 and A2 would prove stability under *every* switching,
    contradicted by the unstable quadrant rule above; so none exists (the situation of
    Johansson & Rantzer, IEEE TAC 43(4), 1998, that piecewise quadratics resolve), and
    the piecewise quadratic of the stable rule is certified."""
    system = quadrant_switching(True)
    common = [Condition("positivity", "V", m, eps=F(1, 1000), on_domain=False)
              for m in ("A1", "A2")] + [Condition("decrease", "V", m, eps=F(1, 1000),
                                                  on_domain=False) for m in ("A1", "A2")]
    run = decide_conditions(system, common, templates={"V": Template(2, 2, common=True)})
    assert not any(r.passed for r in run.results)
    run = decide_conditions(system, pwq_conditions(), templates={"V": Template(2, 2)})
    assert all(r.passed for r in run.results)


def test_dsos_is_weaker_than_sos_on_a_forced_singular_gram_matrix():
    """x' = -x - 2 y^2, y' = -y - x y - 2 y^3 with V = x^2 + 2 y^2: by hand
    -Vdot = 2 (x + 2 y^2)^2 + 4 y^2, whose Gram matrix on (x, y, y^2) is forced to the
    singular [[2,0,4],[0,4,0],[4,0,8]]: SOS proves it exactly, DSOS cannot (not DD)."""
    x, y = Poly.variables(2)
    system = PolySystem("pp", ("x", "y"), (PolyMode("m", (-x - 2 * y * y,
                                                          -y - x * y - 2 * y ** 3)),))
    v = {"V": {"m": x * x + 2 * y * y}}
    assert -v["V"]["m"].lie(system.modes[0].flow) == 2 * (x + 2 * y * y) ** 2 + 4 * y * y
    cond = [Condition("decrease", "V", "m", on_domain=False)]
    assert decide_conditions(system, cond, v, cone="sos").results[0].passed
    assert decide_conditions(system, cond, v, cone="sdsos").results[0].passed
    dsos = decide_conditions(system, cond, v, cone="dsos").results[0]
    assert dsos.status == "undecided" and "DSOS" in dsos.reason


# --- the counterexample search looks where the set is, not only in [-1, 1] ------------------
@pytest.mark.parametrize("domain,center", [((4, "x^2 <= 4"), F(1999, 1000)), (None, F(500))])
def test_a_claim_false_only_far_from_the_unit_box_is_refuted(domain, center):
    """``V = (x - c)^2 - 10^-8 >= 0`` fails only within 10^-4 of ``c``: at c = 1.999 on
    the domain ``x^2 <= 4`` (the box is cut to the bounds the domain implies, [-2, 2]),
    and at c = 500 with no domain (boxes grow to 1000)."""
    (x,) = Poly.variables(1)
    dom = () if domain is None else (Poly.const(1, domain[0]) - x * x,)
    system = PolySystem("line", ("x",), (PolyMode("m", (-x,), dom),))
    v = {"V": {"m": (x - center) ** 2 - F(1, 10**8)}}
    res = decide_conditions(
        system, [Condition("positivity", "V", "m", on_domain=domain is not None)], v).results[0]
    assert res.status == "refuted", res.reason
    (point,) = [F(p) for p in res.record["counterexample"]["point"]]
    assert abs(point - center) < F(1, 10**4)


@pytest.mark.parametrize("cone", ["sos", "sdsos", "dsos"])
def test_the_piecewise_certificate_survives_degree_six(cone):
    """The same true claims with a degree-6 template (every point the solver returns is
    tried by the exact rounding, not only a clean 'optimal' one)."""
    run = decide_conditions(quadrant_switching(True), pwq_conditions(),
                            templates={"V": Template(6, 2)}, cone=cone)
    assert all(r.status == "certified" for r in run.results), [r.reason for r in run.results]
    assert reverify(run).ok


def sector_switching(c=F(1)) -> PolySystem:
    """A1 on the sector |x1| >= sqrt(c) |x2| (s = x1^2 - c x2^2 >= 0), A2 on the rest."""
    x1, x2 = Poly.variables(2)
    s = x1 * x1 - x2 * x2 * c
    return PolySystem("cone", ("x1", "x2"),
                      (PolyMode("A1", linear(A1), (s,)), PolyMode("A2", linear(A2), (-s,))),
                      (PolyGuard("A1->A2", "A1", "A2", s), PolyGuard("A2->A1", "A2", "A1", -s)))


def test_a_jump_on_a_quadric_guard_has_an_exact_witness():
    """Sectors |x1| >= |x2| and |x2| >= |x1|: the guard x1^2 - x2^2 = 0 is affine in no
    variable; its witness comes from a rational root (x1 = +-x2), so the jump claims are
    certified, not flagged vacuous for want of a point."""
    system = sector_switching()
    s = system.guard("A1->A2").function
    run = decide_conditions(system, pwq_conditions(), templates={"V": Template(2, 2)})
    jumps = [r for r in run.results if r.condition.kind == "jump"]
    assert [r.status for r in jumps] == ["certified", "certified"]
    for r in jumps:
        point = [F(v) for v in r.record["witness"]]
        assert s.evaluate(point) == 0
    assert reverify(run).ok


@pytest.mark.parametrize("cone", ["sos", "sdsos", "dsos"])
def test_sector_partition_certifies_at_degree_six_on_the_face(cone):
    """A completeness gap of the ordinary rounding: on the sectors the two jumps across the guard
    g = x1^2 - x2^2 make both jump polynomials V1 - V2 - l g and V2 - V1 - l' g SOS, so
    both vanish on x1 = +-x2 and their Gram matrices are singular at *every* feasible
    point (kernel z(t, +-t), not a set of monomials).  Rounding off that face failed in
    every cone at degree 6; rounding on it (certify/sos/exact/face_rounding.py) certifies."""
    system = sector_switching()
    run = decide_conditions(system, pwq_conditions(), templates={"V": Template(6, 2)}, cone=cone)
    assert all(r.status == "certified" for r in run.results), [r.reason for r in run.results]
    assert reverify(run).ok
    x1, x2 = Poly.variables(2)
    for r in run.results:
        if r.condition.kind != "jump":
            continue
        sos = r.record["proof"]["sos"]
        basis = [tuple(m) for m in sos["basis"]]
        gram = [[F(v) for v in row] for row in sos["gram"]]
        # the proof's Gram matrix does lie on that face: it annihilates z(1, +-1)
        for point in ((1, 1), (1, -1)):
            z = [F(point[0]) ** m[0] * F(point[1]) ** m[1] for m in basis]
            assert all(sum(q * zj for q, zj in zip(row, z)) == 0 for row in gram)


@pytest.mark.parametrize("c,cone", [(F(2), "sos"), (F(1, 3), "dsos")])
def test_the_face_of_other_sector_slopes_is_found(c, cone):
    """c = 2: the guard lines x1 = +-sqrt(2) x2 are irrational, but the kernel they span,
    z(sqrt2 t, t) +- z(-sqrt2 t, t), is rational.  c = 1/3 in DSOS: the solve leaves the
    jump Gram matrices at ~0 altogether, which only the program's scale shows as a face.
    Both certify at degree 2, so degree 6 is true too (the degree-2 proof embeds)."""
    run = decide_conditions(sector_switching(c), pwq_conditions(), templates={"V": Template(6, 2)},
                            cone=cone)
    assert all(r.status == "certified" for r in run.results), [r.reason for r in run.results]
    assert reverify(run).ok
