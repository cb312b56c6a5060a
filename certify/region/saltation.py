"""The saltation terms of an event window, cascades included (both kinds of window:
:mod:`.cluster` for events named by labels, :mod:`.window` for a contact system's legs).

A window's events form a *cube*: a point that has crossed the events ``F`` (a set of
labels) is in the mode ``cube[F]``.  Where label ``l`` fires from ``cube[F]`` on its own
guard ``g_l = 0``, the Jacobian jumps by ``s_l V`` with

    s_l = (f_after - f_before) grad g_l^T / (grad g_l . f_before),

evaluated on the points of the step's a priori box where ``g_l = 0``.

**Cascades.**  An event without a reset changes the mode, and with it the law, so
another pending label ``l``'s guard may change where event ``k`` fires: from ``g_l`` of
``cube[F]`` to ``g_l`` of any later mode ``cube[F']`` (``F' >= F + k``, ``l`` not in
``F'``: ``k`` and some further events fired at the same instant).  Where it jumps below
zero, the engine fires ``l`` at once (a cascade, ``sh_transition`` in the engine), at
``k``'s time, so ``l``'s contribution lies along ``k``'s crossing direction:

    s_l^k = (f_cube[M+l] - f_cube[M]) grad g_k^T / (grad g_k . f_cube[F]),

for every ``M >= F + k`` without ``l`` (the engine fires a bag of guards at once, so
``l`` may join any set of other labels: the total jump ``f_final - f_cube[F+k]`` is a
sum of such steps, one per label), with the flows taken where ``g_l`` of some
``cube[F']`` lies in ``[lo, 0]`` (``lo`` the lower bound of the jump: ``g_l`` was
``>= 0`` before).  A chain of cascades fires every later event at ``k``'s time too, so
every cascade's direction is that of a root event crossed on its own guard.  The terms
are added to the hull of ``l``'s saltations wherever the jump ``g_l(cube[F']) -
g_l(cube[F])`` is not one expression (CasADi's structural equality) and not proven
``>= 0`` on ``k``'s surface.
Every point's Jacobian jump is then a sum of one term per label it fires, each in its
label's hull, which is the form the windows' first-order inclusion encloses.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import casadi as ca

from .crossing import CrossingError, Section
from .tape import Tape

__all__ = ["guard_jump", "hull", "hull_mat", "on_level", "window_saltations"]

Guard = Callable[[Any, str], Section]  # (mode, label) -> that label's guard there
Jump = Callable[[Any, Any], Tape]  # (before, after) -> f_after - f_before


def window_saltations(cube: Mapping[frozenset, Any], fired: frozenset, labels: Sequence[str],
                      guard: Guard, jump: Jump, box: Sequence[Any], par: Sequence[Any],
                      memo: dict) -> list[Any]:
    """``s_l`` enclosures (module docstring), one hull per label of ``labels``, over the
    modes ``cube[F]`` with ``F >= fired`` (the possible ones) and the a priori box
    ``box``; ``memo`` keeps the guards' jump tapes (keyed by the tapes themselves)."""
    from flint import arb_mat

    n = len(box)
    possible = {f: m for f, m in cube.items() if fired <= f}
    mats: dict[str, list[Any]] = {label: [] for label in labels}
    for f, before in possible.items():
        for k in (k for k in labels if k not in f):
            sec = guard(before, k)
            on = on_level(sec, box, par)
            row = arb_mat(1, n, sec.grad(on, par)[0]) / sec.lie(on, par)[0][0]
            df = jump(before, cube[f | {k}])(on, par)[0]
            mats[k].append(arb_mat(n, 1, df) * row)
            for lab in (lab for lab in labels if lab not in f and lab != k):
                at = _cascade_box(guard, memo, before, possible, f | {k}, lab, on, par)
                if at is None:
                    continue
                for m, mode in possible.items():  # the bag may hold any other labels
                    if f | {k} <= m and lab not in m:
                        col = jump(mode, cube[m | {lab}])(at, par)[0]
                        mats[lab].append(arb_mat(n, 1, col) * row)
    return [hull_mat(mats[label]) for label in labels]


