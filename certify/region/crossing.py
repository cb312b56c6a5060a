"""Enclosing a section crossing of a C^1 flow enclosure (a rigorous Poincare map).

Section ``g(x) = 0`` crossed from ``g > 0`` to ``g < 0``.  Inside the step that first
may touch the section:

* ``s_lo``: ``g > 0`` on the enclosure of the set over ``[0, s_lo]`` (no point has
  crossed yet, so nothing crossed earlier either: every earlier step had ``g > 0`` on
  its whole enclosure);
* ``s_hi``: ``g < 0`` on the enclosure at the instant ``s_hi`` (every point has
  crossed);
* transversality: ``L_f g = grad g . f < 0`` on the enclosure ``Y`` of the set over
  ``[s_lo, s_hi]``, so each point crosses exactly once, at a time ``tau(x)`` in
  ``[s_lo, s_hi]``, and ``tau`` is C^1 (implicit function theorem).

Then ``P(x) = phi(tau(x), x)`` is in ``Y`` and ``DP(x) = (I - f grad g^T / (grad g .
f)) D phi(tau(x), x)`` is in the ball matrix of that expression over ``Y`` and the
Jacobian enclosure over ``[s_lo, s_hi]``.  The centre's own crossing time is narrowed
by interval Newton, so ``P(c)`` is tight; the image of the box is the mean-value form
``P(c) + DP (X0 - c)`` intersected with ``Y``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import casadi as ca

from .flow import Advance, Enclosure, Vectorfield, advance, eye, mat_vec, remainder_size
from .tape import Tape
from .taylor import StepError

__all__ = ["Section", "section", "Crossing", "CrossingError", "cross", "crossing_in",
           "flow_to", "positive_over"]


class CrossingError(RuntimeError):
    """The crossing could not be enclosed (the reason says which proof step failed)."""


@dataclass(frozen=True)
class Section:
    """``g(x, p) = 0``, crossed downwards; ``grad`` its gradient, ``lie`` ``grad g . f``."""

    g: Tape
    grad: Tape
    lie: Tape


def section(name: str, x: ca.SX, p: ca.SX, g: ca.SX, f: ca.SX) -> Section:
    """The section ``g(x, p) = 0`` of the field ``f`` (SX expressions in ``x``, ``p``)."""
    grad = ca.densify(ca.gradient(g, x))
    return Section(Tape(ca.Function(f"{name}_g", [x, p], [g])),
                   Tape(ca.Function(f"{name}_grad", [x, p], [grad])),
                   Tape(ca.Function(f"{name}_lie", [x, p], [ca.dot(grad, f)])))


@dataclass(frozen=True)
class Crossing:
    """The enclosed crossing of the set ``X0``."""

    time: Any  # arb: tau(x) for every x in X0
    center_time: Any  # arb: tau(c)
    center_image: tuple[Any, ...]  # P(c)
    image: tuple[Any, ...]  # P(X0)
    dp: Any  # arb_mat: DP(x) for every x in X0 (full state, n x n)
    steps: int


def _interval(a: float, b: float) -> Any:
    from flint import arb

    return arb(a).union(arb(b))


def _pos(v: Any) -> bool:
    return bool(v > 0)


def _neg(v: Any) -> bool:
    return bool(v < 0)


def _g(sec: Section, x: Sequence[Any], params: Sequence[Any]) -> Any:
    return sec.g(list(x), params)[0][0]


def _bracket(adv: Advance, sec: Section, params: Sequence[Any],
             pieces: int = 32) -> tuple[float, float] | None:
    """``(s_lo, s_hi)`` in ``[0, h]`` (module docstring); ``s_hi = nan`` when not every
    point crosses within the step; ``None`` when ``g > 0`` on the whole step.

    On the grid piece where ``g > 0`` is first not provable and up to the first grid
    point where every point has crossed, ``L_f g < 0`` is proven first: each ``g(x(s))``
    is then strictly decreasing there, so ``g > 0`` at the instant ``s_lo`` gives
    ``g > 0`` on all of ``[0, s_lo]``, and bisection on instants (tight enclosures)
    finds ``s_lo`` and ``s_hi``."""
    from flint import arb

    h = float(adv.h.mid())
    grid = [h * j / pieces for j in range(pieces + 1)]
    j0 = next((j for j in range(pieces)
               if not _pos(_g(sec, adv.at(_interval(grid[j], grid[j + 1]))[0], params))), None)
    if j0 is None:
        return None

    def crossed(s: float) -> bool:
        return _neg(_g(sec, adv.at(arb(s))[0], params))

    def ahead(s: float) -> bool:
        return _pos(_g(sec, adv.at(arb(s))[0], params))

    j1 = next((j for j in range(j0 + 1, pieces + 1) if crossed(grid[j])), None)
    last = pieces if j1 is None else j1
    for j in range(j0, last):
        lie = sec.lie(adv.at(_interval(grid[j], grid[j + 1]))[0], params)[0][0]
        if not _neg(lie):
            raise CrossingError(f"transversality not proven: grad g . f = {lie.str(3)} "
                                "on the crossing enclosure")
    # g > 0 at the instant grid[j0]: by the pieces before it, or (j0 = 0) because every
    # step starts where the previous one proved g > 0
    lo, hi = grid[j0], grid[last]
    s_lo, _ = _bisect(ahead, lo, hi)
    if j1 is None:
        return s_lo, float("nan")
    _, s_hi = _bisect(lambda s: not crossed(s), s_lo, hi)
    return s_lo, s_hi


def _bisect(before: Callable[[float], bool], a: float, b: float, steps: int = 60
            ) -> tuple[float, float]:
    """``[a, b]`` halved ``steps`` times, keeping ``before(a)`` true and ``before(b)``
    false (the instant where ``before`` stops holding lies between).  Once ``a`` and
    ``b`` are adjacent doubles the midpoint is one of them: one more halving (which may
    meet the two ends where ``before`` was only assumed at ``a``) and every later one
    change nothing, so it stops there with the same ends as all ``steps``."""
    for _ in range(steps):
        mid = 0.5 * (a + b)
        last = mid == a or mid == b
        if before(mid):
            a = mid
        else:
            b = mid
        if last:
            break
    return a, b


def positive_over(adv: Advance, fn: Any, pieces: int = 16) -> bool:
    """``fn(state) > 0`` proven for the whole set over the whole step: on the a priori
    enclosure, or else on the Taylor enclosures of ``pieces`` sub-intervals."""
    if _pos(fn(adv.states)):
        return True
    h = float(adv.h.mid())
    return all(_pos(fn(adv.at(_interval(h * j / pieces, h * (j + 1) / pieces))[0]))
               for j in range(pieces))


def _newton_center(adv: Advance, sec: Section, params: Sequence[Any], s: Any) -> Any:
    """Interval Newton on ``s -> g(phi(s, c))`` inside ``s`` (the root is in ``s``)."""
    from flint import arb

    for _ in range(8):
        m = arb(s.mid())
        gm = _g(sec, adv.center_at(m), params)
        dg = sec.lie(adv.center_at(s), params)[0][0]
        if not _neg(dg):
            break
        new = m - gm / dg
        if not new.overlaps(s):
            raise CrossingError("interval Newton excluded the centre's crossing: arithmetic error")
        s = new.intersection(s)
    return s


def flow_to(field: Vectorfield, enc: Enclosure, params: Sequence[Any], t_end: float, *,
            h: float, order: int, tol: float, max_steps: int = 100000) -> tuple[Enclosure, float]:
    """Advance until the lower end of the time enclosure reaches ``t_end``."""
    steps = 0
    while float(enc.t.lower()) < t_end:
        adv = advance(field, enc, params, min(h, t_end - float(enc.t.lower()) + 1e-12), order)
        enc = adv.end()
        h = _next_h(adv, tol, h)
        steps += 1
        if steps > max_steps:
            raise CrossingError(f"more than {max_steps} steps before t = {t_end}")
    return enc, h


def _next_h(adv: Advance, tol: float, h: float) -> float:
    rem = remainder_size(adv)
    p1 = len(adv.center_step.coefficients)
    used = float(adv.h.mid())
    grow = 2.0 if rem <= 0 else min(2.0, 0.8 * (tol / rem) ** (1.0 / p1))
    return max(used * max(grow, 0.25), 1e-9)


def cross(field: Vectorfield, sec: Section, enc: Enclosure, params: Sequence[Any], *,
          h: float, order: int, tol: float, max_steps: int = 100000,
          stay: Sequence[Tape] = ()) -> Crossing:
    """The first downward crossing of ``g = 0`` after the enclosure ``enc`` (which must
    have ``g > 0``); raises :class:`CrossingError` with the failed proof step.

    ``stay``: functions proven positive on every step's enclosure up to the crossing
    (the domain of the mode whose flow this is: a leg that must stay in the air)."""
    if not _pos(_g(sec, enc.box, params)):
        raise CrossingError("the set does not start strictly on the positive side of the section")
    for steps in range(max_steps):
        try:
            adv = advance(field, enc, params, h, order)
        except StepError as exc:
            raise CrossingError(str(exc)) from None
        left = [fn for fn in stay
                if not positive_over(adv, lambda y, fn=fn: fn(y, params)[0][0])]
        if left and h > 1e-6:  # a shorter step has a tighter enclosure: try it first
            h *= 0.25
            continue
        if left:
            raise CrossingError(f"{left[0].name} > 0 not proven before the section "
                                "(the mode may be left)")
        br = _bracket(adv, sec, params)
        if br is None:
            enc = adv.end()
            h = _next_h(adv, tol, h)
            continue
        s_lo, s_hi = br
        if s_hi != s_hi:
            if s_lo <= 0.0:
                raise CrossingError("the set takes longer than one step to cross the section "
                                    "(subdivide the box)")
            adv = advance(field, enc, params, s_lo, order)  # stop just before the section
            enc = adv.end()
            continue
        return crossing_in(field, sec, adv, params, s_lo, s_hi, steps + 1)
    raise CrossingError(f"no crossing within {max_steps} steps")


def crossing_in(field: Vectorfield, sec: Section, adv: Advance, params: Sequence[Any],
                s_lo: float, s_hi: float, steps: int = 1) -> Crossing:
    """The crossing inside the step ``adv`` once :func:`_bracket` has proven that every
    point crosses once in ``[s_lo, s_hi]`` (module docstring: time, image, DP)."""
    from flint import arb_mat

    n, enc = field.n, adv.before
    s = _interval(s_lo, s_hi)
    y, jac = adv.at(s)
    lie = sec.lie(y, params)[0][0]
    if not _neg(lie):  # proven on a superset by _bracket; y is tighter
        raise CrossingError(f"transversality not proven: grad g . f = {lie.str(3)}")
    fy = field.f.__call__(y, params)[0]
    gy = sec.grad(y, params)[0]
    proj = eye(n) - arb_mat(n, 1, fy) * arb_mat(1, n, gy) / lie
    dp = proj * jac
    sc = _newton_center(adv, sec, params, s)
    pc = adv.center_at(sc)
    mv = [a + b for a, b in zip(pc, mat_vec(dp, enc.deviation))]
    image = tuple(a.intersection(b) if a.overlaps(b) else _fail() for a, b in zip(mv, y))
    return Crossing(enc.t + s, enc.t + sc, tuple(pc), image, dp, steps)


def _fail() -> Any:
    raise CrossingError("disjoint enclosures of P(X0): arithmetic error")

