"""Events as sections: a C^1 Lohner set carried through the guards of a hybrid system.

In a mode the set is a C^1 Lohner set (:mod:`.flow`) in the deviation ``d`` of its
initial point from a centre.  Each guard ``g`` of the mode, and the Poincare section
where the mode counts it, is a transversal section of its own.  A guard *fires* when
``g`` falls through 0 from ``g > 0`` along the flow (the convention of
:mod:`symhop.hybrid`); the Poincare section likewise, and not at the start (``t > 0``).

On every validated step each event is proven, for every point of the set, either

* *quiet* on the step: ``g > 0``, or ``L_f g > 0`` (``g`` strictly increases, so it
  cannot fall through 0), or, for the Poincare section, ``g < 0``, or ``g <= 0`` at
  the step's start and ``L_f g < 0`` (it stays below 0) -- over the a priori enclosure
  of the step or over each of its sub-intervals; or
* a *candidate*: ``g > 0`` on the set at the step's start.  :func:`.crossing._bracket`
  then gives ``[s_lo, s_hi]`` with ``g > 0`` before ``s_lo``, ``L_f g < 0`` on the
  enclosure over ``[s_lo, s_hi]`` and ``g < 0`` at ``s_hi``: every point crosses
  exactly once in there, at ``tau(x)``, ``tau`` C^1 (implicit function theorem).

The event that fires is the candidate ``A`` whose ``s_hi`` comes before every other
candidate's ``s_lo`` (each other event is quiet or still positive until every point has
crossed ``A``).  Where that is not proven the step is shortened; on a step that starts
at the ambiguity the set is refused with the reason (the caller splits it: decisions
are per set, never once for a union of sets).

At the crossing ``x -> phi(tau(x), x)`` has the derivative ``(I - f g_x / (g_x f))
D phi`` (:func:`.crossing.crossing_in`), the reset ``R`` multiplies it by ``DR``, and
the set enters the target mode as a new Lohner set in the same deviation ``d``, with
its mode-local time restarted (each point enters at its own ``tau(x)``; the return time
is the sum of the mode-local crossing times).  The composition of these section maps is
the return map on a set where the sequence of events is constant; it is C^1 there.
Over sets with different sequences the return map is only piecewise C^1, and an
interval ``DP`` over a set contains Clarke's generalized Jacobian of the map there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

from .crossing import (
    Crossing,
    CrossingError,
    Section,
    _bracket,
    _interval,
    _next_h,
    crossing_in,
)
from .flow import Advance, Enclosure, Vectorfield, advance, mat_vec, remainder_size, to_mat
from .spec import Settings
from .tape import Tape
from .taylor import StepError

__all__ = ["EventTapes", "ModeTapes", "ClusterNeeded", "to_next_event", "after_event",
           "lohner_start", "QUIET", "CANDIDATE", "UNDECIDED"]

QUIET, CANDIDATE, UNDECIDED = "quiet", "candidate", "undecided"


@dataclass(frozen=True)
class EventTapes:
    """One event of a mode as ball-arithmetic tapes: a guard (``reset``/``dreset`` its
    reset and Jacobian, ``None`` for the identity) or the Poincare section."""

    name: str
    sec: Section  # g, grad g and L_f g with this mode's flow
    target: str  # the target mode ("" for the Poincare section)
    reset: Tape | None = None  # (x, p) -> R(x)
    dreset: Tape | None = None  # (x, p) -> vec DR (column-major)
    is_section: bool = False
    label: str = ""  # the event's label (symhop.hybrid.Guard.event); guards of several
    # modes share it (``liftoff:l1``)
    #: the reset changes no state that a guard, a domain or the section reads (the
    #: variational lift's jump of ``V`` at an event without a reset): for the guards
    #: the event is then one without a reset
    reset_unseen: bool = False


class ClusterNeeded(CrossingError):
    """Several events, each proven ``g > 0`` on the set ``enc``, may fire in either order
    (or one takes longer than a step to cross): :func:`.cluster.cross_cluster` crosses
    them together from ``enc``."""

    def __init__(self, message: str, labels: frozenset[str], enc: Enclosure) -> None:
        super().__init__(message)
        self.labels, self.enc = labels, enc


@dataclass(frozen=True)
class ModeTapes:
    """A mode's closed-loop field and the events that may end it."""

    name: str
    field: Vectorfield
    events: tuple[EventTapes, ...]
    #: one tape of every event's ``g``, in the order of ``events`` (each step tests
    #: them all on the same sets); ``None``: each event's own tape
    guards: Tape | None = None


def _values(mode: ModeTapes, box: Sequence[Any], params: Sequence[Any]) -> list[Any]:
    """``g`` of every event of ``mode`` over the states ``box``, in event order."""
    if mode.guards is None:
        return [_value(ev.sec.g, box, params) for ev in mode.events]
    return mode.guards(_indexable(box), params)[0]


def _value(t: Tape, box: Sequence[Any], params: Sequence[Any]) -> Any:
    return t(_indexable(box), params)[0][0]


