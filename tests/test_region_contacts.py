"""Leg statuses of the hopper's enclosure: the monotonicity proof of a leg that stays in
contact (certify.region.contacts.stays_positive)."""

import pytest

pytest.importorskip("flint")

from region_helpers import symhop_region  # noqa: E402


@pytest.fixture(scope="module")
def tapes():
    from certify.region.contact_map import contact_tapes

    return contact_tapes(symhop_region())[0]


def _apriori(tp, contact, x0, h):
    from flint import arb

    from certify.region.taylor import a_priori

    b = a_priori(tp.field(contact).f, x0, tp.params, arb(h))
    assert b is not None
    return b


def _set(z, zdot, tilt=1e-6):
    from certify.region.intervals import ball_of

    return [ball_of(z - 1e-7, z + 1e-7), ball_of(-tilt, tilt), ball_of(-tilt, tilt),
            ball_of(zdot - 0.01, zdot + 0.01), ball_of(-1e-3, 1e-3), ball_of(-1e-3, 1e-3)]


def test_a_leg_just_down_is_proven_to_stay_compressed(tapes):
    """All four legs 3e-6 m into the ground, falling at 7 m/s: the lift-off guard's
    margin (~u_eps) is too small to be proven on the step's a priori box, but it is
    proven by monotonicity (every leg compresses under every possible mode's flow)."""
    from certify.region.contacts import stays_positive, value

    contact = frozenset(tapes.legs)
    x0 = _set(0.5 - 3e-6, -7.0)
    box = _apriori(tapes, contact, x0, 1e-4)
    leg = tapes.legs[0]
    g = tapes.guard(contact, leg)[0]
    assert value(g, x0, tapes.params) > 0
    assert not value(g, box, tapes.params) > 0  # the set-wide check alone fails
    assert stays_positive(tapes, leg, [contact], x0, box)
    # with the other legs possibly still in the air (every mode's law and flow)
    modes = [contact - {other} for other in tapes.legs[1:]] + [contact]
    assert stays_positive(tapes, leg, modes, x0, box)


def test_a_leg_about_to_lift_off_is_not_proven_to_stay(tapes):
    """The same set rising at 7 m/s (the legs extend, their guards fall): not proven;
    and a start set where the guard is not positive is never proven."""
    from certify.region.contacts import stays_positive

    contact = frozenset(tapes.legs)
    x0 = _set(0.5 - 3e-6, 7.0)
    assert not stays_positive(tapes, tapes.legs[0], [contact], x0,
                              _apriori(tapes, contact, x0, 1e-4))
    x0 = _set(0.5 + 3e-6, -7.0)  # above the ground: the guard is negative at the start
    assert not stays_positive(tapes, tapes.legs[0], [contact], x0,
                              _apriori(tapes, contact, x0, 1e-4))


def test_the_problem_is_written_with_its_origin_digest_and_settings_and_read_back():
    """The touchdown section changes the enclosure, so it is stored with the problem;
    the file's problem, read back, rebuilds the model from its origin and is the same
    problem (same extracted loop, same settings)."""
    from certify.region.schema import spec_from_dict

    spec = symhop_region()
    d = spec.as_dict()
    assert d["touchdown_section"] == spec.touchdown_section > 0
    assert d["origin"]["target"] == "symhop.models.hopper:build"
    assert d["origin"]["options"] == {"controller": "symhop"}
    assert spec_from_dict(d) == spec
    del d["touchdown_section"]
    with pytest.raises(KeyError):
        spec_from_dict(d)
