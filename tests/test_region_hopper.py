"""The hopper's rigorous apex map on a tiny box (slow: ~3 min; run by the report)."""

from __future__ import annotations

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from region_helpers import symhop_region  # noqa: E402


@pytest.mark.slow
def test_tiny_box_encloses_the_float_fixed_point_and_period():
    from certify.orbit.model import analyse_model
    from certify.region.contact_map import enclose_contact_box
    from certify.region.intervals import ball_of
    from symhop.models import load_model

    g = analyse_model(load_model("hopper", {"controller": "symhop"}), check_fd=False,
                     check_step=False, certify=False)
    y, w = np.asarray(g.full.y, dtype=float), 1e-7
    res = enclose_contact_box(symhop_region(), [ball_of(v - w, v + w) for v in y])
    # the exact map sends the box near itself (a fixed point of the float engine)
    for img, v in zip(res.image, y):
        assert img.contains(flint.arb(v))
    assert res.time.contains(flint.arb(g.full.period))
    a = np.asarray(g.full.jacobian, dtype=float)
    for i in range(5):
        for j in range(5):
            assert res.dp[i, j].contains(flint.arb(float(a[i, j])))


@pytest.mark.slow
def test_a_tiny_box_around_the_gait_is_certified_and_verifies():
    from certify.orbit.model import analyse_model
    from certify.region import certify_region, verify_region
    from certify.region.certificate import norm_matrix
    from symhop.models import load_model

    g = analyse_model(load_model("hopper", {"controller": "symhop"}), check_fd=False,
                     check_step=False, certify=False)
    y, w = np.asarray(g.full.y, dtype=float), 1e-8
    res = certify_region(symhop_region(), list(y - w), list(y + w), [1] * 5,
                         norm_matrix(np.asarray(g.full.jacobian, dtype=float)), workers=1,
                         progress=False)
    assert res.certified, res.reason
    assert res.contraction < 0.05
    assert verify_region(res.as_dict(), workers=1, progress=False)[0]


@pytest.mark.slow
@pytest.mark.parametrize("lo, hi", [(-1e-4, 1e-4), (-3e-4, -2.25e-4)])
def test_c0_image_of_a_drop_tile_holds_simulated_returns(lo, hi):
    """Regression for the C^0 enclosure (re-wrapped at every touchdown window): the first
    return of random level drops in the tile, simulated by the float engine, lies in the
    enclosure, and the enclosure is far tighter than the C^1 one (4.5e-6 in z).  The
    tilted tile lands its legs apart: a leg in the air joins another leg's window
    (it failed with 'contact status is not proven during another leg's contact
    change' before)."""
    from certify.region.contact_map import enclose_contact_box
    from certify.region.intervals import ball_of
    from symhop.hopper import build_hopper, make_controller
    from symhop.hopper.analysis import apex_observer
    from symhop.simulate import simulate

    res = enclose_contact_box(symhop_region(), [ball_of(3.5, 3.5), ball_of(lo, hi),
                                               ball_of(lo, hi), ball_of(0.0, 0.0),
                                               ball_of(0.0, 0.0)], derivative=False)
    assert res.dp is None and float(res.image[0].rad()) < 2e-6
    hopper = build_hopper(controller=make_controller("symhop"))
    rng = np.random.default_rng(3)
    for th, ph in rng.uniform(lo, hi, size=(12, 2)):
        traj = simulate(hopper.system, np.array([3.5, th, ph, 0.0, 0.0, 0.0]), 1.9,
                        observers=(apex_observer(hopper),))
        first = next(o for o in traj.observations if o.time > 0.1)
        y = np.asarray(first.x)[[0, 1, 2, 4, 5]]
        for ball, v in zip(res.image, y):
            # the engine's own error (rtol 1e-12) is far below the enclosure's width
            assert ball.lower() - 1e-10 <= v <= ball.upper() + 1e-10, (ball, v)