def _indexable(box: Sequence[Any]) -> Sequence[Any]:
    """``box`` itself when a list or a tuple (a tuple keeps its compiled intervals,
    :func:`certify.region.compiled.function._intervals`), else a list of it."""
    return box if isinstance(box, (list, tuple)) else list(box)


def _classify_on(ev: EventTapes, box: Sequence[Any], params: Sequence[Any],
                 start_nonpositive: bool, g: Any = None) -> bool:
    """``ev`` proven quiet over the states ``box`` (module docstring); ``g`` its ``g``
    over ``box`` when already evaluated."""
    if g is None:
        g = _value(ev.sec.g, box, params)
    if g > 0:
        return True
    lie = _value(ev.sec.lie, box, params)
    if lie > 0:
        return True
    if ev.is_section and (g < 0 or (start_nonpositive and lie < 0)):
        return True
    return False


def classify(adv: Advance, ev: EventTapes, params: Sequence[Any], positive: bool, g0: Any,
             g_step: Any, pieces: int = 8) -> str:
    """:data:`QUIET`, :data:`CANDIDATE` or :data:`UNDECIDED` for ``ev`` over the step
    ``adv``; ``positive``: ``g > 0`` is known for every point at the step's start;
    ``g0``: ``g`` over the step's starting box; ``g_step``: over its a priori enclosure
    (:attr:`~.flow.Advance.states`)."""
    positive = positive or bool(g0 > 0)
    nonpos = bool(g0 <= 0)
    if _classify_on(ev, adv.states, params, nonpos, g_step):
        return QUIET
    if positive:
        return CANDIDATE
    h = float(adv.h.mid())
    if all(_classify_on(ev, adv.at(_interval(h * j / pieces, h * (j + 1) / pieces))[0],
                        params, nonpos and j == 0)
           for j in range(pieces)):
        return QUIET
    return UNDECIDED


def to_next_event(mode: ModeTapes, enc: Enclosure, params: Sequence[Any], s: Settings,
                  h: float, *, max_steps: int = 20000, min_h: float = 1e-7
                  ) -> tuple[EventTapes, Crossing, float]:
    """Advance ``enc`` in ``mode`` until one event fires for every point of the set
    (module docstring); returns the event, its crossing and the next step length.
    Raises :class:`.crossing.CrossingError` naming the proof step that failed."""
    field = mode.field
    positive: set[str] = set()  # events with g > 0 proven for every point at the start
    for _ in range(max_steps):
        try:
            adv = advance(field, enc, params, h, s.order)
        except StepError as exc:
            raise CrossingError(f"mode {mode.name!r}: {exc}") from None
        if h > min_h and _rejected(adv, s.tol):  # shorten instead of accepting the growth
            h = max(min_h, min(0.5 * h, _next_h(adv, s.tol, h)))
            continue
        g0 = {ev.name: g for ev, g in zip(mode.events, _values(mode, enc.box, params))}
        positive |= {n for n, g in g0.items() if g > 0}
        g_step = _values(mode, adv.states, params)
        status = {ev.name: classify(adv, ev, params, ev.name in positive, g0[ev.name], g)
                  for ev, g in zip(mode.events, g_step)}
        brackets: dict[str, tuple[float, float]] = {}
        undecided = [n for n, st in status.items() if st == UNDECIDED]
        unbracketed = []
        for ev in mode.events:
            if status[ev.name] != CANDIDATE:
                continue
            try:
                br = _bracket(adv, ev.sec, params)
            except CrossingError:  # not transversal on this step: a shorter one may be
                unbracketed.append(ev.name)
                continue
            if br is not None:
                brackets[ev.name] = br
        if undecided or unbracketed:
            if h > min_h:
                h *= 0.25
                continue
            if not undecided:  # candidates, positive on the set: crossed together
                raise _cluster(mode, set(unbracketed) | set(brackets), enc,
                               f"{unbracketed[0]!r} not proven to cross alone")
            raise CrossingError(f"mode {mode.name!r}: {undecided[0]!r} neither proven to "
                                "fire nor to stay quiet on the set (split the set)")
        if not brackets:  # an event positive at the start stays so (g > 0 or rising)
            enc = adv.end()
            h = _next_h(adv, s.tol, h)
            continue
        done = sorted((b[1], n) for n, b in brackets.items() if b[1] == b[1])
        if done:
            s_hi, first = done[0]
            if all(b[0] >= s_hi for n, b in brackets.items() if n != first):
                ev = next(e for e in mode.events if e.name == first)
                lo, hi = brackets[first]
                return ev, crossing_in(field, ev.sec, adv, params, lo, hi), _next_h(adv, s.tol, h)
        s_lo = min(b[0] for b in brackets.values())
        if s_lo <= 0.0:
            names = sorted(brackets)
            why = (f"{names[0]!r} and {names[1]!r} may fire in either order"
                   if len(names) > 1 and done else
                   f"the set takes longer than one step to cross {names[0]!r}")
            raise _cluster(mode, set(brackets), enc, why)
        # stop before the earliest possible crossing: every candidate is still > 0 there
        # for every point (proven on [0, s_lo] by its bracket), and every quiet event was
        # proven on the whole longer step
        adv = advance(field, enc, params, s_lo, s.order)
        positive |= set(brackets)
        enc = adv.end()
    raise CrossingError(f"mode {mode.name!r}: no event within {max_steps} steps")


