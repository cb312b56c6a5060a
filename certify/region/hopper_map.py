"""The hopper's apex return map enclosed over a box, contact events included.

Section: the apex, ``zdot = 0`` falling, in flight; coordinates ``(z, theta, phi,
thetadot, phidot)``.  From the box the set falls (flight), the legs touch down, the
body is in stance, the legs lift off, and the set rises to the next apex.

The contact sequence is not assumed.  Each leg carries a status proven on the set:
``air`` (touchdown guard ``z_i - z0 > 0`` on the step's enclosure), ``touching``
(some points may have touched, others not), ``contact`` (lift-off guard ``c_i > 0``
under every possible mode's law), ``leaving``, ``left`` (in the air after lift-off;
``z_i - z0 > 0`` is re-checked on every later enclosure, so no leg lands twice).
While every status is certain the mode is known and the step is a C^1 Taylor step of
that mode's smooth flow (:mod:`certify.region.flow`).  A step in which a leg may
change contact is a window step: the flow is any of the possible modes' flows, so
the set and its Jacobian are advanced by the first-order inclusion

    x(t+h) in x(t) + h hull_m f_m(B),
    V(t+h) in V(t) + h hull_m Df_m(B) V_B + sum_i [0, 1] (S_i - I) V_B,

with ``B``, ``V_B`` a priori enclosures over the step and ``S_i`` the saltation
matrix ``I + (f_after - f_before) grad g_i^T / (grad g_i . f_before)`` of leg ``i``'s
event over all mode pairs it can separate (the law depends on the contact set, so
``f`` jumps slightly at a contact event).  In the window the crossing is proven
transversal for every possible mode (``d/dt (z_i - z0) < 0`` in the air and
``d/dt c_i > 0`` in contact while touching down; the opposite signs while lifting
off), so each point changes the leg's contact once, and the window ends when the end
enclosure proves every point is across.  Every ordering of the four legs' events is
covered, including the simultaneous touchdown of the level gait.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Sequence

from .binding import HopperLoop, hopper_loop, origin_of
from .contacts import (
    AIR,
    CONTACT,
    LEAVING,
    LEFT,
    WINDOW,
    ContactTapes,
    enter_windows,
    stays_positive,
    unproven_legs,
    value,
)
from .crossing import CrossingError, Section, cross, section
from .flow import Enclosure, advance
from .spec import BoxImage, Settings

__all__ = ["HopperRegion", "enclose_hopper_box", "HopperTapes"]

#: the hopper's tapes are a contact system's (the name importers know)
HopperTapes = ContactTapes

SECTION_COORDS = ("z", "theta", "phi", "thetadot", "phidot")


def _default_spec() -> Any:
    from symhop.models import load_model

    return load_model("hopper", {"controller": "symhop"})


def _default_loop() -> HopperLoop:
    return hopper_loop(_default_spec().the_hopper)


def _default_origin() -> str:
    return origin_of(_default_spec())


@dataclass(frozen=True)
class HopperRegion:
    """A hopper's extracted closed loop (:class:`.binding.HopperLoop`, the functions the
    proof uses), its readable origin (canonical JSON, :func:`.binding.origin_of`) and
    the enclosure settings.  The default is the registry's hopper with the ``symhop``
    law; :meth:`of` takes any model spec's own functions."""

    loop: HopperLoop = field(default_factory=_default_loop)
    origin: str = field(default_factory=_default_origin)
    settings: Settings = field(default_factory=lambda: Settings(order=14, h0=0.02, tol=1e-15))
    window_step: float = 1e-5  # [s] longest window (contact change) step
    #: [m] the enclosures first cross the flight section ``z = z0 + touchdown_section``
    #: (every leg still in the air) and restart from its box; 0: no such section
    touchdown_section: float = 0.01
    kind: str = "hopper"

    @classmethod
    def of(cls, spec: Any, **settings: Any) -> "HopperRegion":
        """The region problem of the hopper model spec ``spec``: its own functions and
        parameters (:func:`.binding.hopper_loop`), never a law rebuilt by name."""
        return cls(hopper_loop(spec.the_hopper), origin_of(spec), **settings)

    @property
    def coordinates(self) -> tuple[str, ...]:
        return SECTION_COORDS

    @property
    def digest(self) -> str:
        return self.loop.digest

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "origin": json.loads(self.origin), "digest": self.digest,
                "kinematics": self.loop.kinematics, "window_step": self.window_step,
                "touchdown_section": self.touchdown_section,
                "order": self.settings.order, "h0": self.settings.h0, "tol": self.settings.tol}


