"""Where a set enters a mode, every guard of that mode is ``>= 0``.

The engine fires a guard that is already below zero where a point enters its mode at
once (a cascade, ``sh_transition``).  A passage that follows events as sections, or a
window of events crossed together, is sound only where no such cascade is left out, so
each guard of an entered mode that is not proven ``> 0`` on the whole set must be shown
``>= 0`` at the entering points by one of these routes:

- **its own label:** the point comes, without a reset, from a mode whose guard of the
  same label was ``>= 0`` (it had not fired), and the jump between the two guards is one
  expression (CasADi's structural equality), or proven ``>= 0`` in ball arithmetic, or
  exactly ``0`` where the event fires (below);
- **the guard that fired,** ``g_b = 0`` at the point (or, for a cascade, ``g_b`` of an
  intermediate mode in ``[lo, 0]``): ``g_e = h + lam g_b`` with ``h = g_e - lam g_b``
  enclosed by its mean-value form (:func:`positive_on_level`); or, exactly, ``g_e``
  restricted to ``g_b = 0`` is a constant ``>= 0`` (:func:`exact_where_fired`).

The exact route solves ``g_b = 0`` for a state in which ``g_b`` is linear with a
nonzero coefficient free of the states, substitutes it (after the reset, if any) and
simplifies in sympy (:mod:`certify.symbolic`, CasADi doubles as exact rationals): the
hopper's leg that has just landed has ``c_i = u_eps`` exactly (its law's ``tanh(c0_i)``
vanishes there), and the rimless wheel's back-impact guard is exactly ``0`` just after
the forward impact.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import casadi as ca

from .crossing import Section
from .saltation import Guard, guard_jump
from .tape import Tape

__all__ = ["entered_nonnegative", "enters_nonnegative", "exact_where_fired",
           "positive_on_level"]


def entered_nonnegative(cube: Mapping[frozenset, Any], f: frozenset, after: Section,
                        same: Callable[[Any], Section | None], guard: Guard,
                        box: Sequence[Any], par: Sequence[Any], memo: dict,
                        cache: dict | None = None) -> bool:
    """The guard ``after`` of ``cube[f]`` (a window's cube, module docstring of
    :mod:`.saltation`; ``after`` not one of the window's) is ``>= 0`` wherever a point
    enters ``cube[f]`` within the a priori box ``box``: from any ``cube[F]``, ``F < f``,
    where it dwelt, firing ``f - F`` at one instant.  One label ``b`` of ``f - F`` must
    prove it whichever way ``b`` fired: on its own guard of ``cube[F]`` (``g_b = 0``),
    or by a cascade in an intermediate mode ``cube[M]`` (``g_b`` there at most 0, and
    at least its jump from ``cube[F]``); ``same(mode)`` is the guard of ``after``'s label
    in ``mode``, or ``None``.  ``cache``: the tapes' values on ``box`` and its centre
    (:func:`positive_on_level`), one dict per box, shared by a caller's queries on it."""
    from flint import arb

    zero = arb(0)
    for before, mode in cube.items():
        if not before < f:
            continue
        own = same(mode)
        if own is not None and _own_label(memo, after, own, _at_zero(cube, before, f, guard,
                                                                     memo), box, par):
            continue
        for b in sorted(f - before):
            sec = guard(mode, b)
            ways = [(sec, zero)]
            for later in (guard(mid, b) for mid in _between(cube, before, f, b)):
                rise = guard_jump(memo, sec.g, later.g)
                low = zero if rise is None else rise(list(box), par)[0][0].lower()
                ways.append((later, low.union(zero)))
            if all(_by_fired(memo, after, g, box, par, level, cache) for g, level in ways):
                break
        else:
            return False
    return True


def _between(cube: Mapping[frozenset, Any], before: frozenset, f: frozenset, b: str
             ) -> list[Any]:
    """The modes a point passes at one instant between ``cube[before]`` and ``cube[f]``
    before label ``b`` fires (``before < M <= f``, ``b`` not in ``M``)."""
    return [mode for m, mode in cube.items() if before < m and b not in m and m <= f]


def _at_zero(cube: Mapping[frozenset, Any], before: frozenset, f: frozenset, guard: Guard,
             memo: dict) -> list[Section] | None:
    """The guards of ``cube[before]`` of the labels ``f - before``, when every one of them
    is zero where the point enters ``cube[f]``: one label (it fired on its guard), or
    labels whose guards are one expression in every intermediate mode (none can
    cascade, so all fired on their guards together); otherwise ``None``."""
    fired = sorted(f - before)
    mode = cube[before]
    for b in fired if len(fired) > 1 else ():
        if any(guard_jump(memo, guard(mode, b).g, guard(mid, b).g) is not None
               for mid in _between(cube, before, f, b)):
            return None
    return [guard(mode, b) for b in fired]


def enters_nonnegative(memo: dict, after: Section, box: Sequence[Any], par: Sequence[Any],
                       same: Section | None, fired: Section,
                       moved: ca.Function | None = None) -> bool:
    """One event (``fired``'s guard, zero at the point) takes the set into a mode:
    ``after`` of that mode is ``>= 0`` on the entering set ``box`` (after the reset
    ``moved``, if any, ``(x, p) -> R(x)`` of the points before it).  Routes: module
    docstring."""
    if after.g(list(box), par)[0][0] > 0:
        return True
    from flint import arb

    if moved is None:
        return ((same is not None and _own_label(memo, after, same, [fired], box, par))
                or _by_fired(memo, after, fired, box, par, arb(0)))
    return exact_where_fired(memo, after.g, [fired.g], par, moved)


def _own_label(memo: dict, after: Section, same: Section, fired: list[Section] | None,
               box: Sequence[Any], par: Sequence[Any]) -> bool:
    """``after`` is ``same`` (``>= 0`` before) plus a jump proven ``>= 0`` at the point:
    none, or ``>= 0`` on ``box``, or exactly ``>= 0`` where the guards ``fired`` are all
    zero (``None``: not known to be)."""
    rise = guard_jump(memo, same.g, after.g)
    if rise is None or rise(list(box), par)[0][0] >= 0:
        return True
    return fired is not None and exact_where_fired(memo, rise, [b.g for b in fired], par)


def _by_fired(memo: dict, after: Section, fired: Section, box: Sequence[Any],
              par: Sequence[Any], level: Any, cache: dict | None = None) -> bool:
    """``after >= 0`` where ``fired``'s guard lies in ``level`` (a ball)."""
    if positive_on_level(after, fired, box, par, level, cache):
        return True
    exact = level.lower() == 0 and level.upper() == 0  # on the guard itself
    return exact and exact_where_fired(memo, after.g, [fired.g], par)


def positive_on_level(e: Section, b: Section, box: Sequence[Any], par: Sequence[Any],
                      level: Any, cache: dict | None = None) -> bool:
    """``g_e > 0`` at every point of ``box`` with ``g_b`` in ``level``.  On those points
    ``g_e = h + lam g_b`` with ``h = g_e - lam g_b`` for any number ``lam``; ``lam``
    makes ``grad h`` small at the box's centre (the projection of ``grad g_e`` on
    ``grad g_b``, in floats: any value is valid), and ``h`` is enclosed by its mean-value
    form ``h(c) + grad h(box) (box - c)``.  So a guard that is small where another
    fires (a hopper's leg just off the ground, ``z_i - z0 = u_i ~ u_eps``) is proven
    positive on a box far wider than its own value.  ``cache`` (one dict per ``box``)
    keeps each tape's value on the box and on its centre for the next query."""
    from flint import arb

    c = [arb(x.mid()) for x in box]
    if cache is not None and cache.setdefault("box", box) is not box:
        raise ValueError("positive_on_level: a cache holds the values of one box only")

    def on(tape: Tape, where: str) -> Any:
        if cache is None:
            return tape(c if where == "c" else list(box), par)[0]
        hit = cache.get((id(tape), where))
        if hit is None or hit[0] is not tape:  # the tape kept: its id is not reused
            hit = cache[(id(tape), where)] = (tape, tape(c if where == "c" else list(box),
                                                         par)[0])
        return hit[1]

    ge, gb = on(e.grad, "c"), on(b.grad, "c")
    num = sum(float(x.mid()) * float(y.mid()) for x, y in zip(ge, gb))
    den = sum(float(y.mid()) ** 2 for y in gb)
    lam = arb(num / den) if den > 0 else arb(0)
    dh = [x - lam * y for x, y in zip(on(e.grad, "box"), on(b.grad, "box"))]
    h = on(e.g, "c")[0] - lam * on(b.g, "c")[0]
    for di, xi, ci in zip(dh, box, c):
        h = h + di * (xi - ci)
    return bool(h + lam * level > 0)


def exact_where_fired(memo: dict, expr: Tape, fired: Sequence[Tape], par: Sequence[Any],
                      moved: ca.Function | None = None) -> bool:
    """``expr`` (of the points after the reset ``moved``, if any) restricted to where
    every guard of ``fired`` is zero is, exactly, a constant ``>= 0`` at the model's
    parameters (module docstring); ``False`` where that cannot be decided."""
    # the tapes themselves and the reset's serialisation: names may clash
    key = ("exact where fired", expr, tuple(fired), moved.serialize() if moved else "")
    if key not in memo:
        memo[key] = _exact_sign(expr.function, [t.function for t in fired], moved,
                                [float(v.mid()) for v in par])
    return memo[key]  # type: ignore[no-any-return]


def _exact_sign(fe: ca.Function, fired: Sequence[ca.Function], moved: ca.Function | None,
                values: Sequence[float]) -> bool:
    import sympy

    from certify.symbolic import ConversionError, function_to_sympy

    x = ca.SX.sym("x", fe.nnz_in(0))
    p = ca.SX.sym("p", fe.nnz_in(1))
    both = ca.Function("entry", [x, p], [fe(moved(x, p) if moved else x, p)]
                       + [fb(x, p) for fb in fired])
    xs = [sympy.Symbol(f"x{i}", real=True) for i in range(x.numel())]
    ps = [sympy.Symbol(f"p{i}", real=True) for i in range(p.numel())]
    try:
        e, *gs = (out[0, 0] for out in function_to_sympy(both, [xs, ps]))
    except ConversionError:
        return False
    exact = {s: sympy.Rational(v) for s, v in zip(ps, values)}  # the doubles, exactly
    while gs:  # restrict to g = 0, one guard after another
        g, *gs = gs
        if g == 0:  # implied by the guards before
            continue
        e, gs = _on_zero(e, g, xs, exact), [_on_zero(h, g, xs, exact) for h in gs]
        if e is None or any(h is None for h in gs):
            return False
    if e.free_symbols & set(xs):
        return False
    try:
        return bool(e.subs(exact) >= 0)
    except TypeError:  # sympy cannot decide the sign of this constant: not proven
        return False


def _on_zero(e: Any, g: Any, xs: Sequence[Any], exact: dict) -> Any:
    """``e`` on ``g = 0``, solved for the first state in which ``g`` is linear with a
    coefficient free of the states and nonzero at the parameters; ``None`` if none."""
    import sympy

    for xi in xs:
        coef = sympy.diff(g, xi)
        if coef == 0 or coef.free_symbols & set(xs) or coef.subs(exact) == 0:
            continue
        return sympy.expand(e.subs(xi, xi - g / coef))  # g(.., xi - g/coef, ..) = 0
    return None