def _cluster(mode: ModeTapes, names: set[str], enc: Enclosure, why: str) -> CrossingError:
    """The :class:`ClusterNeeded` of the events ``names`` of ``mode`` (each positive on
    ``enc``), or a plain error when one is the Poincare section or has a reset."""
    evs = [ev for ev in mode.events if ev.name in names]
    msg = f"mode {mode.name!r}: {why}"
    if any(ev.is_section or ev.reset is not None for ev in evs):
        return CrossingError(f"{msg} (split the set)")
    return ClusterNeeded(msg, frozenset(ev.label for ev in evs), enc)


def _rejected(adv: Advance, tol: float, grow: float = 4.0) -> bool:
    """A step whose remainder is far above the target ``tol``, or whose set grows by
    more than ``grow`` times (plus ``tol``) in one step: valid, but a shorter one is
    tighter, and an error accepted here is carried to every later step."""
    if remainder_size(adv) > 1e3 * tol:
        return True
    before = max(float(b.rad()) for b in adv.before.box)
    after = max(float(b.rad()) for b in adv.end().box)
    return after > grow * before + tol


def after_event(ev: EventTapes, c: Crossing, deviation: Sequence[Any],
                params: Sequence[Any]) -> Enclosure:
    """The set just after the event ``ev`` (its crossing ``c``): ``R(P(x)) in R(P(c)) +
    DR(P(X)) DP d``, a new Lohner set in the same deviation ``d``, at mode-local time 0."""
    n = len(deviation)
    if ev.reset is None or ev.dreset is None:
        centre, box, jac = list(c.center_image), list(c.image), c.dp
    else:
        centre = ev.reset(list(c.center_image), params)[0]
        dr = to_mat(ev.dreset(list(c.image), params)[0], n)
        jac = dr * c.dp
        direct = ev.reset(list(c.image), params)[0]
        mv = [a + b for a, b in zip(centre, mat_vec(jac, deviation))]
        box = [_meet(a, b) for a, b in zip(mv, direct)]
    return lohner_start(centre, jac, deviation, box)


def same_label(mode: ModeTapes, ev: EventTapes) -> Any:
    """The guard (a :class:`.crossing.Section`) of ``mode`` with ``ev``'s label, or
    ``None`` (no label, none or several)."""
    found = [e.sec for e in mode.events if ev.label and e.label == ev.label
             and not e.is_section]
    return found[0] if len(found) == 1 else None


def check_start(mode: ModeTapes, box: Sequence[Any], params: Sequence[Any]) -> None:
    """Every guard of the start mode is proven ``> 0`` on the start set ``box`` (the
    section's), or a :class:`.crossing.CrossingError`: a start where one is not would
    fire it at once in the engine."""
    for e in mode.events:
        if not e.is_section and not _value(e.sec.g, box, params) > 0:
            raise CrossingError(f"mode {mode.name!r}: the guard {e.name!r} is not proven "
                                "> 0 on the start set (the engine would fire it at once)")


def check_entry(tp: Any, source: str, ev: EventTapes, box: Sequence[Any]) -> None:
    """Every guard of the mode that ``ev`` enters is proven ``>= 0`` where the set enters
    it (``box``: the set after the event and its reset), or a
    :class:`.crossing.CrossingError`: the engine fires a guard already below zero at once
    (a cascade this passage does not follow).  The routes: :mod:`.entry`."""
    from .entry import enters_nonnegative

    moved = None if ev.reset is None or ev.reset_unseen else ev.reset.function
    for e in tp.modes[ev.target].events:
        if e.is_section:
            continue
        same = same_label(tp.modes[source], e) if moved is None else None
        if not enters_nonnegative(tp.memo, e.sec, box, tp.params, same, ev.sec, moved):
            raise CrossingError(f"mode {ev.target!r}: the guard {e.name!r} is not proven "
                                f">= 0 where the set enters after {ev.name!r} (the engine "
                                "fires a guard already below zero at once)")


def _meet(a: Any, b: Any) -> Any:
    if not a.overlaps(b):
        raise CrossingError("disjoint enclosures of the reset set: arithmetic error")
    return a.intersection(b)


def lohner_start(centre: Sequence[Any], jac: Any, deviation: Sequence[Any],
                 box: Sequence[Any] | None = None) -> Enclosure:
    """The Lohner set ``{x(d) : d in deviation}`` with ``x(d) in centre + jac d`` (``jac``
    enclosing ``dx/dd``) at mode-local time 0; ``box`` an enclosure of the set (default
    the mean-value form)."""
    from flint import arb, arb_mat

    from .flow import _split, eye

    n = len(deviation)
    w = arb_mat(n, n + 1)
    for i in range(n):
        w[i, 0] = centre[i]
        for j in range(n):
            w[i, j + 1] = jac[i, j]
    base, error = _split(w)
    if box is None:
        box = [a + b for a, b in zip(centre, mat_vec(jac, deviation))]
    return Enclosure(arb(0), base, eye(n), error, tuple(deviation), tuple(box))
