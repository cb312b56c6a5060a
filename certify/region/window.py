"""One contact-window step of a return map's enclosure (a contact system's: :mod:`.contact_map`).

In a step where a leg may change contact the flow is any possible mode's flow; the set
and its Jacobian advance by the first-order inclusion ``x' in hull f_m``,
``V' in hull Df_m V`` plus each leg's saltation, enclosed on its guard surface.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import combinations
from typing import Any, Sequence

from .contacts import (
    CONTACT,
    LEAVING,
    LEFT,
    TOUCHING,
    WINDOW,
    ContactTapes,
    enter_windows,
    possible_modes,
    stays_positive,
    unproven_legs,
    value,
)
from .crossing import CrossingError, Section
from .entry import entered_nonnegative
from .events import lohner_start
from .flow import Enclosure, mat_vec
from .saltation import hull as _hull
from .saltation import hull_mat as _hull_mat
from .saltation import window_saltations

__all__ = ["window_step"]


def window_step(tp: ContactTapes, enc: Enclosure, status: dict[str, str],
                h: float, fresh: frozenset = frozenset()) -> tuple[Enclosure, dict[str, str]]:
    """One window step (module docstring); returns the new enclosure and statuses.

    ``fresh``: legs whose window starts with this step.  If every point of the box is
    proven on the starting side of such a leg's guard and its window also ends with this
    step, every point crossed exactly once inside it, so its jump enters with the factor
    1 instead of ``[0, 1]``; otherwise with ``[0, 1]``."""
    from flint import arb

    from .flow import to_mat

    n, par = enc.n, tp.params
    modes = possible_modes(status, tp.legs)
    span = arb(0).union(arb(h))

    def fhull(box: Sequence[Any]) -> list[Any]:
        vals = [tp.field(m).f(list(box), par)[0] for m in modes]
        return [_hull([v[i] for v in vals]) for i in range(n)]

    center, jac = enc.center, enc.jac
    bx, bc = _apriori(fhull, enc.box, span), _apriori(fhull, center, span)
    bad = [leg for leg in unproven_legs(tp, status, modes, bx)
           if not stays_positive(tp, leg, modes, enc.box, bx)]
    if bad:  # at the start every point is on its side of these guards (the step before
        # proved it), but not over this step: their windows start with this step, fresh
        return window_step(tp, enc, enter_windows(status, bad), h, fresh | frozenset(bad))
    _check_transversal(tp, status, modes, bx)
    _check_entries(tp, status, bx)
    amat = _hull_mat([to_mat(tp.field(m).jac(bx, par)[0], n) for m in modes])
    jumps = _saltations(tp, status, bx)
    unit = arb(0).union(arb(1))
    vb = _jacobian_apriori(jac, amat, jumps, span)
    ha = arb(h)
    p_new = [c + ha * fi for c, fi in zip(center, fhull(bc))]
    direct = [x + ha * fi for x, fi in zip(enc.box, fhull(bx))]

    def assemble(factors: Sequence[Any]) -> tuple[Any, list[Any]]:
        v = jac + amat * vb * ha
        for sj, fac in zip(jumps, factors):
            v = v + sj * vb * fac
        bxn = [a + b for a, b in zip(p_new, mat_vec(v, enc.deviation))]
        return v, [a.intersection(b) if a.overlaps(b) else _disjoint()
                   for a, b in zip(bxn, direct)]

    window_legs = [leg for leg in tp.legs if status[leg] in WINDOW]
    v_new, box = assemble([unit] * len(window_legs))
    new_status = _across(tp, status, modes, box)
    # a fresh leg's jump enters once (factor 1) only if no point of the box had crossed
    # its guard at the start: proven here on this box, not inherited from the step
    # before (the box may have been re-wrapped wider since)
    fresh = frozenset(leg for leg in fresh if _before_guard(tp, status, modes, enc.box, leg))
    once = [leg in fresh and new_status[leg] in (CONTACT, LEFT) for leg in window_legs]
    if any(once):  # the statuses were proven from the [0, 1] box, valid either way
        v_new, box = assemble([arb(1) if o else unit for o in once])
    out = lohner_start(p_new, v_new, enc.deviation, box)
    return replace(out, t=enc.t + ha), new_status


def _apriori(fhull: Any, x0: Sequence[Any], span: Any) -> list[Any]:
    """``B`` with ``x0 + [0, h] hull_m f_m(B)`` strictly inside ``B``: every solution of
    the inclusion from ``x0`` stays in ``B`` over the step."""
    from flint import arb

    b = [x + span * fi for x, fi in zip(x0, fhull(x0))]
    for _ in range(30):  # b <- x0 + [0, h] f(inflated b) until it maps into itself
        b = [arb(c.mid(), c.rad() * 1.2 + abs(c.mid()) * 1e-14 + 1e-15) for c in b]
        new = [x + span * fi for x, fi in zip(x0, fhull(b))]
        if all(bi.contains_interior(ni) for bi, ni in zip(b, new)):
            return b
        b = new
    raise CrossingError("no a priori enclosure for a contact-window step")


def _jacobian_apriori(jac: Any, amat: Any, jumps: Sequence[Any], span: Any) -> Any:
    """``V_B`` with ``V + [0, h] A V_B + sum_i [0, 1] (S_i - I) V_B`` strictly inside it."""
    from flint import arb, arb_mat

    n, unit = jac.nrows(), arb(0).union(arb(1))
    vb = jac
    for _ in range(30):
        vb = arb_mat([[arb(vb[i, j].mid(), vb[i, j].rad() * 1.2 + 1e-15) for j in range(n)]
                      for i in range(n)])
        new = jac + amat * vb * span
        for s in jumps:
            new = new + s * vb * unit
        if all(vb[i, j].contains_interior(new[i, j]) for i in range(n) for j in range(n)):
            return vb
        vb = new
    raise CrossingError("no a priori enclosure of the Jacobian in a contact window")


def _check_transversal(tp: ContactTapes, status: dict[str, str], modes: Sequence[frozenset],
                       bx: Sequence[Any]) -> None:
    """Every possible mode crosses each window leg's guard the right way on ``bx``
    (touchdown: falling in the air, compressing in contact; lift-off: the reverse)."""
    for leg in tp.legs:
        if status[leg] not in WINDOW:
            continue
        sign = -1 if status[leg] == TOUCHING else 1
        for m in modes:
            lie = value(tp.guard(m, leg)[1], bx, tp.params)
            want = sign if leg not in m else -sign
            if not (lie * want > 0):
                raise CrossingError(f"leg {leg}: transversality of its "
                                    f"{'touchdown' if sign < 0 else 'lift-off'} not proven "
                                    f"in mode {sorted(m) or 'flight'}")


def _across(tp: ContactTapes, status: dict[str, str], modes: Sequence[frozenset],
            box: Sequence[Any]) -> dict[str, str]:
    """The statuses after the step: a leg leaves its window when every point is across
    (no point can be on the other side) and strictly inside its new domain under every
    possible law (so the certain steps that follow can prove it)."""
    out = dict(status)
    for leg in tp.legs:
        gair = value(tp.guard(frozenset(), leg)[0], box, tp.params)
        gcon = [value(tp.guard(m, leg)[0], box, tp.params) for m in modes if leg in m]
        if status[leg] == TOUCHING and gair < 0 and all(g > 0 for g in gcon):
            out[leg] = CONTACT
        elif status[leg] == LEAVING and gair > 0 and all(g < 0 for g in gcon):
            out[leg] = LEFT
    return out


def _before_guard(tp: ContactTapes, status: dict[str, str], modes: Sequence[frozenset],
                  box: Sequence[Any], leg: str) -> bool:
    """Every point of ``box`` is on the starting side of ``leg``'s guard: above the
    ground for a touchdown, compressed under every possible law for a lift-off."""
    if status[leg] == TOUCHING:
        return bool(value(tp.guard(frozenset(), leg)[0], box, tp.params) > 0)
    return all(value(tp.guard(m, leg)[0], box, tp.params) > 0 for m in modes if leg in m)


def _disjoint() -> Any:
    raise CrossingError("disjoint enclosures in a contact window: arithmetic error")


def _cube(tp: ContactTapes, status: dict[str, str]) -> tuple[list[str], dict[frozenset, frozenset]]:
    """The window's legs and their cube: the contact set of a point that has crossed the
    legs ``F`` (touched down or lifted off) is ``cube[F]``."""
    legs = [leg for leg in tp.legs if status[leg] in WINDOW]
    base = frozenset(leg for leg in tp.legs if status[leg] in (CONTACT, LEAVING))
    subsets = [frozenset(c) for r in range(len(legs) + 1) for c in combinations(legs, r)]
    return legs, {f: base ^ f for f in subsets}


def _section(tp: ContactTapes, mode: frozenset, leg: str) -> Section:
    g, lie, grad = tp.guard(mode, leg)
    return Section(g, grad, lie)


def _saltations(tp: ContactTapes, status: dict[str, str], box: Sequence[Any]) -> list[Any]:
    """``S_i - I`` enclosures, one hull per leg in a window (:mod:`.saltation`: the legs'
    cube of contact sets, cascades included)."""
    legs, cube = _cube(tp, status)
    return window_saltations(cube, frozenset(), legs, lambda m, leg: _section(tp, m, leg),
                             tp.jump, box, tp.params, tp.memo)


def _check_entries(tp: ContactTapes, status: dict[str, str], box: Sequence[Any]) -> None:
    """A leg that crosses in the window enters the other kind of mode with that mode's
    guard ``>= 0`` (a lifted leg above the ground, a landed leg compressed under its
    mode's law), wherever it enters on ``box``, from any mode, with a cascade or without
    (:func:`.saltation.entered_nonnegative`); the engine would fire it again at once."""
    legs, cube = _cube(tp, status)
    cache: dict = {}  # the guards' values on box, shared by the entry checks

    def guard(mode: frozenset, leg: str) -> Section:
        return _section(tp, mode, leg)

    for f, mode in cube.items():
        for leg in sorted(f):
            def same(m: frozenset, leg: str = leg, landed: bool = leg in mode
                     ) -> Section | None:
                return guard(m, leg) if (leg in m) == landed else None

            if not entered_nonnegative(cube, f, guard(mode, leg), same, guard, box,
                                       tp.params, tp.memo, cache):
                what = "compressed" if status[leg] == TOUCHING else "above the ground"
                raise CrossingError(f"leg {leg}: not proven {what} where it "
                                    f"{'touches down' if status[leg] == TOUCHING else 'lifts off'}"
                                    f" in contact set {sorted(mode) or 'flight'} (the engine "
                                    "would fire its guard again at once)")
