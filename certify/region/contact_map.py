"""The return map of a system with named unilateral contacts enclosed over a box, contact
events included (the hopper's apex map is the example).

The problem is a :class:`ContactRegion`: the model's extracted closed loop
(:func:`.binding.contact_loop`, read against the contact physics the model supplies),
its return section (a state ``x_j = value`` crossed in a direction in the mode with no
contact; the chart is every other state) and the parts of
:class:`symhop.models.contacts.ContactRegionParts` (the physics, the flight section
just before the first contact, the default settings).  The hopper's: the apex
``zdot = 0`` falling in flight, chart ``(z, theta, phi, thetadot, phidot)``; from the
box the set falls (flight), the legs touch down, the body is in stance, the legs lift
off, and the set rises to the next apex.

The contact sequence is not assumed.  Each contact carries a status proven on the set:
``air`` (its touchdown guard, for a hopper's leg ``z_i - z0 > 0``, on the step's
enclosure), ``touching`` (some points may have touched, others not), ``contact`` (the
lift-off guard ``c_i > 0`` under every possible mode's law), ``leaving``, ``left`` (in
the air after lift-off; the touchdown guard is re-checked on every later enclosure, so
no contact is made twice).  While every status is certain the mode is known and the
step is a C^1 Taylor step of that mode's smooth flow (:mod:`certify.region.flow`).  A
step in which a contact may change is a window step: the flow is any of the possible
modes' flows, so the set and its Jacobian are advanced by the first-order inclusion

    x(t+h) in x(t) + h hull_m f_m(B),
    V(t+h) in V(t) + h hull_m Df_m(B) V_B + sum_i [0, 1] (S_i - I) V_B,

with ``B``, ``V_B`` a priori enclosures over the step and ``S_i`` the saltation
matrix ``I + (f_after - f_before) grad g_i^T / (grad g_i . f_before)`` of contact
``i``'s event over all mode pairs it can separate (the law depends on the contact set,
so ``f`` jumps slightly at a contact event).  In the window the crossing is proven
transversal for every possible mode (the touchdown guard falling in the air and the
lift-off guard rising in contact while touching down; the opposite signs while lifting
off), so each point changes the contact once, and the window ends when the end
enclosure proves every point is across.  Every ordering of the contacts' events is
covered, including the simultaneous touchdown of the hopper's level gait.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Mapping, Sequence

from .binding import BindingError, ContactLoop, contact_loop, origin_of
from .contacts import (
    AIR,
    CONTACT,
    LEAVING,
    LEFT,
    WINDOW,
    ContactTapes,
    enter_windows,
    first_unproven,
    step_bad,
    unproven_legs,
    window_length,
)
from .crossing import CrossingError, Section, cross, section
from .flow import Enclosure, advance
from .spec import BoxImage, Settings

__all__ = ["ContactRegion", "contact_tapes", "enclose_contact_box", "flight_section"]


def _parts(spec: Any) -> Any:
    """The model's :class:`symhop.models.contacts.ContactRegionParts`, or
    :class:`.binding.BindingError` naming why the model has none."""
    from symhop.models.spec import ModelError

    try:
        parts = spec.contact_region()
    except ModelError as exc:
        raise BindingError(f"--certify-region: {exc}") from None
    if parts is None:
        raise BindingError(f"--certify-region: model {spec.name!r} supplies no contact "
                           "region parts (symhop.models.contacts.ContactRegionParts)")
    return parts


def _section_of(spec: Any) -> Any:
    """The model's return section, checked to be one the proof crosses: a state's value,
    eliminated by the chart, counted in the one mode without contact."""
    sec = spec.section
    where = f"--certify-region: model {spec.name!r}"
    if sec is None:
        raise BindingError(f"{where} defines no return-map section")
    if sec.eliminate not in (None, sec.state):
        raise BindingError(f"{where}: the chart must eliminate the section's state "
                           f"{sec.state!r}, not {sec.eliminate!r}")
    free = {m.name for m in spec.system.modes if not m.contact}
    if set(sec.modes or (m.name for m in spec.system.modes)) != free:
        raise BindingError(f"{where}: the contact proof crosses the section in the mode "
                           f"without contact ({', '.join(sorted(free))}), the section is "
                           f"counted in {', '.join(sec.modes or ('every mode',))}")
    return sec


@dataclass(frozen=True)
class ContactRegion:
    """A contact system's extracted closed loop (:class:`.binding.ContactLoop`, the
    functions the proof uses), its readable origin (canonical JSON,
    :func:`.binding.origin_of`), the model's section and state names, its region parts
    (:class:`symhop.models.contacts.ContactRegionParts`) and the enclosure settings.
    :meth:`of` builds it from a model spec's own functions (the settings default to
    the parts')."""

    loop: ContactLoop
    origin: str
    parts: Any  # ContactRegionParts (plain data and module-level functions: it pickles)
    section: Any  # symhop.models.parts.ReturnSection
    states: tuple[str, ...]
    settings: Settings
    window_step: float  # [s] longest window (contact change) step
    #: the enclosures first cross the flight section just before the first contact
    #: (:func:`flight_section` at this offset, every contact still released) and restart
    #: from its box; 0: no such section
    touchdown_section: float
    kind: str = "contact"

    @classmethod
    def of(cls, spec: Any, backend: str = "arb", **settings: Any) -> "ContactRegion":
        """The region problem of the model spec ``spec``: its own functions and
        parameters (:func:`.binding.contact_loop` against the physics its
        :meth:`~symhop.models.spec.ModelSpec.contact_region` parts give), never a law
        rebuilt by name; ``settings`` override the parts' defaults (``backend`` their
        :class:`~certify.region.spec.Settings`' backend)."""
        parts = _parts(spec)
        sec = _section_of(spec)
        loop = contact_loop(spec.system, parts.physics(parts.variant))
        default = {"settings": Settings(parts.order, parts.h0, parts.tol, backend),
                   "window_step": parts.window_step,
                   "touchdown_section": parts.touchdown_section}
        out = cls(loop, origin_of(spec), parts, sec, tuple(spec.system.state_names),
                  **{**default, **settings})
        if out.touchdown_section > 0 and parts.flight_section is None:
            raise BindingError(f"--certify-region: model {spec.name!r} supplies no flight "
                               "section, so touchdown_section must be 0")
        return out

    @property
    def eliminated(self) -> int:
        """The index of the state the chart leaves out (the section's)."""
        return self.states.index(self.section.state)

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(s for i, s in enumerate(self.states) if i != self.eliminated)

    @property
    def digest(self) -> str:
        return self.loop.digest

    def drops(self, r: float,
              values: Mapping[str, float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """``(lower, upper)`` in the chart of the model's family of starting sets with
        the initial-state builder's ``values`` and its axes in ``[-r, r]``
        (:attr:`symhop.models.contacts.ContactRegionParts.drops`; the hopper's level
        drops from ``{"height": h}``); ``ValueError`` when the model has none or its
        states are not on the return section."""
        if self.parts.drops is None:
            raise ValueError("--region-drops: the model supplies no family of starting "
                             "sets (ContactRegionParts.drops)")
        gone, sec = self.eliminated, self.section
        out = []
        for x in self.parts.drops(r, values):
            x = [float(v) for v in x]
            if len(x) != len(self.states) or x[gone] != sec.value:
                raise ValueError(f"--region-drops: the starting states {x} are not on the "
                                 f"return section ({sec.title})")
            out.append(tuple(v for i, v in enumerate(x) if i != gone))
        if len(out) != 2:
            raise ValueError("--region-drops: the model's drops give (lower, upper), got "
                             f"{len(out)} states")
        return out[0], out[1]

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "origin": json.loads(self.origin), "digest": self.digest,
                "kinematics": self.loop.kinematics, "window_step": self.window_step,
                "touchdown_section": self.touchdown_section,
                **self.settings.as_dict()}


@lru_cache(maxsize=4)
def contact_tapes(spec: ContactRegion) -> tuple[ContactTapes, Section]:
    """The tapes of ``spec``'s extracted loop and its return section (the model's
    contact physics gives the symbols and the contact structure; every function of the
    closed loop is the loop's)."""
    from flint import arb

    phys = spec.parts.physics(spec.loop.kinematics)
    tapes = ContactTapes(phys.x, phys.p, phys.model, spec.loop,
                         [arb(float(v)) for v in spec.loop.params], phys.contacts, phys.jump,
                         spec.settings.backend)
    flight = tapes.flow_expr(frozenset())
    sec = spec.section
    g = phys.x[spec.eliminated]
    if sec.value != 0:
        g = g - sec.value
    if sec.direction == "rising":  # cross() follows g downwards
        g = -g
    name = re.sub(r"\W", "_", sec.name or "section")
    return tapes, section(name, phys.x, phys.p, g, flight)


@lru_cache(maxsize=4)
def flight_section(spec: ContactRegion) -> Section:
    """The model's flight section just before the first contact at
    ``spec.touchdown_section`` (the hopper's ``z - z0 - touchdown_section = 0``),
    crossed falling."""
    tapes, _ = contact_tapes(spec)
    phys = spec.parts.physics(spec.loop.kinematics)
    if spec.parts.flight_section is None:
        raise CrossingError("the model supplies no flight section (touchdown_section "
                            "must be 0)")
    g = spec.parts.flight_section(phys, spec.touchdown_section)
    return section("touchdown", phys.x, phys.p, g, tapes.flow_expr(frozenset()))


def _to_flight_section(spec: ContactRegion, tp: ContactTapes,
                       enc: Enclosure) -> tuple[Enclosure, Any, Any]:
    """The set's crossing of :func:`flight_section` as a new starting box, the
    crossing time and the crossing map's derivative (full state).

    For the hopper every point is at the same height there, so a spread of apex
    heights becomes a small spread of vertical speeds (``g dz / |zdot|``, 4e-6 for
    ``dz = 3e-6``) instead of a spread of phases: from the apex at one time, the points
    touch down at different instants and the stance carries that phase spread
    (``zdot`` +-1.2e-4 at mid-stance for ``dz = 3e-6``), from which the enclosure makes
    attitude widths that the true set does not have (the level set stays level).  The
    image is the crossing of a transversal section (:func:`.crossing.cross`, every leg
    proven in the air up to it), so the return map is the composition of this crossing
    and the map from its box, and its derivative the product of the two enclosed
    derivatives."""
    from .flow import start

    s = spec.settings
    stay = [tp.guard(frozenset(), leg)[0] for leg in tp.legs]
    c = cross(tp.field(frozenset()), flight_section(spec), enc, tp.params, h=s.h0,
              order=s.order, tol=s.tol, stay=stay)
    out = start(list(c.image))
    if unproven_legs(tp, {leg: AIR for leg in tp.legs}, [frozenset()], out.box):
        raise CrossingError("a leg is not in the air at the touchdown section")
    return out, c.time, c.dp


def enclose_contact_box(spec: ContactRegion, box: Sequence[Any], *,
                        derivative: bool = True) -> BoxImage:
    """Enclose the return map and its derivative over ``box`` (the chart's coordinates,
    :attr:`ContactRegion.coordinates`; the hopper's ``z, theta, phi, thetadot,
    phidot`` at the apex); raises :class:`CrossingError` with the proof step that
    failed.

    ``derivative=False``: a C^0 enclosure of the image only (its ``dp`` is ``None``).
    The set is re-wrapped into its box before and after every touchdown-window step
    (the box is a new starting set that holds every point of the old one), so the
    window's wide Jacobian enclosure is not multiplied through the stance after it:
    at half-width 1e-4 of the hopper's level drops the image is 1.2e-6 wide in ``z``
    instead of 4.5e-6 (a Lohner QR wrap of the parallelepiped measured 4.5e-6 too).  Around the
    lift-off windows the Lohner form is kept (:func:`_rewrap`).

    With ``spec.touchdown_section > 0`` the set first crosses a flight section just
    above the ground and restarts from its box (:func:`_to_flight_section`)."""
    from flint import arb, arb_mat

    from .flow import start
    from .window import window_step

    tp, apex = contact_tapes(spec)
    s = spec.settings
    gone, sec = spec.eliminated, spec.section
    enc = start([*box[:gone], arb(sec.value), *box[gone:]])
    status = {leg: AIR for leg in tp.legs}
    if unproven_legs(tp, status, [frozenset()], enc.box):
        raise CrossingError(f"a leg is not in the air at the {sec.title}")
    before, dp1 = arb(0), None
    if spec.touchdown_section > 0:
        enc, before, dp1 = _to_flight_section(spec, tp, enc)
    h, hw = s.h0, spec.window_step
    fresh: frozenset[str] = frozenset()
    for _ in range(20000):
        if all(st == LEFT for st in status.values()):
            c = _to_apex(tp, apex, enc, s, h)
            keep = [i for i in range(len(spec.states)) if i != gone]
            # chain rule: DP(x) = DP2(P1(x)) DP1(x), with P1(x) in the section's box
            full = c.dp if dp1 is None else c.dp * dp1
            dp = arb_mat([[full[i, j] for j in keep] for i in keep]) if derivative else None
            return BoxImage(tuple(c.image[i] for i in keep), dp, before + c.time)
        if any(st in WINDOW for st in status.values()):
            enc = _rewrap(enc, status, derivative)
            try:
                enc, status = window_step(tp, enc, status, hw, fresh)
            except CrossingError:
                if hw < 1e-8:
                    raise
                # a shorter step has a tighter a priori box: a leg that has just touched
                # down is then proven to stay compressed (not sent into a lift-off window)
                hw *= 0.25
                continue
            fresh = frozenset()
            enc = _rewrap(enc, status, derivative)
            continue
        contact = frozenset(leg for leg, st in status.items() if st == CONTACT)
        adv = advance(tp.field(contact), enc, tp.params, h, s.order)
        if not step_bad(tp, status, contact, adv):
            enc = adv.end()
            h = _grow(adv, s, h)
            continue
        s_lo = first_unproven(adv, tp, status, contact)
        if s_lo > 1e-9:
            enc = advance(tp.field(contact), enc, tp.params, s_lo, s.order).end()
        # the legs whose guard may reach zero in the next instants enter a window; its
        # steps last about the time the set takes to cross (spread of the guard over
        # the set / its rate), so that a window is usually one step
        hw = window_length(tp, status, contact, enc, spec.window_step)
        bad = unproven_legs(tp, status, [contact], enc.box) if s_lo <= 1e-9 else []
        if bad:  # g > 0 holds for every point now (proven by the step that led here),
            # but not on this wider box: the legs' windows start here, fresh
            status, fresh = enter_windows(status, bad), frozenset(bad)
            continue
        nxt = advance(tp.field(contact), enc, tp.params, hw, s.order)
        bad = step_bad(tp, status, contact, nxt)
        status, fresh = enter_windows(status, bad), frozenset(bad)
        if all(st not in WINDOW for st in status.values()):
            enc = nxt.end()
    raise CrossingError(f"too many steps before the {spec.section.title}")


def _to_apex(tp: ContactTapes, apex: Section, enc: Enclosure, s: Settings, h: float) -> Any:
    """The crossing of the return section (the hopper's apex), every leg proven in the
    air up to it."""
    stay = [tp.guard(frozenset(), leg)[0] for leg in tp.legs]
    return cross(tp.field(frozenset()), apex, enc, tp.params, h=h, order=s.order, tol=s.tol,
                 stay=stay)


def _rewrap(enc: Enclosure, status: dict[str, str], derivative: bool) -> Enclosure:
    """The C^0 enclosure's box as a new starting set while no leg is leaving or has
    left; otherwise (and for a C^1 enclosure) ``enc`` unchanged.

    At lift-off the set is spread along the flow (its points are at different phases of
    one hop): ``z`` and ``zdot`` are tightly correlated, and the box forgets that, so
    the box's points have apex heights the set's points do not.  Measured on a 5-D box
    of half-width ``1e-6`` around the fixed point: the image is ``+-2.0e-6`` wide in
    ``z`` with the box wrap at lift-off, ``+-1.2e-8`` without it (true ``+-8.6e-12``);
    the other coordinates are unchanged (``docs/certified-gait.md``)."""
    from .flow import start

    if derivative or any(st in (LEAVING, LEFT) for st in status.values()):
        return enc
    return start(list(enc.box), enc.t)


def _grow(adv: Any, s: Settings, h: float) -> float:
    from .crossing import _next_h

    return _next_h(adv, s.tol, h)
