"""Measurement: does a second-order method remove the stance's excess?

``docs/certified-gait.md`` (*Diagnosis*) finds that the rigorous C^0 image of a drop tile
of half-width ``w`` is ``~110 w^2`` wide in ``z`` against a true ``<= 7.5e-4 w^2``, that
the excess is made in the four-leg stance by the mean-value form ``phi(c) + J(box) d``,
and extrapolates that a second-order method would remove it.  This script measures
that, on the stance alone: one smooth flow (the four-leg mode of the ``symhop`` law,
``certify.region`` tapes, the region code's Taylor settings) from an entry set

    X0 = { c + M d : |d|_inf <= w },   d in R^m,

to a fixed time ``T`` (``c`` the level drop's state 1 ms after its touchdown, ``M`` the
float secant Jacobian of that state in the apex coordinates; ``T`` ends 2 ms before
lift-off).  Three radii per coordinate at ``T``:

(a) **true**: the float engine (``symhop.simulate`` in the four-leg mode, rtol 1e-14)
    from the corners of ``d`` and 200 random points; half the spread;
(b) **C^1**: :func:`certify.region.flow.advance` (the mean-value / C^1 Lohner form the
    region code uses in stance);
(c) **C^2**: ``phi(c + M d) in phi(c) + Dphi(c) M d + 1/2 D^2phi(X0)[M d, M d]``
    (componentwise Taylor with Lagrange remainder, so the tensor is the one over
    ``X0``).  ``phi(c)``, ``Dphi(c) M``: a C^1 Lohner enclosure of the thin set ``{c}``.
    ``H_t = D^2phi_t(X0)[M., M.]`` by the chain rule of one step ``h``:

        H_{t+h} = D^2phi_h(B)[V_t, V_t] + Dphi_h(B) H_t,

    ``B`` the box of the set at ``t``, ``V_t`` the C^1 enclosure of ``Dphi_t(X0) M``,
    ``D^2phi_h(B)[V_t., V_t.]`` a validated Taylor step over ``B`` of the second
    variational system ``(y, U, G)' = (f, Df U, Df G + D^2f[U., U.])``, ``U(0) = V_t``,
    ``G(0) = 0`` (a CasADi SX tape replayed in ``arb``), and ``Dphi_h(B)`` the C^1
    step's.  ``H`` is kept in Lohner's form ``C + A E`` (QR frame) like ``V``;
    ``--plain`` keeps it as a plain ball tensor (wrapping measured).  The C^2 box is
    intersected with the C^1 box of the same run before the next step.

Every true point is checked to lie in each enclosure (within the float error of the
engine, 1e-12 + 1e-11 |x|).  Proves nothing about the hopper; measures the methods.

Run: ``.venv/bin/python bench/region_second_order.py [--w 1e-4 1e-3] [--sets tile 5d]
[--plain]``.  Each enclosure run costs ~0.5-3 min CPU (several hundred Taylor steps);
timings on the shared 2-core machine are noisy.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import os
import time
from fractions import Fraction
from functools import lru_cache
from typing import Any, Sequence

import numpy as np

COORDS = ("z", "theta", "phi", "zdot", "thetadot", "phidot")
FOUR = frozenset(("l1", "l2", "r1", "r2"))
EPS_T = Fraction(1e-18)  # [s] the runs stop this close to T (the last step is T - t)
REJECT = 1e3  # a step whose remainder exceeds REJECT * tol is retried at half the length


@dataclasses.dataclass(frozen=True)
class EntrySet:
    """``X0 = {c + M d : |d|_inf <= w}`` at the stance entry (state order ``COORDS``)."""

    name: str
    centre: np.ndarray  # (6,)
    basis: np.ndarray  # (6, m)
    w: float  # half-width of d
    t_end: float  # [s] stance time T
    tile: float  # the drop tile's (or apex box's) half-width this set stands for


@dataclasses.dataclass(frozen=True)
class Radii:
    """Per-coordinate radii at ``T`` of one method, its CPU time and step count."""

    rad: np.ndarray | None  # None: the method failed (``error`` says why)
    cpu: float
    steps: int
    error: str = ""
    lo: np.ndarray | None = None  # the enclosure's bounds (for the containment check)
    hi: np.ndarray | None = None
    quad: tuple[np.ndarray, np.ndarray] | None = None  # C^2: radius of 1/2 H[d, d] from
    # H's midpoint, and from H's radius (wrapping and the box-wide evaluation)


# ---------------------------------------------------------------- float side (the truth)

def float_setup() -> tuple[Any, Any, np.ndarray, np.ndarray, float, float]:
    """``(hopper, config, c, M5, T, t_stop)``: the level drop's state 1 ms after
    touchdown, the secant Jacobian of that state in the apex coordinates (z, theta, phi,
    thetadot, phidot; step 1e-6), the stance time ``T`` from there, and the time after
    the apex where every measurement stops (2 ms before the level drop's lift-off)."""
    from symhop import simulate
    from symhop.engine import DEFAULT
    from symhop.hopper import build_hopper, make_controller

    hopper = build_hopper(controller=make_controller("symhop"))
    cfg = DEFAULT.with_(rtol=1e-14, atol=1e-16, event_tol=1e-14)
    x0 = np.asarray(hopper.initial_state(3.5), float)
    ev = simulate(hopper.system, x0, 1.2, config=cfg).events
    t_td, t_lo = ev[0].time, ev[1].time
    t_e = t_td + 1e-3

    def at_entry(a: np.ndarray) -> np.ndarray:
        y = np.array([a[0], a[1], a[2], 0.0, a[3], a[4]])
        tr = simulate(hopper.system, y, t_e, config=cfg)
        return np.asarray(tr.x[-1], float)

    a0 = np.array([3.5, 0, 0, 0, 0.0])
    s = 1e-6
    m5 = np.column_stack([(at_entry(a0 + s * e) - at_entry(a0 - s * e)) / (2 * s)
                          for e in np.eye(5)])
    return hopper, cfg, at_entry(a0), m5, t_lo - t_e - 2e-3, t_lo - 2e-3


def sample_deviations(m: int, w: float, n: int = 200) -> np.ndarray:
    """The corners of ``[-w, w]^m`` and ``n`` uniform random points (seeded)."""
    rng = np.random.default_rng(7)
    corners = np.array(list(itertools.product((-w, w), repeat=m)))
    return np.vstack([corners, rng.uniform(-w, w, (n, m))])


def true_images(hopper: Any, cfg: Any, es: EntrySet, t_end: float,
                ds: np.ndarray) -> np.ndarray:
    """``phi_T(c + M d)`` for each row ``d`` (the float engine in the four-leg mode; a
    run that leaves the mode before ``T`` is an error: the set is not in stance)."""
    from symhop import Status, simulate
    from symhop.hopper.model import contact_name

    mode = contact_name(FOUR)
    out = []
    for d in ds:
        tr = simulate(hopper.system, es.centre + es.basis @ d, t_end, mode=mode, config=cfg)
        if tr.events or tr.status is not Status.COMPLETED or abs(tr.t[-1] - t_end) > 1e-15:
            raise RuntimeError(f"{es.name}: a point leaves the four-leg stance before T "
                               f"({tr.status}, {len(tr.events)} events)")
        out.append(np.asarray(tr.x[-1], float))
    return np.array(out)


# ------------------------------------------------------------------ ball-arithmetic side

@lru_cache(maxsize=1)
def stance() -> tuple[Any, Any, Any]:
    """``(tapes, four-leg field, settings)`` exactly as the region code builds them."""
    from certify.region.hopper_map import HopperRegion, hopper_tapes

    spec = HopperRegion()
    tp, _ = hopper_tapes(spec)
    return tp, tp.field(FOUR), spec.settings


@lru_cache(maxsize=4)
def second_variational(m: int) -> Any:
    """Tape of ``(y, U, G)' = (f, Df U, Df G_ab + D^2f[U e_a, U e_b])`` (``U``: n x m,
    ``G``: n x m(m+1)/2, pairs ``a <= b``), for the four-leg flow, built in CasADi."""
    import casadi as ca

    from certify.region.tape import Tape

    tp, _, _ = stance()
    x, p = tp.x, tp.p
    n = x.numel()
    f = tp.flow_expr(FOUR)
    u = ca.SX.sym("U", n, m)
    pairs = _pairs(m)
    g = ca.SX.sym("G", n, len(pairs))
    fu = ca.jtimes(f, x, u)  # Df U (forward mode: cheaper than Hessians, 4x at m = 2)
    d2 = ca.horzcat(*[ca.jtimes(fu[:, a], x, u[:, b]) for a, b in pairs])
    rhs = ca.vertcat(f, ca.vec(fu), ca.vec(ca.jtimes(f, x, g) + d2))
    z = ca.vertcat(x, ca.vec(u), ca.vec(g))
    return Tape(ca.Function(f"stance_c2_{m}", [z, p], [ca.densify(rhs)], {"cse": True}))


def _pairs(m: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(m) for b in range(a, m)]


def _enclosure(es: EntrySet, thin: bool) -> Any:
    """The :class:`certify.region.flow.Enclosure` of ``X0`` (``thin``: of ``{c}``, with
    the same ``M`` so that its Jacobian is ``Dphi(c) M``).  ``M`` is padded to n x n with
    zero columns whose deviations are zero."""
    from flint import arb, arb_mat

    from certify.region.flow import Enclosure, eye, mat_vec

    n, m = es.basis.shape
    base = arb_mat(n, n + 1)
    for i in range(n):
        base[i, 0] = arb(float(es.centre[i]))
        for j in range(m):
            base[i, j + 1] = arb(float(es.basis[i, j]))
    dev = tuple(arb(0) if thin or j >= m else arb(0, es.w) for j in range(n))
    mv = mat_vec(arb_mat([[base[i, j + 1] for j in range(n)] for i in range(n)]), dev)
    box = tuple(base[i, 0] + mv[i] for i in range(n))
    return Enclosure(arb(0), base, eye(n), arb_mat(n, n + 1), dev, box)


def _advance(enc: Any, h: float, tol: float) -> tuple[Any, float]:
    """A C^1 step of at most ``h`` whose remainder is at most ``REJECT * tol`` (the region
    code's :func:`advance`; the retry only chooses the length, every step is valid)."""
    from certify.region.flow import advance, remainder_size

    tp, field, s = stance()
    while True:
        adv = advance(field, enc, tp.params, h, s.order)
        if remainder_size(adv) <= REJECT * tol or h < 1e-8:
            return adv, float(adv.h.mid())
        h = 0.5 * float(adv.h.mid())


def _next(adv: Any, h: float, left: Fraction) -> float:
    from certify.region.crossing import _next_h

    _, _, s = stance()
    return min(_next_h(adv, s.tol, h), float(left))


def run_c1(es: EntrySet, t_end: float) -> Radii:
    """(b): the C^1 mean-value enclosure of ``phi_T(X0)``."""
    _, _, s = stance()
    t0 = time.process_time()
    enc, t, h, steps = _enclosure(es, thin=False), Fraction(0), 1e-4, 0
    try:
        while Fraction(t_end) - t > EPS_T:
            adv, used = _advance(enc, min(h, float(Fraction(t_end) - t)), s.tol)
            enc, t, steps = adv.end(), t + Fraction(used), steps + 1
            h = _next(adv, used, Fraction(t_end) - t)
    except (RuntimeError, ValueError) as exc:
        return Radii(None, time.process_time() - t0, steps, f"{type(exc).__name__}: {exc}")
    return _radii(enc.box, time.process_time() - t0, steps)


def _radii(box: Sequence[Any], cpu: float, steps: int) -> Radii:
    return Radii(np.array([float(v.rad()) for v in box]), cpu, steps,
                 lo=np.array([float(v.lower()) for v in box]),
                 hi=np.array([float(v.upper()) for v in box]))


def _lohner(form: tuple[Any, Any, Any], jay: Any, add: Any, plain: bool
            ) -> tuple[Any, Any, Any]:
    """``H' = J H + add`` with ``H = C + A E``: ``C' + A' E'`` with ``A' = Q(mid(J A))``
    (QR), the error carried in the turning frame (Lohner); ``plain``: ``H`` as one ball
    matrix (``C`` = ``H``, ``A`` = ``E`` = ``None``)."""
    from certify.region.flow import _floats, _point, _split

    base, frame, error = form
    if plain:
        return jay * base + add, None, None
    c, local = _split(jay * base + add)
    ja = jay * frame
    a = _point(np.linalg.qr(_floats(ja))[0])
    inv = a.inv()
    return c, a, (inv * ja) * error + inv * local


def _tensor(form: tuple[Any, Any, Any]) -> Any:
    base, frame, error = form
    return base if frame is None else base + frame * error


def _c2_box(centre: Sequence[Any], jac: Any, hess: Any, m: int, w: float) -> list[Any]:
    """``p + A d + 1/2 H[d, d]`` over ``|d|_inf <= w``: ``d_a^2`` in ``[0, w^2]`` and
    ``d_a d_b`` in ``[-w^2, w^2]`` (each pair ``a < b`` counted twice, hence no 1/2)."""
    from flint import arb

    d, sq, cross = arb(0, w), arb(0).union(arb(w) * arb(w)), arb(0, 1) * arb(w) * arb(w)
    out = []
    for i, p in enumerate(centre):
        acc = p + sum((jac[i, j] * d for j in range(m)), arb(0))
        for q, (a, b) in enumerate(_pairs(m)):
            acc += hess[i, q] * (sq / 2 if a == b else cross)
        out.append(acc)
    return out


def _c2_step(enc_v: Any, enc_c: Any, m: int, h: float) -> tuple[Any, Any, Any]:
    """One step of the three enclosures with one common length: the C^1 step over the
    box, the thin step of the centre, the second-variational step over the box
    (``U(0) = V``, ``G(0) = 0``).  Returns ``(adv_v, adv_c, K)``, ``K`` the n x q ball
    matrix enclosing ``D^2phi_h(B)[V e_a, V e_b]``."""
    from flint import arb, arb_mat

    from certify.region.flow import advance
    from certify.region.taylor import validated_step

    tp, field, s = stance()
    n = enc_v.n
    jac = enc_v.jac
    u0 = [jac[i, j] for j in range(m) for i in range(n)]
    zeros = [arb(0)] * (n * len(_pairs(m)))
    while True:
        adv_v, h = _advance(enc_v, h, s.tol)
        adv_c = advance(field, enc_c, tp.params, h, s.order)
        st = validated_step(second_variational(m), list(enc_v.box) + u0 + zeros, tp.params,
                            float(adv_c.h.mid()), s.order)
        if adv_c.h == adv_v.h and st.h == adv_v.h:
            break
        h = float(st.h.mid()) if st.h != adv_v.h else float(adv_c.h.mid())
    g = st.at(st.h)[n + n * m:]
    q = len(_pairs(m))
    return adv_v, adv_c, arb_mat([[g[k * n + i] for k in range(q)] for i in range(n)])


def run_c2(es: EntrySet, t_end: float, plain: bool = False) -> tuple[Radii, np.ndarray]:
    """(c): the second-order enclosure of ``phi_T(X0)``; also the linear part's radius
    ``sum_j |Dphi_T(c) M|_ij w`` (float) for the table."""
    from flint import arb_mat

    from certify.region.flow import _intersect, eye, to_mat

    _, _, s = stance()
    n, m = es.basis.shape
    q = len(_pairs(m))
    t0 = time.process_time()
    enc_v, enc_c = _enclosure(es, thin=False), _enclosure(es, thin=True)
    form: tuple[Any, Any, Any] = (arb_mat(n, q), None if plain else eye(n), arb_mat(n, q))
    t, h, steps = Fraction(0), 1e-4, 0
    try:
        while Fraction(t_end) - t > EPS_T:
            adv_v, adv_c, kvv = _c2_step(enc_v, enc_c, m, min(h, float(Fraction(t_end) - t)))
            used = float(adv_v.h.mid())
            jay = to_mat(adv_v.box_step.at(adv_v.h)[n:], n)
            form = _lohner(form, jay, kvv, plain)
            enc_c, nxt = adv_c.end(), adv_v.end()
            box = _c2_box(enc_c.center, enc_c.jac, _tensor(form), m, es.w)
            both = tuple(_intersect(a, b) for a, b in zip(box, nxt.box))
            enc_v = dataclasses.replace(nxt, box=both)
            t, steps = t + Fraction(used), steps + 1
            h = _next(adv_v, used, Fraction(t_end) - t)
    except (RuntimeError, ValueError) as exc:
        return (Radii(None, time.process_time() - t0, steps, f"{type(exc).__name__}: {exc}"),
                np.full(n, np.nan))
    a = np.array([[float(enc_c.jac[i, j].mid()) for j in range(m)] for i in range(n)])
    out = _radii(box, time.process_time() - t0, steps)
    return dataclasses.replace(out, quad=_quad_parts(_tensor(form), m, es.w)), \
        np.abs(a).sum(1) * es.w


def _quad_parts(hess: Any, m: int, w: float) -> tuple[np.ndarray, np.ndarray]:
    """Radii of ``1/2 H[d, d]`` due to ``mid(H)`` and to ``rad(H)`` (floats, for the
    table: a diagonal pair spans ``[0, w^2]/2``, an off-diagonal one ``[-w^2, w^2]``)."""
    diag = np.array([a == b for a, b in _pairs(m)])
    mid = np.array([[abs(float(hess[i, q].mid())) for q in range(len(diag))]
                    for i in range(hess.nrows())])
    rad = np.array([[float(hess[i, q].rad()) for q in range(len(diag))]
                    for i in range(hess.nrows())])
    # radius of H_aa [0, w^2] / 2: |mid| w^2 / 4 from the midpoint, rad w^2 / 2 at most
    # from the radius; of H_ab [-w^2, w^2]: |mid| w^2 and rad w^2
    return (mid @ np.where(diag, w * w / 4, w * w),
            rad @ np.where(diag, w * w / 2, w * w))


# ------------------------------------------------------------------------------- driver

def outside(r: Radii, pts: np.ndarray) -> int:
    """How many true points lie outside the enclosure (beyond the float engine's error)."""
    if r.lo is None or r.hi is None:
        return 0
    slack = 1e-12 + 1e-11 * np.abs(pts)
    return int(np.sum(np.any((pts < r.lo - slack) | (pts > r.hi + slack), axis=1)))


def fit(ws: Sequence[float], rs: Sequence[float]) -> tuple[float, float, float] | None:
    """``r = c0 w + c2 w^2 + c3 w^3``, least squares in relative error (needs 3 widths)."""
    ok = [(w, r) for w, r in zip(ws, rs) if np.isfinite(r)]
    if len(ok) < 3:
        return None
    w = np.array([o[0] for o in ok])
    r = np.array([o[1] for o in ok])
    a = np.column_stack([w, w ** 2, w ** 3]) / r[:, None]
    c = np.linalg.lstsq(a, np.ones_like(r), rcond=None)[0]
    return float(c[0]), float(c[1]), float(c[2])


def _fmt(v: np.ndarray | None) -> str:
    return "  failed" if v is None else " ".join(f"{x:8.2g}" for x in v)


def measure(hopper: Any, cfg: Any, es: EntrySet, plain: bool
            ) -> dict[str, np.ndarray | None]:
    """One entry set: print (a), the linear part, (b), (c); return the radii by method."""
    t0 = time.process_time()
    ds = sample_deviations(es.basis.shape[1], es.w)
    pts = true_images(hopper, cfg, es, es.t_end, ds)
    true = (pts.max(0) - pts.min(0)) / 2
    t_true = time.process_time() - t0
    c1 = run_c1(es, es.t_end)
    c2, lin = run_c2(es, es.t_end, plain)
    print(f"{es.name}: w = {es.tile:g}, T = {es.t_end:.6f} s")
    print(f"  (a) true   {_fmt(true)}  ({len(ds)} points, {t_true:.1f} s CPU)")
    print(f"      linear {_fmt(lin)}  (|Dphi_T(c) M| w, float)")
    for tag, r in (("(b) C^1 ", c1), ("(c) C^2 ", c2)):
        extra = (f"  {r.error}" if r.rad is None else
                 f"  ({r.cpu:.0f} s CPU, {r.steps} steps, {outside(r, pts)} points outside)")
        print(f"  {tag}   {_fmt(r.rad)}{extra}", flush=True)
    if c2.quad is not None:
        print(f"      C^2 quadratic term from mid(H) {_fmt(c2.quad[0])}")
        print(f"      C^2 quadratic term from rad(H) {_fmt(c2.quad[1])}")
    return {"true": true, "C^1": c1.rad, "C^2": c2.rad}


def _pick(rad: np.ndarray | None, k: int | None) -> float:
    """Coordinate ``k`` of ``rad`` (``None``: the largest); NaN for a failed run."""
    if rad is None:
        return float("nan")
    return float(np.max(rad) if k is None else rad[k])


class _Entered(Exception):
    """Raised by the spy below with the enclosure after the first touchdown window."""


def window_box(w: float, t_stop: float) -> EntrySet:
    """The region code's own stance entry: the box of the C^0 enclosure of the drop tile
    ``{3.5} x [-w, w]^2 x {0}^2`` just after the touchdown window ends (every leg proven
    in contact), written as ``mid + diag(rad) d``, ``|d|_inf <= 1`` (radii rounded up).
    ``t_stop``: the time after the apex where the stance measurement stops."""
    import math

    from flint import arb

    import certify.region.window as window
    from certify.region.contacts import CONTACT
    from certify.region.hopper_map import HopperRegion, enclose_hopper_box
    from certify.region.intervals import ball_of

    step = window.window_step

    def spy(tp: Any, enc: Any, status: dict[str, str], h: float,
            fresh: frozenset = frozenset()) -> Any:
        out = step(tp, enc, status, h, fresh)
        if all(st == CONTACT for st in out[1].values()):
            raise _Entered(out[0])
        return out

    window.window_step = spy  # read-only use: the module is restored below
    try:
        enclose_hopper_box(HopperRegion(), [arb(3.5), ball_of(-w, w), ball_of(-w, w),
                                            arb(0), arb(0)], derivative=False)
        raise RuntimeError("the enclosure reached the apex without a stance")
    except _Entered as got:
        enc = got.args[0]
    finally:
        window.window_step = step
    mid = np.array([float(v.mid()) for v in enc.box])
    # the radius reaches both ends from the rounded midpoint, plus 4 ulp for the roundings
    rad = [max(float(v.upper()) - m, m - float(v.lower())) for v, m in zip(enc.box, mid)]
    rad = [r + 4 * math.ulp(abs(m) + r) for r, m in zip(rad, mid)]
    return EntrySet(f"window box (drop tile +-{w:g}, region code)", mid, np.diag(rad), 1.0,
                    t_stop - float(enc.t.mid()), w)


def entry_sets(c: np.ndarray, m5: np.ndarray, t_end: float, t_stop: float,
               names: Sequence[str], ws: Sequence[float]) -> list[EntrySet]:
    bases = {"tile": m5[:, [1, 2]], "5d": m5}
    labels = {"tile": "drop tile (theta0, phi0) at stance entry",
              "5d": "5-D apex box (z, theta, phi, rates) at stance entry"}
    out = []
    for k in names:
        for w in ws:
            out.append(window_box(w, t_stop) if k == "window" else
                       EntrySet(labels[k], c, bases[k], w, t_end, w))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--w", type=float, nargs="+", default=[1e-5, 1e-4, 1e-3, 1e-2],
                    help="half-widths of the apex-coordinate deviations (default: %(default)s)")
    ap.add_argument("--sets", nargs="+", choices=("tile", "5d", "window"), default=["tile"],
                    help="entry sets: the drop tile's two directions, the 5-D apex box, or "
                         "the region code's box after the touchdown window (6-D, slow)")
    ap.add_argument("--plain", action="store_true",
                    help="keep the second-derivative tensor as a plain ball tensor (no QR)")
    args = ap.parse_args()
    if any(not (0 < w <= 0.05) for w in args.w):
        ap.error("--w: half-widths must be in (0, 0.05]")
    wall = time.perf_counter()
    hopper, cfg, c, m5, t_end, t_stop = float_setup()
    print(f"stance entry c = level drop 1 ms after touchdown (window boxes: where the "
          f"window ends); load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"radii per coordinate at T: {' '.join(f'{k:>8s}' for k in COORDS)}")
    results: dict[str, list[tuple[float, dict[str, np.ndarray | None]]]] = {}
    for kind in args.sets:
        for es in entry_sets(c, m5, t_end, t_stop, [kind], args.w):
            results.setdefault(kind, []).append((es.tile, measure(hopper, cfg, es, args.plain)))
    print("\nfit r(w) = c0 w + c2 w^2 + c3 w^3 (relative least squares over the widths)")
    for kind, rows in results.items():
        for meth in ("true", "C^1", "C^2"):
            for k in (0, 3, None):
                cs = fit([w for w, _ in rows], [_pick(r[meth], k) for _, r in rows])
                label = "max" if k is None else COORDS[k]
                if cs is not None:
                    print(f"  {kind:6s} {meth:4s} {label:5s} c0 {cs[0]:9.3g}  "
                          f"c2 {cs[1]:9.3g}  c3 {cs[2]:9.3g}")
    print(f"\n{time.perf_counter() - wall:.0f} s wall; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
