"""Measurement: does a second-order method remove the stance's excess?

``docs/certified-gait.md`` (*What makes it tight*): the rigorous C^0 image of a drop tile of
half-width ``w`` is ``~110 w^2`` wide in ``z`` (true ``<= 7.5e-4 w^2``), the excess is
made in the four-leg stance by the mean-value form ``phi(c) + J(box) d``, and a
second-order method is extrapolated to remove it.  Measured here on the stance alone
(the ``symhop`` law's four-leg flow, ``certify.region`` tapes and Taylor settings), from
``X0 = {c + M d : |d|_inf <= w}`` (``c``: the level drop 1 ms after touchdown; ``M``:
the float secant Jacobian of that state in the apex coordinates) to a time ``T``
(2 ms before lift-off), per coordinate:

(a) **true**: half the spread of the float engine (four-leg mode, rtol 1e-14) from the
    corners of ``d`` and 200 random points;
(b) **C^1**: :func:`certify.region.flow.advance` steps (the region code's stance);
(c) **C^2**: ``phi(c + M d) in phi(c) + Dphi(c) M d + 1/2 H[d, d]`` (Lagrange
    remainder per component), ``phi(c)``, ``Dphi(c) M`` from a C^1 enclosure of ``{c}``
    and ``H`` enclosing ``D^2phi_T(X0)[M., M.]`` by the chain rule per step,
    ``H_{t+h} = D^2phi_h(B)[V_t., V_t.] + Dphi_h(B) H_t`` (``B`` the set's box, ``V_t``
    the C^1 enclosure of ``Dphi_t(X0) M``); the first term is a validated Taylor step over
    ``B`` of ``(y, U, G)' = (f, Df U, Df G + D^2f[U., U.])``, ``U(0) = V_t``, ``G(0) = 0``
    (CasADi SX replayed in ``arb``).  ``H`` is kept in Lohner's QR form like ``V``
    (``--plain``: a plain ball tensor); the C^2 box meets the C^1 box each step.

Every true point is checked inside each enclosure (slack 1e-12 + 1e-11 |x|).  Run
``.venv/bin/python bench/region_second_order.py [--w 1e-4 1e-3] [--sets tile 5d window]
[--plain]``: per width ~40 s CPU (C^1) and 2-4 min (C^2, tile; 5-D and 6-D windows more).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import os
import time
from fractions import Fraction
from functools import lru_cache
from typing import Any, Sequence

import casadi as ca
import numpy as np
from flint import arb, arb_mat

import certify.region.flow as flow
import certify.region.window as window
from certify.region.contact_map import ContactRegion, contact_tapes, enclose_contact_box
from certify.region.contacts import CONTACT
from certify.region.crossing import _next_h
from certify.region.intervals import ball_of
from certify.region.tape import Tape
from certify.region.taylor import validated_step
from symhop import Status, simulate
from symhop.engine import DEFAULT
from symhop.hopper.model import contact_name
from symhop.models import load_model

COORDS = ("z", "theta", "phi", "zdot", "thetadot", "phidot")
FOUR = frozenset(("l1", "l2", "r1", "r2"))
SYMHOP = {"controller": "symhop"}  # the law whose stance is measured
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
    lo: np.ndarray | None = None  # bounds, for the containment check
    hi: np.ndarray | None = None
    quad: tuple[np.ndarray, ...] = ()  # C^2: the radius of 1/2 H[d, d] from mid(H), rad(H)


def float_setup() -> tuple[Any, Any, np.ndarray, np.ndarray, float]:
    """``(hopper, config, c, M5, T)``: the level drop's state 1 ms after touchdown, the
    secant Jacobian of that state in the apex coordinates (z, theta, phi, thetadot,
    phidot; step 1e-6), and the stance time ``T`` from there (to 2 ms before lift-off)."""
    hopper = load_model("hopper", SYMHOP).the_hopper
    cfg = DEFAULT.with_(rtol=1e-14, atol=1e-16, event_tol=1e-14)
    ev = simulate(hopper.system, hopper.initial_state(3.5), 1.2, config=cfg).events
    t_lo, t_e = ev[1].time, ev[0].time + 1e-3

    def at_entry(a: np.ndarray) -> np.ndarray:  # apex chart (zdot = 0) -> state at t_e
        y = np.array([a[0], a[1], a[2], 0.0, a[3], a[4]])
        return np.asarray(simulate(hopper.system, y, t_e, config=cfg).x[-1], float)

    a0, s = np.array([3.5, 0, 0, 0, 0.0]), 1e-6
    m5 = np.column_stack([(at_entry(a0 + s * e) - at_entry(a0 - s * e)) / (2 * s)
                          for e in np.eye(5)])
    return hopper, cfg, at_entry(a0), m5, t_lo - t_e - 2e-3


def sample_deviations(m: int, w: float, n: int = 200) -> np.ndarray:
    """The corners of ``[-w, w]^m`` and ``n`` uniform random points (seeded)."""
    rng = np.random.default_rng(7)
    corners = np.array(list(itertools.product((-w, w), repeat=m)))
    return np.vstack([corners, rng.uniform(-w, w, (n, m))])


def true_images(hopper: Any, cfg: Any, es: EntrySet, ds: np.ndarray) -> np.ndarray:
    """``phi_T(c + M d)`` per row ``d`` (float engine, four-leg mode; leaving it is an
    error: the set is then not in stance)."""
    mode, out = contact_name(FOUR), []
    for d in ds:
        tr = simulate(hopper.system, es.centre + es.basis @ d, es.t_end, mode=mode, config=cfg)
        if tr.events or tr.status is not Status.COMPLETED or abs(tr.t[-1] - es.t_end) > 1e-15:
            raise RuntimeError(f"{es.name}: a point leaves the four-leg stance before T "
                               f"({tr.status}, {len(tr.events)} events)")
        out.append(np.asarray(tr.x[-1], float))
    return np.array(out)


@lru_cache(maxsize=1)
def stance() -> tuple[Any, Any, Any]:
    """``(tapes, four-leg field, settings)`` exactly as the region code builds them."""
    tp, _ = contact_tapes(region := ContactRegion.of(load_model("hopper", SYMHOP)))
    return tp, tp.field(FOUR), region.settings


@lru_cache(maxsize=4)
def second_variational(m: int) -> Any:
    """Tape of ``(y, U, G)' = (f, Df U, Df G_ab + D^2f[U e_a, U e_b])`` (``U``: n x m,
    ``G``: n x m(m+1)/2, pairs ``a <= b``), for the four-leg flow, built in CasADi."""
    tp, _, _ = stance()
    x, p, f, pairs = tp.x, tp.p, tp.flow_expr(FOUR), _pairs(m)
    u, g = ca.SX.sym("U", x.numel(), m), ca.SX.sym("G", x.numel(), len(pairs))
    fu = ca.jtimes(f, x, u)  # Df U (forward mode: cheaper than Hessians, 4x at m = 2)
    d2 = ca.horzcat(*[ca.jtimes(fu[:, a], x, u[:, b]) for a, b in pairs])
    rhs = ca.densify(ca.vertcat(f, ca.vec(fu), ca.vec(ca.jtimes(f, x, g) + d2)))
    z = ca.vertcat(x, ca.vec(u), ca.vec(g))
    return Tape(ca.Function(f"stance_c2_{m}", [z, p], [rhs], {"cse": True}))


def _pairs(m: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(m) for b in range(a, m)]


def _enclosure(es: EntrySet, thin: bool) -> Any:
    """The :class:`certify.region.flow.Enclosure` of ``X0`` (``thin``: of ``{c}``, its
    Jacobian then ``Dphi(c) M``); ``M`` padded to n x n by columns of zero deviation."""
    n, m = es.basis.shape
    pad = np.hstack([es.centre[:, None], es.basis, np.zeros((n, n - m))])
    base = arb_mat([[float(v) for v in row] for row in pad])  # doubles: exact
    dev = tuple(arb(0) if thin or j >= m else arb(0, es.w) for j in range(n))
    mv = flow.mat_vec(arb_mat([[base[i, j + 1] for j in range(n)] for i in range(n)]), dev)
    box = tuple(base[i, 0] + mv[i] for i in range(n))
    return flow.Enclosure(arb(0), base, flow.eye(n), arb_mat(n, n + 1), dev, box)


def _advance(enc: Any, h: float) -> tuple[Any, float]:
    """A C^1 step of at most ``h`` whose remainder is at most ``REJECT * tol`` (the region
    code's :func:`advance`; the retry only chooses the length, every step is valid)."""
    tp, field, s = stance()
    while True:
        adv = flow.advance(field, enc, tp.params, h, s.order)
        if flow.remainder_size(adv) <= REJECT * s.tol or h < 1e-8:
            return adv, float(adv.h.mid())
        h = 0.5 * float(adv.h.mid())


def _next(adv: Any, h: float, left: Fraction) -> float:
    """The region code's next step length (:func:`certify.region.crossing._next_h`)."""
    return min(_next_h(adv, stance()[2].tol, h), float(left))


def run_c1(es: EntrySet, t_end: float) -> Radii:
    """(b): the C^1 mean-value enclosure of ``phi_T(X0)``."""
    t0 = time.process_time()
    enc, t, h, steps = _enclosure(es, thin=False), Fraction(0), 1e-4, 0
    try:
        while Fraction(t_end) - t > EPS_T:
            adv, used = _advance(enc, min(h, float(Fraction(t_end) - t)))
            enc, t, steps = adv.end(), t + Fraction(used), steps + 1
            h = _next(adv, used, Fraction(t_end) - t)
    except (RuntimeError, ValueError) as exc:
        return Radii(None, time.process_time() - t0, steps, f"{exc}")
    return _radii(enc.box, time.process_time() - t0, steps)


def _radii(box: Sequence[Any], cpu: float, steps: int) -> Radii:
    lo, hi = (np.array([float(getattr(v, e)()) for v in box]) for e in ("lower", "upper"))
    return Radii(np.array([float(v.rad()) for v in box]), cpu, steps, lo=lo, hi=hi)


def _lohner(form: tuple[Any, Any, Any], jay: Any, add: Any, plain: bool
            ) -> tuple[Any, Any, Any]:
    """``H' = J H + add`` with ``H = C + A E``: ``C' + A' E'`` with ``A' = Q(mid(J A))``
    (QR), the error carried in the turning frame (Lohner); ``plain``: ``H`` as one ball
    matrix ``C`` (``A = I``, ``E = 0`` throughout)."""
    base, frame, error = form
    if plain:
        return jay * base + add, frame, error
    (c, local), ja = flow._split(jay * base + add), jay * frame
    a = flow._point(np.linalg.qr(flow._floats(ja))[0])
    return c, a, (a.inv() * ja) * error + a.inv() * local


def _c2_box(centre: Sequence[Any], jac: Any, hess: Any, m: int, w: float) -> list[Any]:
    """``p + A d + 1/2 H[d, d]`` over ``|d|_inf <= w``: ``d_a^2`` in ``[0, w^2]`` and
    ``d_a d_b`` in ``[-w^2, w^2]`` (each pair ``a < b`` counted twice, hence no 1/2)."""
    d, sq, cross = arb(0, w), arb(0).union(arb(w) * arb(w)), arb(0, 1) * arb(w) * arb(w)
    wts = [sq / 2 if a == b else cross for a, b in _pairs(m)]
    return [p + sum((jac[i, j] * d for j in range(m)), arb(0))
            + sum((hess[i, q] * v for q, v in enumerate(wts)), arb(0))
            for i, p in enumerate(centre)]


def _c2_step(enc_v: Any, enc_c: Any, m: int, h: float) -> tuple[Any, Any, Any]:
    """Three steps of one common length: C^1 over the box, C^1 of the centre, and the
    second-variational step over the box (``U(0) = V``, ``G(0) = 0``); returns ``(adv_v,
    adv_c, K)``, ``K`` the n x q ball matrix enclosing ``D^2phi_h(B)[V e_a, V e_b]``."""
    tp, field, s = stance()
    n, jac, q = enc_v.n, enc_v.jac, len(_pairs(m))
    z0 = list(enc_v.box) + [jac[i, j] for j in range(m) for i in range(n)] + [arb(0)] * (n * q)
    while True:
        adv_v, h = _advance(enc_v, h)
        adv_c = flow.advance(field, enc_c, tp.params, h, s.order)
        st = validated_step(second_variational(m), z0, tp.params, float(adv_c.h.mid()),
                            s.order)
        if adv_c.h == adv_v.h and st.h == adv_v.h:
            break
        h = float(st.h.mid()) if st.h != adv_v.h else float(adv_c.h.mid())
    g = st.at(st.h)[n + n * m:]
    return adv_v, adv_c, arb_mat([[g[k * n + i] for k in range(q)] for i in range(n)])


def run_c2(es: EntrySet, t_end: float, plain: bool = False) -> tuple[Radii, np.ndarray]:
    """(c): the second-order enclosure of ``phi_T(X0)``; also the linear part's radius
    ``sum_j |Dphi_T(c) M|_ij w`` (float) for the table."""
    n, m = es.basis.shape
    q, t0 = len(_pairs(m)), time.process_time()
    enc_v, enc_c = _enclosure(es, thin=False), _enclosure(es, thin=True)
    form = (arb_mat(n, q), flow.eye(n), arb_mat(n, q))  # H = C + A E, 0 at t = 0
    t, h, steps = Fraction(0), 1e-4, 0
    try:
        while Fraction(t_end) - t > EPS_T:
            adv_v, adv_c, kvv = _c2_step(enc_v, enc_c, m, min(h, float(Fraction(t_end) - t)))
            used, jay = float(adv_v.h.mid()), flow.to_mat(adv_v.box_step.at(adv_v.h)[n:], n)
            form = _lohner(form, jay, kvv, plain)
            enc_c, nxt = adv_c.end(), adv_v.end()
            box = _c2_box(enc_c.center, enc_c.jac, form[0] + form[1] * form[2], m, es.w)
            enc_v = dataclasses.replace(nxt, box=tuple(map(flow._intersect, box, nxt.box)))
            t, steps = t + Fraction(used), steps + 1
            h = _next(adv_v, used, Fraction(t_end) - t)
    except (RuntimeError, ValueError) as exc:
        return Radii(None, time.process_time() - t0, steps, f"{exc}"), np.full(n, np.nan)
    a = np.array([[float(enc_c.jac[i, j].mid()) for j in range(m)] for i in range(n)])
    out = dataclasses.replace(_radii(box, time.process_time() - t0, steps),
                              quad=_quad_parts(form[0] + form[1] * form[2], m, es.w))
    return out, np.abs(a).sum(1) * es.w


def _quad_parts(hess: Any, m: int, w: float) -> tuple[np.ndarray, np.ndarray]:
    """Radii of ``1/2 H[d, d]`` from ``mid(H)`` and ``rad(H)``: ``H_aa [0, w^2] / 2`` has
    ``|mid| w^2 / 4`` and ``rad w^2 / 2``, ``H_ab [-w^2, w^2]`` ``|mid| w^2``, ``rad w^2``."""
    diag = np.array([a == b for a, b in _pairs(m)])
    ent = [[hess[i, q] for q in range(len(diag))] for i in range(hess.nrows())]
    mid = np.array([[abs(float(v.mid())) for v in row] for row in ent])
    rad = np.array([[float(v.rad()) for v in row] for row in ent])
    return mid @ np.where(diag, w * w / 4, w * w), rad @ np.where(diag, w * w / 2, w * w)


def outside(r: Radii, pts: np.ndarray) -> int:
    """How many true points lie outside the enclosure (beyond the float engine's error)."""
    assert r.lo is not None and r.hi is not None
    slack = 1e-12 + 1e-11 * np.abs(pts)
    return int(np.sum(np.any((pts < r.lo - slack) | (pts > r.hi + slack), axis=1)))


def fit(ws: Sequence[float], rs: Sequence[float]) -> tuple[float, float, float] | None:
    """``r = c0 w + c2 w^2 + c3 w^3``, least squares in relative error (needs 3 widths)."""
    keep = np.isfinite(np.asarray(rs, float))
    if keep.sum() < 3:
        return None
    w, r = np.asarray(ws, float)[keep], np.asarray(rs, float)[keep]
    a = np.column_stack([w, w ** 2, w ** 3]) / r[:, None]
    c = np.linalg.lstsq(a, np.ones_like(r), rcond=None)[0]
    return float(c[0]), float(c[1]), float(c[2])


def _fmt(v: np.ndarray | None) -> str:
    return "  failed" if v is None else " ".join(f"{x:8.2g}" for x in v)


def measure(hopper: Any, cfg: Any, es: EntrySet, plain: bool
            ) -> dict[str, np.ndarray | None]:
    """One entry set: print (a), the linear part, (b), (c); return the radii by method."""
    ds = sample_deviations(es.basis.shape[1], es.w)
    pts = true_images(hopper, cfg, es, ds)
    true = (pts.max(0) - pts.min(0)) / 2
    c1 = run_c1(es, es.t_end)
    c2, lin = run_c2(es, es.t_end, plain)
    print(f"{es.name}: w = {es.tile:g}, T = {es.t_end:.6f} s")
    print(f"  (a) true   {_fmt(true)}  ({len(ds)} points, float engine)")
    print(f"      linear {_fmt(lin)}  (|Dphi_T(c) M| w, float)")
    for tag, r in (("(b) C^1 ", c1), ("(c) C^2 ", c2)):
        extra = (f"  {r.error}" if r.rad is None else
                 f"  ({r.cpu:.0f} s CPU, {r.steps} steps, {outside(r, pts)} points outside)")
        print(f"  {tag}   {_fmt(r.rad)}{extra}", flush=True)
    for part, v in zip(("mid(H)", "rad(H)"), c2.quad):
        print(f"      C^2 quadratic term from {part} {_fmt(v)}")
    return {"true": true, "C^1": c1.rad, "C^2": c2.rad}


def _pick(rad: np.ndarray | None, k: int | None) -> float:
    """Coordinate ``k`` of ``rad`` (``None``: the largest); NaN for a failed run."""
    return float("nan") if rad is None else float(np.max(rad) if k is None else rad[k])


def window_box(w: float, hopper: Any, cfg: Any) -> EntrySet:
    """The region code's own stance entry: the box of the C^0 enclosure of the drop tile
    ``{3.5} x [-w, w]^2 x {0}^2`` just after the touchdown window ends (every leg proven
    in contact), written as ``mid + diag(rad) d``, ``|d|_inf <= 1`` (radii rounded up).
    ``T``: 2 ms before the box centre's own lift-off (float engine, four-leg mode)."""
    step, got = window.window_step, []

    def spy(tp: Any, enc: Any, status: dict[str, str], h: float,
            fresh: frozenset = frozenset()) -> Any:  # stops once every leg is in contact
        out = step(tp, enc, status, h, fresh)
        if all(st == CONTACT for st in out[1].values()):
            got.append(out[0])
            raise StopIteration
        return out

    window.window_step = spy  # read-only use: the module is restored below
    try:
        enclose_contact_box(ContactRegion.of(load_model("hopper", SYMHOP)), [
            arb(3.5), ball_of(-w, w), ball_of(-w, w), arb(0), arb(0)], derivative=False)
    except StopIteration:
        pass
    finally:
        window.window_step = step
    if not got:
        raise RuntimeError("the enclosure reached the apex without a stance")
    enc = got[0]
    mid = np.array([float(v.mid()) for v in enc.box])
    # the radius reaches both ends from the rounded midpoint, plus 4 ulp for the roundings
    rad = [max(float(v.upper()) - m, m - float(v.lower())) for v, m in zip(enc.box, mid)]
    rad = [r + 4 * math.ulp(abs(m) + r) for r, m in zip(rad, mid)]
    ev = simulate(hopper.system, mid, 0.2, mode=contact_name(FOUR), config=cfg).events
    return EntrySet(f"window box (drop tile +-{w:g}, region code)", mid, np.diag(rad), 1.0,
                    ev[0].time - 2e-3, w)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--w", type=float, nargs="+", default=[1e-5, 1e-4, 1e-3],
                    help="half-widths of the apex-coordinate deviations (default: %(default)s;"
                         " 1e-2 takes much longer)")
    ap.add_argument("--sets", nargs="+", choices=("tile", "5d", "window"), default=["tile"],
                    help="entry sets: the drop tile's two directions, the 5-D apex box, or "
                         "the region code's box after the touchdown window (6-D, slow)")
    ap.add_argument("--plain", action="store_true",
                    help="keep the second-derivative tensor as a plain ball tensor (no QR)")
    args = ap.parse_args()
    if any(not (0 < w <= 0.05) for w in args.w):
        ap.error("--w: half-widths must be in (0, 0.05]")
    wall = time.perf_counter()
    hopper, cfg, c, m5, t_end = float_setup()
    print(f"stance entry: the level drop 1 ms after touchdown (window: where the region "
          f"code's window ends); load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"radii per coordinate at T: {' '.join(f'{k:>8s}' for k in COORDS)}")
    bases = {"tile": ("drop tile (theta0, phi0) at stance entry", m5[:, [1, 2]]),
             "5d": ("5-D apex box (z, theta, phi, rates) at stance entry", m5)}
    for kind in args.sets:
        rows = []
        for w in args.w:
            try:
                es = (window_box(w, hopper, cfg) if kind == "window" else
                      EntrySet(bases[kind][0], c, bases[kind][1], w, t_end, w))
            except RuntimeError as exc:
                print(f"{kind} w = {w:g}: no entry set ({exc})")
                continue
            rows.append((w, measure(hopper, cfg, es, args.plain)))
        for meth, k in itertools.product(("true", "C^1", "C^2"), (0, 3, None)):
            cs = fit([w for w, _ in rows], [_pick(r[meth], k) for _, r in rows])
            if cs is not None:  # r(w) = c0 w + c2 w^2 + c3 w^3, relative least squares
                print(f"  fit {kind:6s} {meth:4s} {'max' if k is None else COORDS[k]:5s} "
                      f"c0 {cs[0]:9.3g}  c2 {cs[1]:9.3g}  c3 {cs[2]:9.3g}")
    print(f"\n{time.perf_counter() - wall:.0f} s wall; load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
