"""Contact statuses and the per-contact-set tapes of a system with named unilateral
contacts (shared by a return map's enclosure and its contact windows).

A contact's status is proven on the whole set: ``air`` (its guard of making contact is
positive: for a hopper's leg ``z_i - z0 > 0``), ``touching``, ``contact`` (its guard of
breaking contact is positive under every possible law: a leg's compression ``c_i > 0``),
``leaving``, ``left`` (in the air after breaking contact).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product
from typing import Any, Callable, Sequence

import casadi as ca

from .crossing import CrossingError
from .flow import Vectorfield, vectorfield
from .tape import Tape

__all__ = ["AIR", "TOUCHING", "CONTACT", "LEAVING", "LEFT", "WINDOW", "ContactTapes",
           "enter_windows", "first_unproven", "possible_modes", "step_bad", "unproven_legs",
           "value", "stays_positive", "window_length"]

AIR, TOUCHING, CONTACT, LEAVING, LEFT = "air", "touching", "contact", "leaving", "left"
#: the statuses of a leg in its contact window (the set may hold points on both sides)
WINDOW = (TOUCHING, LEAVING)


@dataclass
class ContactTapes:
    """Ball-arithmetic tapes of one closed loop with unilateral contacts ``legs``, built
    per contact set on demand from its extracted functions (:class:`.binding.ContactLoop`:
    the user's own), with the model's jump of the flow at a contact change
    (``jump_expr``, :attr:`symhop.models.contacts.ContactPhysics.jump`)."""

    x: ca.SX
    p: ca.SX
    model: Any  # the symbolic model the symbols are of (its named views)
    loop: Any  # ContactLoop
    params: list[Any]
    legs: tuple[str, ...]
    jump_expr: Callable[[frozenset, frozenset, ca.SX, ca.SX], ca.SX]
    backend: str = "arb"  # "compiled": each contact set's Taylor steps in interval C
    _laws: dict[frozenset, ca.SX] = field(default_factory=dict)
    _fields: dict[frozenset, Vectorfield] = field(default_factory=dict)
    _guards: dict[tuple[frozenset, str], tuple[Tape, Tape, Tape]] = field(default_factory=dict)
    _jumps: dict[tuple[frozenset, frozenset], Tape] = field(default_factory=dict)
    memo: dict = field(default_factory=dict)  # the guards' jump tapes (.saltation)

    def law(self, contact: frozenset) -> ca.SX:
        """The loop's feedback ``u = k(x, p)`` of the contact set, as an expression."""
        if contact not in self._laws:
            self._laws[contact] = self.loop.law(contact)(self.x, self.p)
        return self._laws[contact]

    def flow_expr(self, contact: frozenset) -> ca.SX:
        return self.loop.flow(contact)(self.x, self.law(contact), self.p)

    def field(self, contact: frozenset) -> Vectorfield:
        if contact not in self._fields:
            name = "c_" + ("_".join(sorted(contact)) or "flight")
            v = vectorfield(name, self.x, self.p, self.flow_expr(contact))
            if self.backend == "compiled":
                from .compiled.flow import with_compiled

                v = with_compiled([v])[0]
            self._fields[contact] = v
        return self._fields[contact]

    def jump(self, before: frozenset, after: frozenset) -> Tape:
        """``f_after - f_before`` built as one expression by the model (``jump_expr``,
        with both contact sets' laws), so the interval evaluation does not subtract two
        large enclosures of nearly the same forces."""
        key = (before, after)
        if key not in self._jumps:
            expr = self.jump_expr(before, after, self.law(after), self.law(before))
            names = ["_".join(sorted(c)) or "flight" for c in (before, after)]
            nm = f"jump_{names[0]}_to_{names[1]}"
            self._jumps[key] = Tape(ca.Function(nm, [self.x, self.p], [expr]))
        return self._jumps[key]

    def guard(self, contact: frozenset, leg: str) -> tuple[Tape, Tape, Tape]:
        """``(g, L_f g, grad g)`` of contact ``leg`` in mode ``contact``: the loop's guard
        of breaking it (law substituted) if it is in contact, else of making it."""
        key = (contact, leg)
        if key not in self._guards:
            g = self.loop.guard(contact, leg)(self.x, self.p)
            grad = ca.densify(ca.gradient(g, self.x))
            lie = ca.dot(grad, self.flow_expr(contact))
            nm = f"g_{leg}_" + ("_".join(sorted(contact)) or "flight")
            self._guards[key] = (Tape(ca.Function(nm, [self.x, self.p], [g])),
                                 Tape(ca.Function(nm + "_lie", [self.x, self.p], [lie])),
                                 Tape(ca.Function(nm + "_grad", [self.x, self.p], [grad])))
        return self._guards[key]


def value(t: Tape, x: Sequence[Any], p: Sequence[Any]) -> Any:
    """The scalar ``t(x, p)`` as a ball."""
    return t(list(x), p)[0][0]


def possible_modes(status: dict[str, str], legs: Sequence[str]) -> list[frozenset]:
    """Every contact set the statuses allow (a leg in a window may be either)."""
    options = [((leg,),) if status[leg] == CONTACT else
               ((),) if status[leg] in (AIR, LEFT) else ((), (leg,)) for leg in legs]
    return [frozenset(sum(choice, ())) for choice in product(*options)]


def enter_windows(status: dict[str, str], legs: Sequence[str]) -> dict[str, str]:
    """The statuses with the contact windows of ``legs`` started: ``air -> touching``,
    ``contact -> leaving``; a leg that has ``left`` may not land again (``CrossingError``)."""
    for leg in legs:
        if status[leg] == LEFT:
            raise CrossingError(f"leg {leg}: a second touchdown is not excluded")
    return {leg: (TOUCHING if st == AIR else LEAVING) if leg in legs else st
            for leg, st in status.items()}


def unproven_legs(tp: ContactTapes, status: dict[str, str], modes: Sequence[frozenset],
                box: Sequence[Any]) -> list[str]:
    """Legs with a certain status whose guard is not proven positive on ``box``."""
    bad = []
    for leg in tp.legs:
        if status[leg] in WINDOW:
            continue
        for m in modes:
            if not value(tp.guard(m, leg)[0], box, tp.params) > 0:
                bad.append(leg)
                break
    return bad


def stays_positive(tp: ContactTapes, leg: str, modes: Sequence[frozenset], start: Sequence[Any],
                   apriori: Sequence[Any]) -> bool:
    """Leg ``leg``'s guard is proven positive over a step by monotonicity: ``g_m > 0`` on
    the ``start`` set and ``grad g_m . f_m' > 0`` on the step's a priori enclosure
    ``apriori`` for every pair of possible modes ``m, m'``.

    Any solution of the step's inclusion follows some possible mode's flow ``f_m'(t)`` at
    each instant and stays in ``apriori``, so ``d/dt g_m(x(t)) > 0`` almost everywhere and
    ``g_m(x(t)) > g_m(x(t0)) > 0`` for every ``m`` (the law, hence the guard, depends on
    the contact set, so every ``m`` is checked).  This proves a leg that has just touched
    down stays compressed on a set too wide for ``g_m > 0`` to be proven on ``apriori``
    itself (the guard's margin is then only about ``u_eps``)."""
    par = tp.params
    if not all(value(tp.guard(m, leg)[0], start, par) > 0 for m in modes):
        return False
    flows = [tp.field(m).f(list(apriori), par)[0] for m in modes]
    for m in modes:
        grad = tp.guard(m, leg)[2](list(apriori), par)[0]
        for f in flows:
            lie = grad[0] * f[0]
            for gi, fi in zip(grad[1:], f[1:]):
                lie = lie + gi * fi
            if not lie > 0:
                return False
    return True


def first_unproven(adv: Any, tp: ContactTapes, status: dict[str, str], contact: frozenset,
                   pieces: int = 32) -> float:
    """Largest ``s`` (a grid point, refined by bisection) with every certain leg's guard
    proven positive on the enclosure over ``[0, s]``: the whole step's ``h`` when the
    pieces prove it all (finer than :func:`step_bad`'s test, which may fail on it)."""
    from flint import arb

    h = float(adv.h.mid())

    def ok(a: float, b: float) -> bool:
        box = adv.at(arb(a).union(arb(b)))[0]
        return not unproven_legs(tp, status, [contact], box)

    grid = [h * j / pieces for j in range(pieces + 1)]
    j0 = next((j for j in range(pieces) if not ok(grid[j], grid[j + 1])), None)
    if j0 is None:
        return h
    lo, hi = grid[j0], grid[j0 + 1]
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if ok(grid[j0], mid):
            lo = mid
        else:
            hi = mid
    return lo


def step_bad(tp: ContactTapes, status: dict[str, str], contact: frozenset,
             adv: Any) -> list[str]:
    """Legs whose guard is not proven positive over the whole step (a priori enclosure,
    then monotonicity from the start set, then Taylor enclosures of sub-intervals)."""
    from .crossing import positive_over

    bad = []
    for leg in unproven_legs(tp, status, [contact], adv.states):
        if stays_positive(tp, leg, [contact], adv.before.box, adv.states):
            continue
        g = tp.guard(contact, leg)[0]
        if not positive_over(adv, lambda y, g=g: value(g, y, tp.params)):
            bad.append(leg)
    return bad


def window_length(tp: ContactTapes, status: dict[str, str], contact: frozenset,
                  enc: Any, cap: float) -> float:
    """``4 max_i rad(g_i) / |L_f g_i|`` over the legs, clipped to ``[1e-9, cap]`` [s]."""
    out = 1e-9
    for leg in tp.legs:
        g, lie, _ = tp.guard(contact, leg)
        rate = abs(value(lie, enc.box, tp.params))
        if rate > 0:
            out = max(out, 4 * float(value(g, enc.box, tp.params).rad())
                      / float(rate.lower()))
    return min(out, cap)