@pytest.mark.slow
def test_c0_image_of_a_5d_box_keeps_the_phase_correlation_at_lift_off():
    """Regression for the lift-off wrap: the C^0 image of the 5-D box +-1e-6 around the
    fixed point was +-2.0e-6 in z when the set was re-wrapped into its box around the
    lift-off windows (the box forgets that the set's z and zdot move together along the
    hop); with the Lohner form kept there it is +-1.2e-8 (the true image: +-8.6e-12).
    Simulated first returns of random starts in the box lie in the enclosure."""
    from certify.orbit.model import analyse_model
    from certify.region.contact_map import enclose_contact_box
    from certify.region.intervals import ball_of
    from symhop.hopper import build_hopper, make_controller
    from symhop.hopper.analysis import apex_observer
    from symhop.models import load_model
    from symhop.simulate import simulate

    hopper = build_hopper(controller=make_controller("symhop"))
    g = analyse_model(load_model("hopper", {"controller": "symhop"}), check_fd=False,
                      check_step=False, certify=False)
    y, w = np.asarray(g.full.y, dtype=float), 1e-6
    res = enclose_contact_box(symhop_region(), [ball_of(v - w, v + w) for v in y],
                              derivative=False)
    assert float(res.image[0].rad()) < 1e-7
    rng = np.random.default_rng(5)
    for start in rng.uniform(y - w, y + w, size=(8, 5)):
        x0 = np.array([start[0], start[1], start[2], 0.0, start[3], start[4]])
        traj = simulate(hopper.system, x0, 1.9, observers=(apex_observer(hopper),))
        first = next(o for o in traj.observations if o.time > 0.1)
        for ball, v in zip(res.image, np.asarray(first.x)[[0, 1, 2, 4, 5]]):
            assert ball.lower() - 1e-10 <= v <= ball.upper() + 1e-10, (ball, v)


@pytest.mark.slow
def test_a_spread_of_apex_heights_makes_no_attitude_width():
    """Regression for the touchdown section: a box spread only in z (+-3e-6) around the
    fixed point maps to a level set; without the section its C^0 image was +-1e-6 to
    +-2.8e-6 in the attitude coordinates (the phase spread in the stance), with it
    +-3.6e-10 at most (docs/certified-gait.md, "Touchdown section")."""
    from flint import arb

    from certify.orbit.model import analyse_model
    from certify.region.contact_map import enclose_contact_box
    from certify.region.intervals import ball_of
    from symhop.models import load_model

    g = analyse_model(load_model("hopper", {"controller": "symhop"}), check_fd=False,
                     check_step=False, certify=False)
    y = np.asarray(g.full.y, dtype=float)
    box = [ball_of(y[0] - 3e-6, y[0] + 3e-6)] + [arb(float(v)) for v in y[1:]]
    res = enclose_contact_box(symhop_region(), box, derivative=False)
    assert max(float(v.rad()) for v in res.image[1:]) < 1e-8


@pytest.mark.slow
def test_an_off_centre_tile_of_3e_4_gets_through_its_first_return():
    """Regression for the monotone contact proof: the tile [0, 6e-4]^2 failed in its
    first return with 'leg l1: transversality of its lift-off not proven' (a leg just
    down was sent into a lift-off window); its enclosure now holds simulated returns."""
    from certify.region.contact_map import enclose_contact_box
    from certify.region.intervals import ball_of
    from symhop.hopper import build_hopper, make_controller
    from symhop.hopper.analysis import apex_observer
    from symhop.simulate import simulate

    lo, hi = 0.0, 6e-4
    res = enclose_contact_box(symhop_region(), [ball_of(3.5, 3.5), ball_of(lo, hi),
                                               ball_of(lo, hi), ball_of(0.0, 0.0),
                                               ball_of(0.0, 0.0)], derivative=False)
    hopper = build_hopper(controller=make_controller("symhop"))
    for th, ph in np.random.default_rng(7).uniform(lo, hi, size=(8, 2)):
        traj = simulate(hopper.system, np.array([3.5, th, ph, 0.0, 0.0, 0.0]), 1.9,
                        observers=(apex_observer(hopper),))
        first = next(o for o in traj.observations if o.time > 0.1)
        for ball, v in zip(res.image, np.asarray(first.x)[[0, 1, 2, 4, 5]]):
            assert ball.lower() - 1e-10 <= v <= ball.upper() + 1e-10, (ball, v)
