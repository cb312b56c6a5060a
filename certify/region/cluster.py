"""Events that may fire in either order, crossed together in a window of the inclusion.

Where :func:`.events.to_next_event` cannot prove which of several events a set meets
first (the hopper's four lift-offs come within a microsecond of each other, so a set
1e-5 wide meets them in every order), the set crosses those events together.  Only
those events: every other event of every mode involved must be proven quiet, and the
set returns to events as sections as soon as every point has crossed them all.

The events of the window are named by their labels (:attr:`symhop.hybrid.Guard.event`,
``liftoff:l1``).  Firing a set ``F`` of them from the window's first mode, in any order,
must lead to one mode ``m(F)`` (the *cube*, checked from the guard table), and none of
them may have a reset.  A point is in ``m(F)`` for the labels ``F`` it has crossed.
Over one step of length ``h`` the set and its Jacobian advance by the first-order
inclusion of every mode still possible,

    x(t+h) in x(t) + h hull_F f_m(F)(B),
    V(t+h) in V(t) + h hull_F Df_m(F)(B) V_B + sum_l [0, 1] (S_l - I) V_B,

with ``B``, ``V_B`` a priori enclosures over the step and ``S_l`` the saltation matrix
``I + (f_m(F+l) - f_m(F)) grad g_l^T / (grad g_l . f_m(F))`` of label ``l`` over every
``F`` without it, evaluated where ``g_l = 0`` (a mean-value contraction of ``B``).  On
``B`` every pending event is proven transversal (``L_f g < 0`` in each mode where it is
pending, so each point crosses it once), and every other event of every possible mode
quiet (as :func:`.events.classify`: ``g > 0``, or ``L_f g > 0``, or for the Poincare
section ``g < 0``).  A label has fired for every point when its guard is proven
negative on the step's end box in every mode where it is pending.  Where one event
fires, another pending event's guard may jump below zero with the mode's law, and the
engine then fires it at once (a cascade): its saltation is then taken along the first
event's crossing direction too (:mod:`.saltation`, which makes every ``S_l``).

Across a window the order of events varies over the set, so the map is piecewise C^1
there; it is continuous (no resets, transversal crossings), and the interval Jacobian
contains Clarke's generalized Jacobian, which is what the mean-value form of the
Lohner set and the contraction claim need (Clarke's mean-value theorem).
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial
from typing import Any, Sequence

import casadi as ca

from .crossing import CrossingError
from .entry import entered_nonnegative
from .events import ClusterNeeded, EventTapes, _classify_on, _value, lohner_start, same_label
from .flow import Enclosure, mat_vec, to_mat
from .saltation import window_saltations
from .tape import Tape

__all__ = ["ClusterNeeded", "cross_cluster", "cube"]

MAX_WINDOW_STEPS = 20000
WINDOW_STEP = 1e-5  # [s] the longest window step


def cube(tp: Any, mode: str, labels: frozenset[str]) -> dict[frozenset[str], str]:
    """``m(F)`` for every subset ``F`` of ``labels`` (module docstring); a
    :class:`CrossingError` when an event has a reset, a mode lacks a pending label or two
    orders of firing lead to different modes."""
    out: dict[frozenset[str], str] = {frozenset(): mode}
    todo: list[frozenset[str]] = [frozenset()]
    while todo:
        fired = todo.pop()
        m = out[fired]
        for label in sorted(labels - fired):
            ev = _event(tp, m, label)
            if ev.reset is not None:
                raise CrossingError(f"event {ev.name!r} has a reset: only events without one "
                                    "are crossed together")
            nxt = fired | {label}
            if out.setdefault(nxt, ev.target) != ev.target:
                raise CrossingError(f"the events {', '.join(sorted(labels))} lead to different "
                                    f"modes in different orders from {mode!r}")
            if nxt not in todo and len(nxt) < len(labels):
                todo.append(nxt)
    # one order in every process (arb's hulls round by the order they are taken in, and
    # verify must recompute the prover's enclosures exactly)
    return dict(sorted(out.items(), key=lambda kv: (len(kv[0]), sorted(kv[0]))))


def _event(tp: Any, mode: str, label: str) -> EventTapes:
    found = [ev for ev in tp.modes[mode].events if ev.label == label]
    if len(found) != 1:
        raise CrossingError(f"mode {mode!r} has {len(found)} events {label!r}, not one")
    return found[0]


def cross_cluster(tp: Any, mode: str, enc: Enclosure, labels: frozenset[str],
                  h: float = WINDOW_STEP) -> tuple[Enclosure, str, Any, frozenset[str]]:
    """Carry ``enc`` (in ``mode``, every event of ``labels`` proven ``g > 0`` on it) until
    every point has crossed every event of the window: ``(set, mode, elapsed time,
    labels)``; the window takes in further events that become possible on the way."""
    from flint import arb

    elapsed, fired = arb(0), frozenset[str]()
    cap, cb = h, cube(tp, mode, labels)
    for k in range(MAX_WINDOW_STEPS):
        if fired == labels:
            return enc, cb[labels], elapsed, labels
        hw = _length(tp, cb, enc, labels, fired, cap, whole=k == 0)
        try:
            enc2, fired2, more = _step(tp, cb, enc, labels, fired, hw, first=k == 0)
        except CrossingError:
            if hw <= 1e-9:
                raise
            cap = hw * 0.25
            continue
        if more:
            labels = labels | more
            cb = cube(tp, mode, labels)
            continue
        enc, fired, elapsed, cap = enc2, fired2, elapsed + arb(hw), h
    raise CrossingError(f"the events {', '.join(sorted(labels))} not crossed within "
                        f"{MAX_WINDOW_STEPS} window steps")


def _possible(cb: dict[frozenset[str], str], fired: frozenset[str]) -> dict[frozenset, str]:
    return {f: m for f, m in cb.items() if fired <= f}


def _length(tp: Any, cb: dict[frozenset[str], str], enc: Enclosure, labels: frozenset[str],
            fired: frozenset[str], cap: float, whole: bool = False) -> float:
    """The window step [s], in ``[1e-9, cap]``: ``whole``, long enough for every point
    to cross every pending event (``1.5 max g / |L_f g|``: the window in one step);
    otherwise about the time the set takes to cross (``4 max rad(g) / |L_f g|``)."""
    out = 1e-9
    for f, m in _possible(cb, fired).items():
        for label in sorted(labels - f):
            ev = _event(tp, m, label)
            rate = abs(_value(ev.sec.lie, enc.box, tp.params))
            g = _value(ev.sec.g, enc.box, tp.params)
            if rate > 0:
                reach = 1.5 * float(g.upper()) if whole else 4 * float(g.rad())
                out = max(out, reach / float(rate.lower()))
    return min(out, cap)


def _step(tp: Any, cb: dict[frozenset[str], str], enc: Enclosure, labels: frozenset[str],
          fired: frozenset[str], h: float, first: bool = False
          ) -> tuple[Enclosure, frozenset[str], frozenset[str]]:
    """One window step: ``(set, labels fired for every point, labels to take in)``.

    ``first``: the window's first step, from a set on which every event of the window is
    proven ``g > 0``.  An event that every point crosses within that step is crossed
    exactly once by each, so its saltation enters with the factor 1 instead of
    ``[0, 1]``."""
    from flint import arb

    from .saltation import hull as _hull
    from .saltation import hull_mat as _hull_mat
    from .window import _apriori, _jacobian_apriori

    n, par = enc.n, tp.params
    possible = _possible(cb, fired)
    span = arb(0).union(arb(h))

    def fhull(box: Sequence[Any]) -> list[Any]:
        vals = [tp.modes[m].field.f(list(box), par)[0] for m in possible.values()]
        return [_hull([v[i] for v in vals]) for i in range(n)]

    bx, bc = _apriori(fhull, enc.box, span), _apriori(fhull, enc.center, span)
    more = _check_events(tp, cb, fired, labels, enc.box, bx)
    if more:
        return enc, fired, more
    amat = _hull_mat([to_mat(tp.modes[m].field.jac(bx, par)[0], n)
                      for m in possible.values()])
    pending = sorted(labels - fired)
    jumps = window_saltations(cb, fired, pending, lambda m, lab: _event(tp, m, lab).sec,
                              lambda a, b: _jump(tp, a, b), bx, par, tp.memo)
    vb = _jacobian_apriori(enc.jac, amat, jumps, span)
    ha, unit = arb(h), arb(0).union(arb(1))
    p_new = [c + ha * fi for c, fi in zip(enc.center, fhull(bc))]
    direct = [x + ha * fi for x, fi in zip(enc.box, fhull(bx))]

    def assemble(factors: Sequence[Any]) -> tuple[Any, list[Any]]:
        v = enc.jac + amat * vb * ha
        for s, fac in zip(jumps, factors):
            v = v + s * vb * fac
        mv = [a + b for a, b in zip(p_new, mat_vec(v, enc.deviation))]
        return v, [a.intersection(b) if a.overlaps(b) else _disjoint()
                   for a, b in zip(mv, direct)]

    v, box = assemble([unit] * len(pending))
    now = fired | frozenset(
        label for label in pending
        if all(_value(_event(tp, m, label).sec.g, box, par) < 0
               for f, m in possible.items() if label not in f))
    if first and any(label in now for label in pending):  # valid for the [0, 1] box
        v, box = assemble([arb(1) if label in now else unit for label in pending])
    out = lohner_start(p_new, v, enc.deviation, box)
    return replace(out, t=enc.t + ha), now, frozenset()


def _check_events(tp: Any, cb: dict[frozenset[str], str], fired: frozenset[str],
                  labels: frozenset[str], start: Sequence[Any], bx: Sequence[Any]
                  ) -> frozenset[str]:
    """Every pending event transversal and every other event quiet on ``bx``, in every
    possible mode; returns the labels of events to take into the window (positive at the
    start in every mode where they are pending, without a reset), or raises."""
    par, more = tp.params, set()
    cache: dict = {}  # the guards' values on bx, shared by the entry checks
    for f, m in _possible(cb, fired).items():
        for ev in tp.modes[m].events:
            pending = ev.label in labels and ev.label not in f
            if pending:
                if not _value(ev.sec.lie, bx, par) < 0:
                    raise CrossingError(f"mode {m!r}: transversality of {ev.name!r} not "
                                        "proven in the window")
            elif not _classify_on(ev, bx, par, start_nonpositive=False):
                if (ev.is_section or ev.reset is not None or ev.label in labels
                        or not _value(ev.sec.g, start, par) > 0):
                    raise CrossingError(f"mode {m!r}: {ev.name!r} neither quiet nor able to "
                                        "join the window")
                more.add(ev.label)
            elif f and not ev.is_section and not entered_nonnegative(
                    cb, f, ev.sec, partial(_same, tp, ev),
                    lambda mode, b: _event(tp, mode, b).sec, bx, par, tp.memo, cache):
                raise CrossingError(f"mode {m!r}: {ev.name!r} is not proven >= 0 where the "
                                    "window enters the mode (the engine fires a guard "
                                    "already below zero at once)")
    return frozenset(more)


def _same(tp: Any, ev: EventTapes, mode: str) -> Any:
    return same_label(tp.modes[mode], ev)


def _jump(tp: Any, before: str, after: str) -> Tape:
    """``f_after - f_before`` as one tape (the closed-loop flows' difference)."""
    key = ("flow jump", before, after)
    if key not in tp.memo:
        fa, fb = tp.modes[after].field.f.function, tp.modes[before].field.f.function
        x = ca.SX.sym("x", fa.nnz_in(0))
        p = ca.SX.sym("p", fa.nnz_in(1))
        tp.memo[key] = Tape(ca.Function(f"{fb.name()}_to_{fa.name()}", [x, p],
                                       [ca.densify(fa(x, p) - fb(x, p))]))
    return tp.memo[key]  # type: ignore[no-any-return]


def _disjoint() -> Any:
    raise CrossingError("disjoint enclosures in an event window: arithmetic error")