@lru_cache(maxsize=4)
def hopper_tapes(spec: HopperRegion) -> tuple[HopperTapes, Section]:
    """The tapes of ``spec``'s extracted loop (the library model gives the symbols and
    the contact structure; every function of the closed loop is the loop's)."""
    from flint import arb

    from symhop.models.hopper_region import physics

    phys = physics(spec.loop.kinematics)
    model = phys.model
    tapes = ContactTapes(phys.x, phys.p, model, spec.loop,
                         [arb(float(v)) for v in spec.loop.params], phys.contacts, phys.jump)
    flight = tapes.flow_expr(frozenset())
    apex = section("apex", model.x, model.p, model.s("zdot"), flight)
    return tapes, apex


@lru_cache(maxsize=4)
def touchdown_section(spec: HopperRegion) -> Section:
    """The flight section ``z - z0 - spec.touchdown_section = 0`` (crossed falling)."""
    tapes, _ = hopper_tapes(spec)
    model = tapes.model  # the contact physics' model (its named views)
    g = model.s("z") - model.par("z0") - spec.touchdown_section
    return section("touchdown", model.x, model.p, g, tapes.flow_expr(frozenset()))


def _to_touchdown_section(spec: HopperRegion, tp: HopperTapes,
                          enc: Enclosure) -> tuple[Enclosure, Any, Any]:
    """The set's crossing of :func:`touchdown_section` as a new starting box, the
    crossing time and the crossing map's derivative (full state).

    Every point is at the same height there, so a spread of apex heights becomes a
    small spread of vertical speeds (``g dz / |zdot|``, 4e-6 for ``dz = 3e-6``) instead
    of a spread of phases: from the apex at one time, the points touch down at
    different instants and the stance carries that phase spread (``zdot`` +-1.2e-4 at
    mid-stance for ``dz = 3e-6``), from which the enclosure makes attitude widths that
    the true set does not have (the level set stays level).  The image is the crossing
    of a transversal section (:func:`.crossing.cross`, every leg proven in the air up to
    it), so the apex map is the composition of this crossing and the map from its box,
    and its derivative the product of the two enclosed derivatives."""
    from .flow import start

    s = spec.settings
    stay = [tp.guard(frozenset(), leg)[0] for leg in tp.legs]
    c = cross(tp.field(frozenset()), touchdown_section(spec), enc, tp.params, h=s.h0,
              order=s.order, tol=s.tol, stay=stay)
    out = start(list(c.image))
    if unproven_legs(tp, {leg: AIR for leg in tp.legs}, [frozenset()], out.box):
        raise CrossingError("a leg is not in the air at the touchdown section")
    return out, c.time, c.dp


def _first_unproven(adv: Any, tp: HopperTapes, status: dict[str, str], contact: frozenset,
                    pieces: int = 32) -> float:
    """Largest ``s`` (a grid point, refined by bisection) with every certain leg's guard
    proven positive on the enclosure over ``[0, s]``."""
    from flint import arb

    h = float(adv.h.mid())

    def ok(a: float, b: float) -> bool:
        box = adv.at(arb(a).union(arb(b)))[0]
        return not unproven_legs(tp, status, [contact], box)

    grid = [h * j / pieces for j in range(pieces + 1)]
    j0 = next(j for j in range(pieces) if not ok(grid[j], grid[j + 1]))
    lo, hi = grid[j0], grid[j0 + 1]
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if ok(grid[j0], mid):
            lo = mid
        else:
            hi = mid
    return lo


def _step_bad(tp: HopperTapes, status: dict[str, str], contact: frozenset,
              adv: Any) -> list[str]:
    """Legs whose guard is not proven positive over the whole step (a priori enclosure,
    then monotonicity from the start set, then Taylor enclosures of sub-intervals)."""
    from .crossing import positive_over

    bad = []
    for leg in unproven_legs(tp, status, [contact], adv.states()):
        if stays_positive(tp, leg, [contact], adv.before.box, adv.states()):
            continue
        g = tp.guard(contact, leg)[0]
        if not positive_over(adv, lambda y, g=g: value(g, y, tp.params)):
            bad.append(leg)
    return bad


