"""A Lohner set carried through a hybrid loop's events to its Poincare section.

:func:`start_set` lifts a box of the chart coordinates ``z`` to the section
(``x_j = value`` exactly); :func:`passage` carries it event by event (:mod:`.events`,
windows by :mod:`.cluster`) until the section fires; :func:`chart_image` reads the
crossing back in ``z``.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Callable, Sequence

from .cluster import cross_cluster
from .crossing import Crossing, CrossingError
from .events import ClusterNeeded, after_event, check_entry, check_start, to_next_event
from .flow import mat_vec
from .spec import Settings
from .system_tapes import SystemTapes

__all__ = ["chart_image", "passage", "start_set"]


def passage(tp: SystemTapes, enc: Any, mode: str, s: Settings, max_events: int,
            observe: Callable[[str, Any], None] | None = None
            ) -> tuple[Crossing, Any, list[str]]:
    """Carry the Lohner set ``enc`` from ``mode`` through its events to the Poincare
    section: ``(crossing at the section, return time, event names)``.  ``observe(what,
    set)``, if given, sees the set after each event and where a window starts."""
    from flint import arb

    total, h, seq = arb(0), s.h0, []
    check_start(tp.modes[mode], enc.box, tp.params)
    for _ in range(max_events + 1):
        try:
            ev, c, h = to_next_event(tp.modes[mode], enc, tp.params, s, h)
        except ClusterNeeded as many:  # crossed together, then events as sections again
            if observe is not None:
                observe(f"{mode}: window of {' + '.join(sorted(many.labels))} starts",
                        many.enc)
            enc, mode, dt, labels = cross_cluster(tp, mode, many.enc, many.labels)
            total = total + many.enc.t + dt
            seq.append("window:" + "+".join(sorted(labels)))
            enc = replace(enc, t=arb(0))
            if observe is not None:
                observe(f"after the window of {' + '.join(sorted(labels))}", enc)
            continue
        total = total + c.time
        seq.append(ev.name)
        if ev.is_section:
            return c, total, seq
        enc = after_event(ev, c, enc.deviation, tp.params)
        if observe is not None:
            observe(f"after {ev.name}", enc)
        check_entry(tp, mode, ev, enc.box)
        mode = ev.target
    raise CrossingError(f"more than {max_events} events before the section")


def start_set(centre: Sequence[float], basis: Sequence[Sequence[float]], tp: SystemTapes,
              box: Sequence[Any]) -> tuple[Any, ...]:
    """``(x_c, V0, deviation, L, y*)`` of the parallelepiped ``y* + L box`` on the section
    (``y*`` the exact doubles ``centre``, ``L`` those of ``basis``)."""
    from flint import arb, arb_mat

    k, j = len(centre), tp.state
    n = k + 1
    lm = arb_mat([list(r) for r in basis])
    ystar = [arb(v) for v in centre]
    zc = [arb(b.mid()) for b in box]
    dev = [arb(0, b.rad()) for b in box]
    yc = [a + b for a, b in zip(ystar, mat_vec(lm, zc))]
    xc = yc[:j] + [arb(tp.value)] + yc[j:]
    v0 = arb_mat(n, n)
    rows = [i for i in range(n) if i != j]
    for c in range(k):
        for r, i in enumerate(rows):
            v0[i, c] = lm[r, c]
    v0[j, k] = arb(1)
    return xc, v0, dev + [arb(0)], lm, ystar


def chart_image(c: Crossing, dpz: Any, dev: Sequence[Any], lm: Any, ystar: Sequence[Any],
                j: int) -> tuple[Any, ...]:
    """``P(box)`` in ``z`` from the crossing ``c`` at the section ``x_j = value`` (the
    chart: its first ``len(ystar) + 1`` states but ``x_j``): the mean-value form
    ``P(c) + DP dz``, ``dpz`` enclosing ``DP`` in ``z`` over the box and ``dev`` the
    box's deviation, intersected with the direct enclosure."""
    rows = [i for i in range(len(ystar) + 1) if i != j]
    linv = lm.inv()
    zc = mat_vec(linv, [c.center_image[i] - ystar[r] for r, i in enumerate(rows)])
    mv = [a + b for a, b in zip(zc, mat_vec(dpz, dev[:len(ystar)]))]
    direct = mat_vec(linv, [c.image[i] - ystar[r] for r, i in enumerate(rows)])
    return tuple(a.intersection(b) if a.overlaps(b) else _disjoint() for a, b in zip(mv, direct))


def _disjoint() -> Any:
    raise CrossingError("disjoint enclosures of P(box): arithmetic error")
