"""C^1 Lohner steps on compiled Taylor steps (certify.region.compiled.flow.advance)
enclose float trajectories and their Jacobians over a passage, like the arb ones."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.compiled.flow import advance, compile_flow  # noqa: E402
from certify.region.flow import advance as arb_advance  # noqa: E402
from certify.region.flow import start, vectorfield  # noqa: E402

arb = flint.arb


def _vdp():
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    f = ca.vertcat(x[1], p[0] * (1 - x[0] ** 2) * x[1] - x[0])
    return vectorfield("vdp", x, p, f), ca.Function("vdp_float", [x, p], [f])


def test_a_compiled_passage_encloses_float_trajectories_and_jacobians():
    from scipy.integrate import solve_ivp

    field, ffun = _vdp()
    cf = compile_flow(field)
    c, r = np.array([2.0, 0.0]), 1e-3
    box = [arb(float(v)).union(arb(float(v - r))).union(arb(float(v + r))) for v in c]
    params = [arb(1.0)]
    enc, t, times, encs = start(box), 0.0, [], []
    while t < 1.0:
        adv = advance(cf, enc, params, 0.1, 12)
        t += float(adv.h.mid())
        enc = adv.end()
        times.append(t)
        encs.append(enc)
    rhs = lambda _t, x: np.asarray(ffun(x, 1.0)).ravel()  # noqa: E731
    rng = np.random.default_rng(3)
    for x0 in [c - r, c + r, *rng.uniform(c - r, c + r, (6, 2))]:
        sol = solve_ivp(rhs, (0, times[-1]), x0, t_eval=times, rtol=1e-12, atol=1e-13,
                        method="DOP853")
        for k, e in enumerate(encs):
            for i in range(2):
                assert e.box[i].lower() - 1e-9 <= sol.y[i, k] <= e.box[i].upper() + 1e-9
    # the Jacobian enclosure contains forward differences of the flow at the end
    jac = encs[-1].jac
    eps = 1e-6
    x0 = rng.uniform(c - r, c + r)
    end = times[-1]
    base = solve_ivp(rhs, (0, end), x0, rtol=1e-12, atol=1e-13, method="DOP853").y[:, -1]
    for j in range(2):
        moved = solve_ivp(rhs, (0, end), x0 + eps * np.eye(2)[j], rtol=1e-12, atol=1e-13,
                          method="DOP853").y[:, -1]
        col = (moved - base) / eps
        for i in range(2):
            assert jac[i, j].lower() - 1e-4 <= col[i] <= jac[i, j].upper() + 1e-4


def test_a_compiled_lohner_step_agrees_with_the_arb_step_and_is_not_wider():
    field, _ = _vdp()
    cf = compile_flow(field)
    box = [arb(2.0, 1e-4), arb(0.0, 1e-4)]
    params = [arb(1.0)]
    a = arb_advance(field, start(box), params, 0.1, 12)
    c = advance(cf, start(box), params, float(a.h.mid()), 12)
    assert c.h == a.h
    ea, ec = a.end(), c.end()
    for u, v in zip(ea.box, ec.box):
        assert u.overlaps(v)
        assert float(v.rad()) <= 1.01 * float(u.rad()) + 1e-15
    # times reaching a rounding below 0 (an arb ball of [0, h]) are cut to the step
    s = arb(0).union(c.h)
    box_s, _ = c.at(s)
    assert all(b.is_finite() for b in box_s)


def test_a_set_whose_centre_is_outside_its_box_is_stepped_from_their_union_as_in_arb():
    from dataclasses import replace

    field, _ = _vdp()
    cf = compile_flow(field)
    enc = start([arb(2.0, 1e-4), arb(0.0, 1e-4)])
    moved = replace(enc, box=(arb(2.0005, 1e-4), arb(0.0, 1e-4)))  # the centre 2.0 is outside
    params = [arb(1.0)]
    c = advance(cf, moved, params, 0.05, 12)
    a = arb_advance(field, moved, params, float(c.h.mid()), 12)
    # the variational step's a priori enclosure covers the centre's point and the box
    first = c.box_step.at(arb(0))
    assert first[0].contains(arb(2.0)) and first[0].contains(arb(2.0005, 1e-4))
    assert all(u.overlaps(v) for u, v in zip(a.end().box, c.end().box))
