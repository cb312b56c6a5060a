"""C^1 enclosures of a flow over a box: the mean-value (first-order Lohner) form.

For a box ``X0`` with centre ``c`` and deviation ball ``d = X0 - c`` the set at time
``t`` is kept as

    phi(t, X0)  in  p(t) + V(t) d,

with ``p(t)`` a ball vector enclosing the single trajectory ``phi(t, c)`` and ``V(t)``
a ball matrix enclosing ``D phi(t, x)`` for every ``x`` in ``X0``.  One step of length
``h`` multiplies ``V`` by ``J``, a ball matrix enclosing ``D phi(h, y)`` for every ``y``
in the current box (a Taylor step of the variational system ``(y, W)' = (f(y),
Df(y) W)``, ``W(0) = I``, over that box).  Componentwise mean-value theorem: for
``x`` in ``X0``, ``phi(t+h, x) - phi(t+h, c) = N M (x - c)`` with ``M`` in ``V(t)``
and ``N`` in ``J``; and ``D phi(t+h, x) = D phi(h, .) D phi(t, x)`` is in ``J V(t)``
too.  So one ball matrix serves both as the slope of the mean-value form and as the
enclosure of the derivative.  The set itself is never wrapped into a box to be
propagated (the box is only where ``J`` is evaluated), which is what keeps the
enclosure from blowing up (Lohner 1987; Zgliczynski 2002, "C^1 Lohner algorithm").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Sequence

import casadi as ca

from .tape import Tape
from .taylor import Step, StepError, validated_step

__all__ = ["Vectorfield", "vectorfield", "Enclosure", "start", "advance", "Advance",
           "mat_vec", "to_mat", "eye"]


@dataclass(frozen=True)
class Vectorfield:
    """An autonomous smooth vector field ``f(x, p)`` as ball-arithmetic tapes."""

    name: str
    n: int
    f: Tape  # (x, p) -> f
    ext: Tape  # ((x, vec V), p) -> (f, vec(Df V)); vec is column-major
    jac: Tape  # (x, p) -> Df (dense, column-major)
    #: the same ``f`` and ``ext`` compiled to interval C
    #: (:class:`certify.region.compiled.flow.CompiledVectorfield`); ``None``: arb tapes
    compiled: Any = None


def vectorfield(name: str, x: ca.SX, p: ca.SX, f: ca.SX) -> Vectorfield:
    """Tapes of ``f`` (an SX expression in the symbols ``x``, ``p``), of its
    variational system and of its Jacobian."""
    n = x.numel()
    v = ca.SX.sym("V", n, n)
    df = ca.densify(ca.jacobian(f, x))
    ext = ca.vertcat(f, ca.vec(ca.mtimes(df, v)))
    return Vectorfield(
        name, n,
        Tape(ca.Function(f"{name}_f", [x, p], [ca.densify(f)])),
        Tape(ca.Function(f"{name}_ext", [ca.vertcat(x, ca.vec(v)), p], [ca.densify(ext)])),
        Tape(ca.Function(f"{name}_df", [x, p], [ca.vec(df)])),
    )


def to_mat(flat: Sequence[Any], n: int) -> Any:
    """Column-major list of ``n*n`` balls -> ``arb_mat``."""
    from flint import arb_mat

    m = arb_mat(n, n)
    for j in range(n):
        for i in range(n):
            m[i, j] = flat[j * n + i]
    return m


def mat_vec(m: Any, v: Sequence[Any]) -> list[Any]:
    """``m v`` for an ``arb_mat`` and a list of balls (rigorous)."""
    from flint import arb_mat

    out = m * arb_mat(len(v), 1, list(v))
    return [out[i, 0] for i in range(m.nrows())]


def eye(n: int) -> Any:
    """The ``n x n`` identity as an exact ``arb_mat``."""
    from flint import arb_mat

    return arb_mat(n, n, _identity(n))


def _identity(n: int) -> list[Any]:
    from flint import arb

    return [arb(1) if i == j else arb(0) for j in range(n) for i in range(n)]


def _floats(m: Any) -> Any:
    import numpy as np

    return np.array([[float(v.mid()) for v in row] for row in m.tolist()])


def _point(a: Any) -> Any:
    """``arb_mat`` of a float array (exact)."""
    from flint import arb_mat

    return arb_mat([[float(v) for v in row] for row in a])


def _split(m: Any) -> tuple[Any, Any]:
    """``m = c + l``: ``c`` the exact midpoints (an ``arb_mat``), ``l`` the rest."""
    c = _point(_floats(m))
    return c, m - c


@dataclass(frozen=True)
class Enclosure:
    """The set at time ``t`` in Lohner form.

    ``W = [p | V]`` (``n x (n+1)``: the centre's trajectory and the Jacobian) lies in
    ``C + A E`` with ``C`` and ``A`` exact point matrices (``A`` near orthogonal) and
    ``E`` a ball matrix.  A step maps ``W`` to ``[phi(h, p) | J V]`` and is
    re-centred with ``A' = Q(mid(J A))`` (QR), so the errors are carried in a frame
    that turns with the flow instead of being wrapped into a box each step (Lohner's
    QR method).  ``box`` is the ball vector ``p + V d`` with ``d = X0 - c``.
    """

    t: Any  # arb
    base: Any  # C: arb_mat n x (n+1), exact
    frame: Any  # A: arb_mat n x n, exact
    error: Any  # E: arb_mat n x (n+1)
    deviation: tuple[Any, ...]  # d = X0 - c (balls centred at 0)
    box: tuple[Any, ...]

    @property
    def n(self) -> int:
        return len(self.deviation)

    def w(self) -> Any:
        """The ball matrix ``C + A E`` (wrapped once: for evaluation, not propagation)."""
        return self.base + self.frame * self.error

    @property
    def center(self) -> tuple[Any, ...]:
        w = self.w()
        return tuple(w[i, 0] for i in range(self.n))

    @property
    def jac(self) -> Any:
        from flint import arb_mat

        w = self.w()
        return arb_mat([[w[i, j + 1] for j in range(self.n)] for i in range(self.n)])


def _box(center: Sequence[Any], jac: Any, dev: Sequence[Any]) -> tuple[Any, ...]:
    return tuple(c + e for c, e in zip(center, mat_vec(jac, dev)))


def start(x0: Sequence[Any], t0: Any = None) -> Enclosure:
    """The enclosure at ``t0`` of the box ``x0`` (a ball vector)."""
    from flint import arb, arb_mat

    n = len(x0)
    base = arb_mat(n, n + 1)
    for i, x in enumerate(x0):
        base[i, 0] = arb(x.mid())
        base[i, i + 1] = arb(1)
    dev = tuple(arb(0, x.rad()) for x in x0)
    return Enclosure(arb(0) if t0 is None else t0, base, eye(n), arb_mat(n, n + 1), dev,
                     tuple(x0))


@dataclass(frozen=True)
class Advance:
    """One validated step of an enclosure: both Taylor steps, so the set can be
    evaluated at any ``s`` in ``[0, h]`` (:meth:`at`)."""

    before: Enclosure
    center_step: Step  # C^0 step of the trajectory through the point C[:, 0]
    box_step: Step  # C^1 step of the variational system over the box

    @property
    def h(self) -> Any:
        return self.center_step.h

    @cached_property
    def states(self) -> tuple[Any, ...]:
        """Every state of the set over the whole step (the a priori enclosure)."""
        return tuple(self.box_step.enclosure[:self.before.n])

    def _w(self, s: Any) -> Any:
        """Ball matrix enclosing ``[phi(s, p) | D phi(t + s, .)]``: ``[T_s(m) + J A e_p |
        J (C_V + A E_V)]`` with ``J`` enclosing ``D phi(s, .)`` on the box."""
        from flint import arb_mat

        n, enc = self.before.n, self.before
        jay = to_mat(self.box_step.at(s)[n:], n)
        tm = self.center_step.at(s)
        cv = arb_mat([[enc.base[i, j + 1] for j in range(n)] for i in range(n)])
        pt = arb_mat(n, n + 1)
        for i in range(n):
            pt[i, 0] = tm[i]
        jcv = jay * cv
        for i in range(n):
            for j in range(n):
                pt[i, j + 1] = jcv[i, j]
        ja = jay * enc.frame
        return pt, ja

    def center_at(self, s: Any) -> list[Any]:
        """Ball vector enclosing ``phi(t + s, c)`` for the centre ``c`` of ``X0``."""
        pt, ja = self._w(s)
        w = pt + ja * self.before.error
        return [w[i, 0] for i in range(self.before.n)]

    def at(self, s: Any) -> tuple[list[Any], Any]:
        """``(box, jac)``: the set and its Jacobian at ``t + s`` (``s`` in ``[0, h]``,
        a point or an interval); the box is the mean-value form intersected with the
        direct Taylor enclosure of the box.  Each ``s`` is computed once per step (the
        event tests ask for the same instants again; the key is the ball's exact
        midpoint and radius), and every call gets its own copies."""
        from flint import arb, arb_mat

        exact = arb(s)
        if not exact.is_finite():  # no exact key (man_exp); not an instant of a step
            return self._at(s)
        key = (exact.mid().man_exp(), exact.rad().man_exp())
        hit = self._at_memo.get(key)
        if hit is None:
            hit = self._at_memo[key] = self._at(s)
        return list(hit[0]), arb_mat(hit[1])

    def _at(self, s: Any) -> tuple[list[Any], Any]:
        from flint import arb_mat

        n = self.before.n
        pt, ja = self._w(s)
        w = pt + ja * self.before.error
        jac = arb_mat([[w[i, j + 1] for j in range(n)] for i in range(n)])
        mv = _box([w[i, 0] for i in range(n)], jac, self.before.deviation)
        ys = self.box_step.at(s)
        return [_intersect(a, b) for a, b in zip(mv, ys[:n])], jac

    @cached_property
    def _at_memo(self) -> dict[tuple[Any, Any], tuple[list[Any], Any]]:
        return {}

    def end(self) -> Enclosure:
        """The set at the step's end, re-framed (computed once per step: the step is
        immutable, and the event tests and the caller each ask for it)."""
        return self._end

    @cached_property
    def _end(self) -> Enclosure:
        n, enc = self.before.n, self.before
        pt, ja = self._w(self.h)
        base, local = _split(pt)
        frame, error = _reframe(ja, enc.error, local)
        out = Enclosure(enc.t + self.h, base, frame, error, enc.deviation, ())
        box = _box(out.center, out.jac, enc.deviation)
        ys = self.box_step.at(self.h)[:n]
        box = tuple(_intersect(a, b) for a, b in zip(box, ys))
        return Enclosure(out.t, base, frame, error, enc.deviation, box)


#: the largest condition number of a parallelepiped frame (:func:`_frames`)
MAX_FRAME_CONDITION = 1e6


def _reframe(ja: Any, error: Any, local: Any) -> tuple[Any, Any]:
    """``(A', E')`` with ``J A E + L`` in ``A' E'``: of the candidate frames
    (:func:`_frames`) the one whose ``A' E'`` is the narrowest (its widest entry, of the
    set's or its Jacobian's; measured on the hopper's drop tile (0.3, 0.3) +-1e-6 rad:
    the image is 4e-6 wide, 3e-5 with the sum of radii as the measure).  Any invertible
    ``A'`` is sound: the error is re-expressed with the rigorous inverse ``A'^-1`` of
    the exact point matrix."""
    best = None
    for cand in _frames(_floats(ja), error):
        frame = _point(cand)
        inv = frame.inv()
        err = (inv * ja) * error + inv * local
        wrapped = frame * err
        size = max(float(wrapped[i, j].rad()) for i in range(wrapped.nrows())
                   for j in range(wrapped.ncols()))
        if best is None or size < best[0]:
            best = (size, frame, err)
    assert best is not None
    return best[1], best[2]


def _frames(m: Any, error: Any) -> list[Any]:
    """Candidate next frames from ``m = mid(J A)``: the orthogonal factor of ``m`` with
    its columns in decreasing order of the error they carry (the norm of column ``j``
    times the magnitude of row ``j`` of ``E``; Lohner's QR method), and the
    parallelepiped frame ``m`` with unit columns while its condition number is below
    :data:`MAX_FRAME_CONDITION`.

    QR keeps only the first column's direction and folds the others' errors into the
    triangular factor, which on a strongly non-normal flow wraps them every step (the
    hopper in four-leg stance at 0.3 rad tilt, ``d thetaddot / dz = -9.2e3``: a drop
    tile (0.3, 0.3) +-1e-6 rad grew to 1.2 rad/s in 11 ms with plain QR, its float
    sensitivity being 20); the parallelepiped leaves ``A'^-1 J A`` nearly diagonal but
    amplifies new errors by its condition number (Van der Pol's strongly contracting
    cycle).  Neither is best everywhere, so both are tried."""
    import numpy as np

    n = m.shape[0]
    cols = [[float(m[i, j]) for i in range(n)] for j in range(n)]
    norms = [math.sqrt(math.fsum(v * v for v in c)) for c in cols]
    carried = [sum(float(abs(error[i, j]).upper()) for j in range(error.ncols()))
               for i in range(n)]
    order = sorted(range(n), key=lambda j: -(norms[j] * carried[j]))  # stable
    out = [np.array(_gram_schmidt([cols[j] for j in order])[0]).T]
    if all(v > 0 for v in norms) and all(math.isfinite(v) for c in cols for v in c):
        unit = [[v / nv for v in c] for c, nv in zip(cols, norms)]
        diag = _gram_schmidt(unit)[1]
        if min(diag) > 1.0 / MAX_FRAME_CONDITION:  # 1 / min R_ii <= cond: a lower bound
            out.append(np.array(unit).T)
    return out


def _gram_schmidt(cols: list[list[float]]) -> tuple[list[list[float]], list[float]]:
    """``(Q columns, |R_ii|)`` of the columns ``cols`` by modified Gram-Schmidt, twice
    (re-orthogonalised), in Python floats: the same frame on every machine (LAPACK's QR
    may differ in its last bits between CPUs, and ``verify`` recomputes the prover's
    enclosures exactly).  A column dependent on the ones before gets ``R_ii = 0`` and
    the first coordinate axis that the columns before do not span."""
    n = len(cols[0])
    q: list[list[float]] = []
    diag = []
    for c in cols:
        v = _orthogonal(q, c)
        r = math.sqrt(math.fsum(a * a for a in v))
        ok = r > 0 and math.isfinite(r)
        diag.append(r if ok else 0.0)
        if not ok:
            axes = (_orthogonal(q, [float(i == k) for i in range(n)]) for k in range(n))
            v = max(axes, key=lambda a: math.fsum(x * x for x in a))
            r = math.sqrt(math.fsum(a * a for a in v))
        q.append([a / r for a in v])
    return q, diag


def _orthogonal(q: list[list[float]], c: list[float]) -> list[float]:
    """``c`` minus its projections on the orthonormal columns ``q`` (twice)."""
    v = list(c)
    for _ in range(2):
        for u in q:
            d = math.fsum(a * b for a, b in zip(u, v))
            v = [a - d * b for a, b in zip(v, u)]
    return v


def _intersect(a: Any, b: Any) -> Any:
    if not a.overlaps(b):  # two valid enclosures of one set always overlap
        raise StepError("disjoint enclosures of the same set: arithmetic error")
    return a.intersection(b)


def advance(field: Vectorfield, enc: Enclosure, params: Sequence[Any], h: float,
            order: int) -> Advance:
    """A validated step of length at most ``h``: both Taylor steps (the centre's and
    the set's variational one) end with the same length, or :class:`StepError`.

    The variational step starts from the box joined with the centre's ball: the
    mean-value term ``J A E_p`` of the centre needs ``J`` on the segment from the exact
    point ``C[:, 0]`` to the true centre, which lies in that ball but not necessarily in
    the box (the box is intersected with the direct Taylor enclosure of the set).

    A field with :attr:`Vectorfield.compiled` makes both steps in compiled interval C
    (:meth:`certify.region.compiled.flow.CompiledVectorfield.advance`, the same
    contract)."""
    if field.compiled is not None:
        return field.compiled.advance(enc, params, h, order)  # type: ignore[no-any-return]
    n = field.n
    m = [enc.base[i, 0] for i in range(n)]
    start = [b if b.contains(c) else b.union(c) for b, c in zip(enc.box, enc.center)]
    box_step = validated_step(field.ext, start + _identity(n), params, h, order)
    for _ in range(64):  # each retry can only shorten (halvings of h): it terminates
        center_step = validated_step(field.f, m, params, float(box_step.h.mid()), order)
        if center_step.h == box_step.h:
            return Advance(enc, center_step, box_step)
        box_step = validated_step(field.ext, start + _identity(n), params,
                                  float(center_step.h.mid()), order)
        if center_step.h == box_step.h:
            return Advance(enc, center_step, box_step)
    raise StepError(f"{field.name}: the centre's and the set's steps found no common length")


def remainder_size(adv: Advance) -> float:
    """The largest remainder term ``|x_{p+1}(B)| h^{p+1}`` of the two steps (a float
    used only to choose the next step length)."""
    out = 0.0
    for st in (adv.center_step, adv.box_step):
        p1 = len(st.coefficients)
        hp = float(st.h.mid()) ** p1
        out = max(out, max(float(abs(r).upper()) for r in st.remainder) * hp)
    return out
