"""Where a set enters a mode, every guard of that mode must be >= 0 (the engine fires a
guard already below zero at once): the tests of certify/region/saltation.py's entry
rules, and of the passages and windows that apply them."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.crossing import CrossingError, section  # noqa: E402
from certify.region.entry import exact_where_fired, positive_on_level  # noqa: E402
from certify.region.hybrid_map import HybridRegion, enclose_hybrid_box  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from certify.region.tape import Tape  # noqa: E402
from symhop.models import load_model  # noqa: E402

MODEL = Path(__file__).resolve().parents[1] / "bench" / "region_review" / "cascade_model.py"
X, P = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
F = ca.vertcat(1, 0)


def _box(half):
    return [flint.arb(0.5, half), flint.arb(0.5, half)]


def test_a_guard_small_where_another_fires_is_proven_positive_on_a_far_wider_box():
    """``g_e = x1 - x0 + 1e-6 (1 + x0^2)`` is ``1e-6 (1 + x0^2)`` where ``g_b = x0 - x1``
    is zero, on a box 1e-3 wide, although ``g_e`` alone ranges over +-1e-3 there."""
    gb = section("b", X, P, X[0] - X[1], F)
    ge = section("e", X, P, X[1] - X[0] + 1e-6 * (1 + X[0] ** 2), F)
    box, par = _box(1e-3), [flint.arb(0)]
    assert not ge.g(box, par)[0][0] > 0
    assert positive_on_level(ge, gb, box, par, flint.arb(0))
    below = flint.arb(-1e-3).union(flint.arb(0))  # g_b <= 0 there makes g_e larger
    assert positive_on_level(ge, gb, box, par, below)
    above = flint.arb(0).union(flint.arb(1e-3))  # g_b > 0 lets g_e go negative
    assert not positive_on_level(ge, gb, box, par, above)


def test_a_boxs_cache_answers_as_fresh_evaluations_do_with_one_evaluation_per_tape():
    """The entry checks of one box share its tapes' values: each tape runs once per
    place (the box, its centre), and every answer is the uncached one."""
    gb = section("b", X, P, X[0] - X[1], F)
    ge = section("e", X, P, X[1] - X[0] + 1e-6 * (1 + X[0] ** 2), F)
    box, par, cache = _box(1e-3), [flint.arb(0)], {}
    levels = [flint.arb(0), flint.arb(-1e-3).union(flint.arb(0)),
              flint.arb(0).union(flint.arb(1e-3))]
    for level in levels * 2:
        assert (positive_on_level(ge, gb, box, par, level, cache)
                == positive_on_level(ge, gb, box, par, level))
    # of each guard: its value and gradient at the centre, its gradient on the box
    assert {k[1] for k in cache if k != "box"} == {"c", "box"} and len(cache) == 7
    with pytest.raises(ValueError, match="one box only"):  # another box's values: refused
        positive_on_level(ge, gb, _box(1e-3), par, levels[0], cache)


def test_the_rimless_wheels_back_impact_guard_is_exactly_zero_after_its_impact():
    spec = load_model("rimless_wheel")
    guards = {g.name: g for g in spec.system.guards}
    fwd, back = guards["impact"], guards["back_impact"]
    par = [flint.arb(float(v)) for v in spec.system.params]
    assert exact_where_fired({}, Tape(back.function), [Tape(fwd.function)], par, fwd.reset)
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 4)
    late = ca.Function("late_R", [x, p], [fwd.reset(x, p) - ca.vertcat(1e-3, 0)])
    assert not exact_where_fired({}, Tape(back.function), [Tape(fwd.function)], par, late)


def test_a_landed_legs_compression_is_exactly_u_eps_where_it_touches_down():
    """The symhop law's ``tanh(c0_i / u_max)`` vanishes at touchdown, so the leg's
    lift-off guard there is ``u_eps > 0`` exactly, which no interval form proves on a
    box wider than ``u_eps``."""
    from certify.region.contact_map import ContactRegion, contact_tapes

    tp, _ = contact_tapes(ContactRegion.of(load_model("hopper", {"controller": "symhop"})))
    air, landed = frozenset({"r2"}), frozenset({"l1", "r2"})
    liftoff, touchdown = tp.guard(landed, "l1")[0], tp.guard(air, "l1")[0]
    assert exact_where_fired({}, liftoff, [touchdown], tp.params)
    assert not exact_where_fired({}, liftoff, [tp.guard(air, "r1")[0]], tp.params)


def test_a_reset_that_lands_past_a_guard_is_refused_where_the_engine_fires_it_at_once():
    from symhop.simulate import simulate

    model = load_model(f"{MODEL}:build_late_reset")
    start = np.array([0.5, 0.005, 0.0125, 0.0])
    traj = simulate(model.system, start, t_end=0.6)
    wrap = next(e for e in traj.events if e.source == "mKL")
    at_once = [e for e in traj.events if e.time == wrap.time]
    assert len(at_once) >= 2, traj.events  # the wrap and, at the same instant, k
    with pytest.raises(CrossingError, match="not proven >= 0 where the set enters"):
        problem = HybridRegion.of(model, (0.005, 0.0125, 0.0), np.eye(3))
        enclose_hybrid_box(problem, [ball_of(-1e-6, 1e-6)] * 3)


def test_the_contact_window_refuses_a_landing_it_cannot_prove(monkeypatch):
    """The contact path applies the entry rule in its windows: with the proofs that a
    landed leg is compressed withdrawn, a level drop's first touchdown is refused."""
    import certify.region.entry as entry
    from certify.region.contact_map import ContactRegion, enclose_contact_box

    monkeypatch.setattr(entry, "positive_on_level", lambda *a, **k: False)
    monkeypatch.setattr(entry, "exact_where_fired", lambda *a, **k: False)
    problem = ContactRegion.of(load_model("hopper", {"controller": "symhop"}))  # arb
    tilt = ball_of(-1e-7, 1e-7)
    box = [ball_of(3.5, 3.5), tilt, tilt, ball_of(0, 0), ball_of(0, 0)]
    with pytest.raises(CrossingError, match="not proven compressed where it touches down"):
        enclose_contact_box(problem, box, derivative=False)


def test_a_legs_compression_does_not_jump_where_two_other_legs_land_together():
    """Where l2 and r1 land at one instant, l1's lift-off guard (the law of one contact
    set and of three) changes by exactly 0: both landing legs have zero compression."""
    from certify.region.contact_map import ContactRegion, contact_tapes
    from certify.region.saltation import guard_jump

    tp, _ = contact_tapes(ContactRegion.of(load_model("hopper", {"controller": "symhop"})))
    one, three = frozenset({"l1"}), frozenset({"l1", "l2", "r1"})
    rise = guard_jump({}, tp.guard(one, "l1")[0], tp.guard(three, "l1")[0])
    assert rise is not None  # the two laws differ ...
    landing = [tp.guard(one, "l2")[0], tp.guard(one, "r1")[0]]
    assert exact_where_fired({}, rise, landing, tp.params)  # ... but not where both land
    assert not exact_where_fired({}, rise, landing[:1], tp.params)