def _cascade_box(guard: Guard, memo: dict, before: Any, possible: Mapping[frozenset, Any],
                 fired: frozenset, lab: str, on: Sequence[Any], par: Sequence[Any]
                 ) -> list[Any] | None:
    """The points of ``on`` (another event's surface, fired from ``before``) where label
    ``lab`` may cascade: its guard in some later mode ``cube[F']`` (``F' >= fired``,
    ``lab`` not in ``F'``) in ``[lo, 0]``, ``lo`` the jump's lower bound (the hull of
    those boxes); ``None`` where it cannot."""
    from flint import arb

    g_before, boxes = guard(before, lab), []
    for later, mode in possible.items():
        if not fired <= later or lab in later:
            continue
        rise = guard_jump(memo, g_before.g, guard(mode, lab).g)
        if rise is None:
            continue
        value = rise(list(on), par)[0][0]
        if value >= 0:
            continue
        try:  # g_lab(mode) = g_lab(before) + rise >= rise there
            boxes.append(on_level(guard(mode, lab), on, par, value.lower().union(arb(0))))
        except CrossingError:  # no point of ``on`` has the guard in [lo, 0]
            continue
    if not boxes:
        return None
    return [hull([b[i] for b in boxes]) for i in range(len(on))]


def hull(values: Sequence[Any]) -> Any:
    """The hull of balls."""
    out = values[0]
    for v in values[1:]:
        out = out.union(v)
    return out


def guard_jump(memo: dict, before: Tape, after: Tape) -> Tape | None:
    """``g_after - g_before`` (one label's guards in two modes) as one tape; ``None``
    when the two are one expression (no jump)."""
    ga, gb = after.function, before.function
    key = ("guard jump", before, after)  # the tapes themselves: names may clash
    if key not in memo:
        x = ca.SX.sym("x", ga.nnz_in(0))
        p = ca.SX.sym("p", ga.nnz_in(1))
        a, b = ga(x, p), gb(x, p)
        memo[key] = None if ca.is_equal(a, b, 64) else Tape(ca.Function(
            f"{gb.name()}_to_{ga.name()}", [x, p], [a - b]))
    return memo[key]  # type: ignore[no-any-return]


def on_level(sec: Section, box: Sequence[Any], par: Sequence[Any], level: Any = None
             ) -> list[Any]:
    """A box holding the points of ``box`` with ``g`` in ``level`` (default ``0``): the
    coordinate ``k`` with the largest ``|dg/dx_k| rad(x_k)`` narrowed by the mean-value
    contractor ``x_k in m - (g(x | x_k = m) - level) / (dg/dx_k)(box)``; a
    :class:`CrossingError` when no point of ``box`` has ``g`` in ``level``."""
    from flint import arb

    level = arb(0) if level is None else level
    grad = sec.grad(list(box), par)[0]
    k = max(range(len(box)), key=lambda i: float(abs(grad[i]).upper()) * float(box[i].rad()))
    if not (grad[k] > 0 or grad[k] < 0):
        return list(box)
    mid = arb(box[k].mid())
    at_mid = list(box[:k]) + [mid] + list(box[k + 1:])
    xk = mid - (sec.g(at_mid, par)[0][0] - level) / grad[k]
    if not xk.overlaps(box[k]):
        raise CrossingError("no point of the window's box on the guard level")
    return list(box[:k]) + [xk.intersection(box[k])] + list(box[k + 1:])


def hull_mat(mats: Sequence[Any]) -> Any:
    """The entrywise hull of interval matrices (a new matrix)."""
    out = mats[0] * 1
    for m in mats[1:]:
        for i in range(out.nrows()):
            for j in range(out.ncols()):
                out[i, j] = out[i, j].union(m[i, j])
    return out
