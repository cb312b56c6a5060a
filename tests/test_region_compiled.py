"""The compiled interval evaluator and Taylor step enclose what they claim: arb's values
(200 bits) of the same CasADi graphs at points of the box, arb's Taylor coefficients,
and float trajectories (solve_ivp, rtol 1e-12) from the box, on the hopper's stance flow
(symhop law, tanh) and on every smooth mode of the zoo."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

flint = pytest.importorskip("flint")

from region_helpers import symhop_region  # noqa: E402

from certify.region.compiled import (  # noqa: E402
    CodegenError,
    StepFailed,
    compile_field,
    compile_vectorfield,
    field_source,
    intervals_of,
)
from certify.region.flow import vectorfield  # noqa: E402
from certify.region.taylor import series_coefficients  # noqa: E402

arb = flint.arb
RNG = np.random.default_rng(7)


def _zoo_fields():
    from symhop.models.registry import REGISTRY, load_model

    out = []
    for name in REGISTRY:
        spec = load_model(name)
        s = spec.system
        x0 = np.asarray(spec.initial({}), dtype=float)
        p = np.asarray(s.param_vector(), dtype=float)
        # the hopper's 16 contact sets share their terms: flight, one leg and all four
        modes = (s.modes[0], s.modes[1], s.modes[-1]) if name == "hopper" else s.modes
        for m in modes:
            x, ps = ca.SX.sym("x", s.nx), ca.SX.sym("p", s.npar)
            tag = "".join(c if c.isalnum() else "_" for c in f"{name}_{m.name}")
            out.append((tag, vectorfield(tag, x, ps, s.closed_loop_flow(m)(x, ps)), x0, p))
    return out


def _hopper_stance():
    from certify.region.contact_map import contact_tapes
    from symhop.hopper.model import LEGS
    tapes, _ = contact_tapes(symhop_region())
    field = tapes.field(frozenset(LEGS))
    # mid-stance of a drop from 3.5 m: every leg compressed (touchdown at z0 = 0.5 m)
    x0 = np.array([0.47, 0.01, -0.01, -7.0, 0.1, -0.1])
    p = np.array([float(v.mid()) for v in tapes.params])
    return "hopper_stance", field, x0, p


FIELDS = [_hopper_stance(), *_zoo_fields()]


@pytest.fixture(scope="module", autouse=True)
def precision():
    old = flint.ctx.prec
    flint.ctx.prec = 200
    yield
    flint.ctx.prec = old


def _inside(ball, lo, hi):
    return bool(ball.lower() >= arb(lo) and ball.upper() <= arb(hi))


@pytest.mark.parametrize("tag,field,x0,p", FIELDS, ids=[f[0] for f in FIELDS])
def test_the_evaluator_contains_arbs_values_and_series_of_the_same_graph(tag, field, x0, p):
    f, ext = compile_vectorfield(field)
    pb = [arb(v) for v in p]
    for _ in range(4):
        pt = x0 + RNG.uniform(-0.05, 0.05, x0.size)
        want = field.f([arb(v) for v in pt], pb)[0]
        got = f.eval(pt, p)
        assert all(_inside(w, lo, hi) for w, (lo, hi) in zip(want, got)), tag
        # over a box: every sampled point's exact value is inside the box's enclosure
        box = np.stack([pt - 1e-3, pt + 1e-3], axis=1)
        gb = f.eval(box, p)
        for _ in range(5):
            q = RNG.uniform(box[:, 0], box[:, 1])
            vals = field.f([arb(v) for v in q], pb)[0]
            assert all(_inside(w, lo, hi) for w, (lo, hi) in zip(vals, gb)), tag
        # the width of the box enclosure is of the order of arb's (same graph, same order)
        ab = field.f([arb(float(a)).union(arb(float(b))) for a, b in box], pb)[0]
        aw = np.array([2 * float(v.rad()) for v in ab])
        assert np.all(gb[:, 1] - gb[:, 0] <= 2 * aw + 1e-12), (tag, gb[:, 1] - gb[:, 0], aw)
        # Taylor coefficients at the point (arb's Picard series are exact to 200 bits)
        order = 6
        want_c = series_coefficients(field.f, [arb(v) for v in pt], pb, order)
        got_c = f.taylor(pt, p, order)
        for k in range(order + 1):
            for j in range(f.nx):
                assert _inside(want_c[k][j], *got_c[k, j]), (tag, k, j)
    vx = np.concatenate([x0, np.eye(x0.size).ravel(order="F")])
    want = field.ext([arb(v) for v in vx], pb)[0]
    got = ext.eval(vx, p)
    assert all(_inside(w, lo, hi) for w, (lo, hi) in zip(want, got)), tag


def _float_flow(field, p):
    fn = field.f.tape.function
    return lambda t, x: np.asarray(fn(x, p)).ravel()


@pytest.mark.parametrize("tag,field,x0,p", FIELDS, ids=[f[0] for f in FIELDS])
def test_the_validated_step_contains_float_trajectories_from_the_box(tag, field, x0, p):
    from scipy.integrate import solve_ivp

    f, ext = compile_vectorfield(field)
    box = np.stack([x0 - 1e-3, x0 + 1e-3], axis=1)
    step = f.step(box, p, 0.02, 10)
    assert 0 < step.h <= 0.02
    rhs = _float_flow(field, p)
    times = np.linspace(0, step.h, 5)
    encl = [step.at(s) for s in times]
    starts = [box[:, 0], box[:, 1]] + [RNG.uniform(box[:, 0], box[:, 1]) for _ in range(6)]
    tol = 1e-9  # the float integration's own error at rtol 1e-12 is far below this
    for x in starts:
        sol = solve_ivp(rhs, (0, step.h), x, t_eval=times, rtol=1e-12, atol=1e-13,
                        method="DOP853")
        for k in range(len(times)):
            y = sol.y[:, k]
            assert np.all(encl[k][:, 0] - tol <= y) and np.all(y <= encl[k][:, 1] + tol), \
                (tag, times[k], y, encl[k])
            b = step.enclosure
            assert np.all(b[:, 0] - tol <= y) and np.all(y <= b[:, 1] + tol)
    # the variational step encloses the float Jacobian (forward differences of the flow)
    n = x0.size
    vx = np.concatenate([box, np.tile(np.eye(n).ravel(order="F"), (2, 1)).T], axis=0)
    vstep = ext.step(vx, p, step.h, 8)
    jac = vstep.at(vstep.h)[n:].reshape(n, n, 2, order="F")
    c = RNG.uniform(box[:, 0], box[:, 1])
    base = solve_ivp(rhs, (0, vstep.h), c, rtol=1e-12, atol=1e-13, method="DOP853").y[:, -1]
    eps = 1e-6
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        moved = solve_ivp(rhs, (0, vstep.h), c + e, rtol=1e-12, atol=1e-13,
                          method="DOP853").y[:, -1]
        col = (moved - base) / eps  # O(eps) from the derivative: 1e-4 is generous
        assert np.all(jac[:, j, 0] - 1e-4 <= col) and np.all(col <= jac[:, j, 1] + 1e-4), tag


def test_the_compiled_step_is_as_tight_as_the_arb_step_on_the_hopper_stance_flow():
    from certify.region.taylor import validated_step

    tag, field, x0, p = FIELDS[0]
    f, _ = compile_vectorfield(field)
    box = np.stack([x0 - 1e-4, x0 + 1e-4], axis=1)
    balls = [arb(float(a)).union(arb(float(b))) for a, b in box]
    ast = validated_step(field.f, balls, [arb(v) for v in p], 0.02, 12)
    # the compiled a priori search gets at least as far (python-flint's tanh of a ball
    # of radius 1e6 is NaN where the interval tanh is inside [-1, 1])
    assert f.step(box, p, 0.02, 12).h >= float(ast.h.mid())
    cs = f.step(box, p, float(ast.h.mid()), 12)
    assert cs.h == float(ast.h.mid())
    aw = np.array([2 * float(v.rad()) for v in ast.at(ast.h)])
    cw = np.diff(cs.at(cs.h), axis=1).ravel()
    assert np.all(cw <= 1.5 * aw + 1e-13), (cw, aw)
    # both contain the other's midpoint region: they enclose the same set
    for (lo, hi), b in zip(cs.at(cs.h), ast.at(ast.h)):
        assert b.overlaps(arb(lo).union(arb(hi)))
    # as a certify.region.taylor.Step, its enclosures are balls containing the intervals
    st = cs.as_step()
    for (lo, hi), b in zip(cs.at(cs.h), st.at(st.h)):
        assert b.lower() <= arb(lo) and b.upper() >= arb(hi)


def test_a_blow_up_is_enclosed_by_a_shortened_step_or_refused():
    x = ca.SX.sym("x", 1)
    f = compile_field(ca.Function("riccati", [x], [x * x]))
    step = f.step([1.0], (), 2.0, 12)
    assert step.h < 1.0  # the solution 1/(1 - t) blows up at t = 1
    for s in np.linspace(0, step.h, 7):
        lo, hi = step.at(s)[0]
        exact = arb(1) / (1 - arb(float(s)))
        assert arb(lo) <= exact <= arb(hi)
    with pytest.raises(StepFailed, match="no a priori enclosure"):
        f.step([1.0], (), 2.0, 12, min_h=1.5)
    # a box grown past the bound is shortened, never accepted
    short = f.step([1.0], (), 0.5, 12, max_width=1e-6)
    assert np.diff(short.enclosure[0])[0] <= 1e-6 and short.h < 1e-6
    with pytest.raises(StepFailed, match="no a priori enclosure"):
        f.step([1.0], (), 0.5, 12, max_width=1e-6, min_h=1e-3)


def test_exp_of_the_identity_field_is_enclosed_at_every_order():
    x = ca.SX.sym("x", 1)
    f = compile_field(ca.Function("grow", [x], [x]))
    for order in (1, 2, 3, 6, 15):
        step = f.step([1.0], (), 0.5, order)
        lo, hi = step.at(step.h)[0]
        assert arb(lo) <= arb(step.h).exp() <= arb(hi)


@pytest.mark.parametrize("expr,op", [
    (lambda x: ca.fabs(x), "OP_FABS"),
    (lambda x: ca.sign(x), "OP_SIGN"),
    (lambda x: ca.if_else(x > 0, x, -x), "OP_"),
    (lambda x: ca.fmax(x, 0), "OP_FMAX"),
    (lambda x: ca.tan(x), "OP_TAN"),
])
def test_non_smooth_operations_are_refused_by_name(expr, op):
    x = ca.SX.sym("x", 1)
    with pytest.raises(CodegenError, match=f"unsupported CasADi operation {op}"):
        field_source(ca.Function("bad", [x], [expr(x)]))


def test_bad_shapes_and_boxes_are_refused_by_name():
    x, y = ca.SX.sym("x", 2), ca.SX.sym("y", 1)
    with pytest.raises(CodegenError, match="the output must be dense of the size of x"):
        field_source(ca.Function("short", [x, y], [y * x[0]]))
    with pytest.raises(CodegenError, match="not a C identifier"):
        field_source(ca.Function("ok", [x], [x]), "no-dash")
    f = compile_field(ca.Function("swap", [x], [ca.vertcat(x[1], x[0])]))
    with pytest.raises(ValueError, match=r"swap: x: expected 2 intervals"):
        f.eval([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="lo <= hi"):
        f.eval([[1.0, 0.0], [0.0, 0.0]])


def test_powers_structural_zeros_and_constants_are_compiled_exactly():
    x = ca.SX.sym("x", 3)
    third = 1 / 3  # a double: the C literal must be exactly it
    f = compile_field(ca.Function("mix", [x], [ca.vertcat(x[0] ** 3 * third, 0,
                                                          x[1] ** -2 + x[2] ** 0.5)]))
    pt = [1.5, 0.7, 2.0]
    got = f.eval(pt)
    want = [arb(1.5) ** 3 * arb(third), arb(0), arb(0.7) ** -2 + arb(2.0).sqrt()]
    for w, (lo, hi) in zip(want, got):
        assert arb(lo) <= w <= arb(hi)
    assert got[1].tolist() == [0.0, 0.0]
    assert intervals_of([arb(third)])[0].tolist() == [third, third]
    assert math.isfinite(got[2][1] - got[2][0]) and got[2][1] - got[2][0] < 1e-14


def test_compiled_tapes_of_the_hoppers_guards_and_jacobian_contain_arbs_values():
    from certify.region.compiled.function import compile_tapes
    from certify.region.contact_map import contact_tapes
    from symhop.hopper.model import LEGS

    tapes, _ = contact_tapes(symhop_region())
    _, field, x0, p = FIELDS[0]
    arb_tapes = [*tapes.guard(frozenset(LEGS), "l1"), *tapes.guard(frozenset(), "r2"),
                 field.jac]
    compiled = compile_tapes([t.tape.function for t in arb_tapes])
    pb = [arb(v) for v in p]
    for ta, tc in zip(arb_tapes, compiled):
        assert tc.n_out == ta.n_out
        for _ in range(3):
            pt = x0 + RNG.uniform(-0.01, 0.01, x0.size)
            box = [arb(float(v)).union(arb(float(v + 1e-4))) for v in pt]
            got = tc(box, pb)
            for _ in range(3):
                q = [arb(float(v) + float(RNG.uniform(0, 1e-4))) for v in pt]
                q = [v if v.upper() <= b.upper() else b.upper() for v, b in zip(q, box)]
                want = ta(q, pb)
                for wo, go in zip(want, got):
                    assert all(g.contains(w) for w, g in zip(wo, go)), ta.name
    with pytest.raises(ValueError, match="expected 2 inputs"):
        compiled[0]([arb(0)] * 6)


def test_the_compiled_loops_event_tapes_contain_arbs_values_and_one_tape_holds_every_guard():
    """With the compiled backend each event's ``g`` and each domain of a loop is
    compiled, and each mode's one tape of its events' ``g`` (what a step tests) holds
    the arb value of every event's own guard, in event order."""
    from certify.region.compiled.function import CompiledTape
    from certify.region.hybrid_map import hybrid_loop
    from certify.region.system_tapes import system_tapes
    from symhop.models import load_model

    for name in ("rimless_wheel", "compass_gait"):
        loop = hybrid_loop(load_model(name))
        plain, fast = system_tapes(loop), system_tapes(loop, "compiled")
        n = len(loop.state_names)
        for m, mode in plain.modes.items():
            cm = fast.modes[m]
            assert all(isinstance(t, CompiledTape) for t in [*(ev.sec.g for ev in cm.events),
                                                             cm.guards])
            for _ in range(5):
                box = tuple(arb(float(v), 1e-6) for v in RNG.uniform(-0.5, 0.5, n))
                both = cm.guards(box, fast.params)[0]
                assert len(both) == len(mode.events)
                for ev, cev, g in zip(mode.events, cm.events, both):
                    want = ev.sec.g(list(box), plain.params)[0][0]
                    assert g.contains(want) and cev.sec.g(box, fast.params)[0][0].contains(want)
        assert all(isinstance(t, CompiledTape) for _, hs in fast.domains for t in hs)


def test_a_tuple_input_is_converted_once_while_recent_and_a_list_every_time():
    from certify.region.compiled import function as cf

    box = tuple(arb(0.1 * i, 1e-6) for i in range(4))
    first = cf._intervals(box)
    assert cf._intervals(box) is first and not first.flags.writeable
    assert np.array_equal(first, intervals_of(box))
    as_list = list(box)
    assert cf._intervals(as_list) is not cf._intervals(as_list)
    for k in range(cf._KEEP):  # pushes box out of the cache; its id stays its own
        cf._intervals((arb(k),))
    again = cf._intervals(box)
    assert again is not first and np.array_equal(again, first)
