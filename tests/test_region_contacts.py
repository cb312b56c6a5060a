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


def test_the_contact_problem_takes_its_hopper_parts_from_the_model():
    """The chart is the spec's section (the apex, ``zdot`` eliminated), the settings and
    the flight section the model's parts; the problem pickles (it travels to workers)
    and reads back under its kind; the name of the kind before it was generic is not
    read."""
    import pickle

    from certify.region.schema import spec_from_dict
    from symhop.models import load_model

    spec = symhop_region()
    parts = load_model("hopper", {"controller": "symhop"}).contact_region()
    assert spec.kind == spec.as_dict()["kind"] == "contact"
    assert spec.coordinates == ("z", "theta", "phi", "thetadot", "phidot")
    assert spec.section.state == "zdot" and spec.section.name == "apex"
    assert (spec.settings.order, spec.settings.h0, spec.settings.tol) == (14, 0.02, 1e-15)
    assert (spec.window_step, spec.touchdown_section) == (1e-5, 0.01) == (
        parts.window_step, parts.touchdown_section)
    again = pickle.loads(pickle.dumps(spec))
    assert again == spec and hash(again) == hash(spec)
    d = spec.as_dict()
    d["kind"] = "hopper"
    with pytest.raises(ValueError, match="unknown problem kind 'hopper'"):
        spec_from_dict(d)


def test_the_level_drops_are_the_models_and_lie_on_the_section():
    spec = symhop_region()
    assert spec.drops(3e-4, {"height": 3.2}) == ((3.2, -3e-4, -3e-4, 0.0, 0.0),
                                                 (3.2, 3e-4, 3e-4, 0.0, 0.0))
    with pytest.raises(ValueError, match="not on the return section"):
        spec.drops(3e-4, {"zdot0": -1.0})  # a falling start is not an apex


def test_a_model_without_contact_parts_is_not_a_contact_problem():
    from certify.region.binding import BindingError
    from certify.region.contact_map import ContactRegion
    from symhop.models import load_model

    with pytest.raises(BindingError, match="'van_der_pol' supplies no contact region parts"):
        ContactRegion.of(load_model("van_der_pol"))


def test_the_sampled_check_watches_the_same_apex_as_the_hopper():
    """The plain-simulation check simulates with the spec's section observer, the
    hopper's apex observer (same function, modes and name)."""
    from symhop.hopper.analysis import apex_observer
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    ours, hoppers = spec.section_observer(), apex_observer(spec.the_hopper)
    assert (ours.name, ours.modes, ours.terminal) == (hoppers.name, hoppers.modes,
                                                      hoppers.terminal)
    assert ours.function.serialize() == hoppers.function.serialize()


def test_a_compiled_contact_problem_names_its_interval_code_and_reads_back():
    from certify.region.compiled.library import code_digest
    from certify.region.contact_map import ContactRegion
    from certify.region.schema import spec_from_dict
    from symhop.models import load_model

    spec = ContactRegion.of(load_model("hopper", {"controller": "symhop"}), backend="compiled")
    d = spec.as_dict()
    assert d["backend"] == "compiled" and d["interval_code"] == code_digest()
    assert spec_from_dict(d) == spec
    assert "backend" not in symhop_region().as_dict()  # arb, as before
    with pytest.raises(ValueError, match="interval code"):
        spec_from_dict(dict(d, interval_code="0" * 64))


def test_a_step_its_pieces_prove_whole_is_kept_whole(monkeypatch):
    """``step_bad``'s test of a step may fail where the 32 pieces of ``first_unproven``
    prove every leg's guard over all of it (a 5-D hopper tile off the fixed point once
    raised ``StopIteration`` there): the proven length is then the whole step."""
    from flint import arb

    import certify.region.contacts as contacts

    class Step:
        h = arb(0.125)

        def at(self, s):
            return [s], None

    asked = []
    monkeypatch.setattr(contacts, "unproven_legs",
                        lambda tp, status, modes, box: asked.append(box) or [])
    assert contacts.first_unproven(Step(), None, {}, frozenset()) == 0.125
    assert len(asked) == 32  # every piece was tested