def _step_ok(tp: HopperTapes, status: dict[str, str], contact: frozenset, adv: Any) -> bool:
    return not _step_bad(tp, status, contact, adv)


def enclose_hopper_box(spec: HopperRegion, box: Sequence[Any], *,
                       derivative: bool = True) -> BoxImage:
    """Enclose the apex map and its derivative over ``box`` (section coordinates
    ``z, theta, phi, thetadot, phidot``); raises :class:`CrossingError` with the
    proof step that failed.

    ``derivative=False``: a C^0 enclosure of the image only (its ``dp`` is ``None``).
    The set is re-wrapped into its box before and after every touchdown-window step
    (the box is a new starting set that holds every point of the old one), so the
    window's wide Jacobian enclosure is not multiplied through the stance after it:
    at half-width 1e-4 of the level drops the image is 1.2e-6 wide in ``z`` instead of
    4.5e-6 (a Lohner QR wrap of the parallelepiped measured 4.5e-6 too).  Around the
    lift-off windows the Lohner form is kept (:func:`_rewrap`).

    With ``spec.touchdown_section > 0`` the set first crosses a flight section just
    above the ground and restarts from its box (:func:`_to_touchdown_section`)."""
    from flint import arb, arb_mat

    from .flow import start
    from .window import window_step

    tp, apex = hopper_tapes(spec)
    s = spec.settings
    z, th, ph, thd, phd = box
    enc = start([z, th, ph, arb(0), thd, phd])
    status = {leg: AIR for leg in tp.legs}
    if unproven_legs(tp, status, [frozenset()], enc.box):
        raise CrossingError("a leg is not in the air at the apex")
    before, dp1 = arb(0), None
    if spec.touchdown_section > 0:
        enc, before, dp1 = _to_touchdown_section(spec, tp, enc)
    h, hw = s.h0, spec.window_step
    fresh: frozenset[str] = frozenset()
    for _ in range(20000):
        if all(st == LEFT for st in status.values()):
            c = _to_apex(tp, apex, enc, s, h)
            keep = [0, 1, 2, 4, 5]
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
        if _step_ok(tp, status, contact, adv):
            enc = adv.end()
            h = _grow(adv, s, h)
            continue
        s_lo = _first_unproven(adv, tp, status, contact)
        if s_lo > 1e-9:
            enc = advance(tp.field(contact), enc, tp.params, s_lo, s.order).end()
        # the legs whose guard may reach zero in the next instants enter a window; its
        # steps last about the time the set takes to cross (spread of the guard over
        # the set / its rate), so that a window is usually one step
        hw = _window_length(tp, status, contact, enc, spec.window_step)
        bad = unproven_legs(tp, status, [contact], enc.box) if s_lo <= 1e-9 else []
        if bad:  # g > 0 holds for every point now (proven by the step that led here),
            # but not on this wider box: the legs' windows start here, fresh
            status, fresh = enter_windows(status, bad), frozenset(bad)
            continue
        nxt = advance(tp.field(contact), enc, tp.params, hw, s.order)
        bad = _step_bad(tp, status, contact, nxt)
        status, fresh = enter_windows(status, bad), frozenset(bad)
        if all(st not in WINDOW for st in status.values()):
            enc = nxt.end()
    raise CrossingError("too many steps before the apex")


def _to_apex(tp: HopperTapes, apex: Section, enc: Enclosure, s: Settings, h: float) -> Any:
    """The crossing of the apex, every leg proven in the air up to it."""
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


def _window_length(tp: HopperTapes, status: dict[str, str], contact: frozenset,
                   enc: Enclosure, cap: float) -> float:
    """``4 max_i rad(g_i) / |L_f g_i|`` over the legs, clipped to ``[1e-9, cap]`` [s]."""
    out = 1e-9
    for leg in tp.legs:
        g, lie, _ = tp.guard(contact, leg)
        rate = abs(value(lie, enc.box, tp.params))
        if rate > 0:
            out = max(out, 4 * float(value(g, enc.box, tp.params).rad())
                      / float(rate.lower()))
    return min(out, cap)


def _grow(adv: Any, s: Settings, h: float) -> float:
    from .crossing import _next_h

    return _next_h(adv, s.tol, h)
