"""A second-order enclosure of ``DP``: the return map of the variational lift.

The C^1 Lohner set of :mod:`.flow` encloses the Jacobian ``V = D phi`` of the flow over
the whole set in one interval matrix.  Its width grows linearly with the set, with a
constant that the wrapping of the variational equation and the crossing-time windows
multiply: on the compass gait its radius is 0.53 per entry on a box of half-width
``1.25e-4``, where the float ``DP``'s entries vary by at most +-0.0016.

The *variational lift* of a hybrid loop is the hybrid loop whose state is ``(x, V)``,
``V`` the ``n x k`` derivative of the state with respect to the chart coordinates ``z``:

- in mode ``m`` it flows by ``x' = f_m(x)``, ``V' = Df_m(x) V`` (the variational
  equation);
- event ``e`` from ``a`` with reset ``R`` (the identity if it has none) jumps by
  ``x+ = R(x)``, ``V+ = DR(x) (I - f_a g_x^T / (g_x f_a)) V``, the derivative of the
  section map ``x -> R(phi(tau(x), x))`` that :mod:`.events` applies;
- guards, domains, the section and the parameters are the loop's own.

Started from ``(x*(z), E L)`` (``E L`` the embedding of ``z`` into the state, exact
doubles) its flow carries ``V = Dx / Dz`` exactly, so at the Poincare section
``DP_y = V_y - f_y V_j / f_j`` (the section's saltation, ``x_j`` the section's state).
The lift is carried through its events by the same C^1 Lohner machinery as any model.
Its Lohner set holds ``V`` as ``V(c) + W d`` with ``W`` enclosing the second
derivative over the set, which is a C^2 Lohner set for the loop.  ``DP`` is then the
mean-value form of ``DP_y`` in that set, intersected with the direct enclosure.  On
that box of the compass gait its radius is 0.0038 (``bench/bench_region_variational.py``).

The lift is built from the loop's CasADi serialisations alone, so a certificate names
it by the loop's digest and ``dp_method``.  A lifted event always has a reset (the jump
of ``V``), so the lift crosses no window: a cycle that needs one keeps the C^1
enclosure.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Sequence

import casadi as ca

from .crossing import CrossingError
from .flow import mat_vec
from .spec import BoxImage
from .tape import Tape

__all__ = ["DP_METHODS", "Lift", "lift", "enclose_variational"]

#: how ``DP`` of a box is enclosed: the C^1 Lohner set, or the variational lift
DP_METHODS = ("lohner", "variational")


@dataclass(frozen=True)
class Lift:
    """The variational lift of a loop (module docstring) and, per mode that counts the
    section, the tapes of ``DP_y`` at the section and of its Jacobian in ``(x, V)``."""

    loop: Any  # the lifted HybridLoop
    n: int  # the loop's states
    k: int  # chart coordinates (n - 1)
    dp_at_section: dict[str, tuple[Tape, Tape]]


@lru_cache(maxsize=8)
def lift(loop: Any) -> Lift:
    """The :class:`Lift` of the :class:`~certify.region.loop.HybridLoop` ``loop``,
    built once per process."""
    from .loop import HybridLoop

    n = len(loop.state_names)
    k = n - 1
    j, _, _, sec_modes = loop.section
    x, vv, p = ca.SX.sym("x", n), ca.SX.sym("V", n * k), ca.SX.sym("p", len(loop.params))
    vm, xt = ca.reshape(vv, n, k), ca.vertcat(x, vv)
    flows = {m: loop.function(f"flow:{m}")(x, p) for m in loop.modes}
    keys = dict(loop.functions)
    funcs: list[tuple[str, str]] = []

    def add(key: str, expr: Any) -> None:
        # the key names the function; a mode or guard name ("heel-strike", "swing leg")
        # need not make a valid CasADi name, so the function itself is numbered
        funcs.append((key, ca.Function(f"lift{len(funcs)}", [xt, p],
                                       [ca.densify(expr)]).serialize()))

    dp_at: dict[str, tuple[Tape, Tape]] = {}
    rows = [i for i in range(n) if i != j]
    for m, ndom in zip(loop.modes, loop.domains):
        f = flows[m]
        add(f"flow:{m}", ca.vertcat(f, ca.vec(ca.mtimes(ca.jacobian(f, x), vm))))
        for i in range(ndom):
            add(f"domain:{m}:{i}", loop.function(f"domain:{m}:{i}")(x, p))
        if sec_modes is None or m in sec_modes:
            dpy = ca.vec(vm[rows, :] - ca.mtimes(f[rows] / f[j], vm[j, :]))
            dp_at[m] = (Tape(ca.Function(f"dp_{len(dp_at)}", [xt, p], [ca.densify(dpy)])),
                        Tape(ca.Function(f"ddp_{len(dp_at)}", [xt, p],
                                         [ca.vec(ca.densify(ca.jacobian(dpy, xt)))])))
    for name, source, _, _ in loop.guards:
        g = loop.function(f"guard:{name}")(x, p)
        add(f"guard:{name}", g)
        fa, gx = flows[source], ca.jacobian(g, x)
        salt = ca.SX.eye(n) - ca.mtimes(fa, gx) / ca.mtimes(gx, fa)
        if f"reset:{name}" in keys:
            r = loop.function(f"reset:{name}")(x, p)
            dr = ca.jacobian(r, x)
        else:
            r, dr = x, ca.SX.eye(n)
        add(f"reset:{name}", ca.vertcat(r, ca.vec(ca.mtimes(ca.mtimes(dr, salt), vm))))
    names = tuple(loop.state_names) + tuple(f"d{s}/dz{c + 1}" for c in range(k)
                                            for s in loop.state_names)
    lifted = HybridLoop(tuple(funcs), loop.modes, loop.guards, loop.domains, loop.section,
                        loop.params, names)
    return Lift(lifted, n, k, dp_at)


def enclose_variational(spec: Any, box: Sequence[Any]) -> tuple[BoxImage, tuple[str, ...]]:
    """``P``, ``DP`` (in ``z``) and the return time over ``box`` for the problem ``spec``
    (a :class:`~certify.region.hybrid_map.HybridRegion`) through its variational lift:
    ``(enclosures, sequence of events)``."""
    from flint import arb, arb_mat

    from .events import lohner_start
    from .passage import chart_image, passage, start_set
    from .system_tapes import start_mode, system_tapes

    lf = lift(spec.loop)
    n, k = lf.n, lf.k
    tp = system_tapes(lf.loop, spec.settings.backend)
    big = n + n * k
    if len(box) != k:
        raise ValueError(f"a box of {k} coordinates, got {len(box)}")
    xc, v0, dev, lm, ystar = start_set(spec.centre, spec.basis, tp, box)
    # V(0) = dx/dz = E L: the first k columns of the set's Jacobian, column-major
    vstart = [v0[i, col] for col in range(k) for i in range(n)]
    jac = arb_mat(big, big)
    for a in range(n):
        for b in range(n):
            jac[a, b] = v0[a, b]
    for a in range(n, big):
        jac[a, a] = arb(1)
    ldev = list(dev) + [arb(0)] * (n * k)
    enc = lohner_start(list(xc) + vstart, jac, ldev)
    mode = start_mode(tp, enc.box)
    c, total, seq = passage(tp, enc, mode, spec.settings, spec.max_events)
    last = _mode_at_section(spec.loop, (mode, *seq))
    dpt, ddpt = lf.dp_at_section[last]
    direct = dpt(list(c.image), tp.params)[0]
    centre = dpt(list(c.center_image), tp.params)[0]
    slope = _column_major(ddpt(list(c.image), tp.params)[0], k * k, big)
    moved = mat_vec(slope * c.dp, ldev)  # the product first: its cancellations kept
    dpy_flat = [_meet(a + b, d) for a, b, d in zip(centre, moved, direct)]
    dpy = _column_major(dpy_flat, k, k)
    dpz = lm.inv() * dpy
    return BoxImage(chart_image(c, dpz, dev, lm, ystar, tp.state), dpz, total), (mode, *seq)


def _column_major(flat: Sequence[Any], nrows: int, ncols: int) -> Any:
    """The ``nrows x ncols`` ``arb_mat`` of CasADi's column-major ``flat``."""
    from flint import arb_mat

    out = arb_mat(nrows, ncols)
    for col in range(ncols):
        for r in range(nrows):
            out[r, col] = flat[col * nrows + r]
    return out


def _mode_at_section(loop: Any, seq: Sequence[str]) -> str:
    """The mode in which the sequence ``(start mode, event, ..., section)`` meets the
    section (each event's target, from the guard table)."""
    target = {name: tgt for name, _, tgt, _ in loop.guards}
    mode = seq[0]
    for event in seq[1:-1]:
        if event.startswith("window:"):
            raise CrossingError("the variational lift crosses no window")
        mode = target[event]
    return mode


def _meet(a: Any, b: Any) -> Any:
    """Two rigorous enclosures of one number intersected."""
    if not a.overlaps(b):
        raise CrossingError("disjoint enclosures of one quantity: arithmetic error")
    return a.intersection(b)
