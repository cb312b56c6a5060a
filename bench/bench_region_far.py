"""Benchmark: what proving every level drop of the hopper would cost on the events path.

A level drop is the hopper at rest at height 3.5 m with body angles ``(theta0, phi0)``
and zero rates (the apex section's chart ``(z, theta, phi, thetadot, phidot)``); a tile
is the box ``theta0, phi0`` in ``centre +- w`` (``z`` and the rates fixed).  For each
tile centre ``(theta, phi)`` the bench

1. bisects (on a log scale, between ``--lo`` and ``--hi``) the largest half-width ``w``
   whose first return (rest -> touchdowns -> stance -> lift-offs -> apex) is proven by
   :func:`certify.region.hybrid_map.enclose_hybrid_box` with the compiled backend,
   and prints the image width there;
2. times that tile's passage (CPU by ``time.process_time`` and wall), and for one centre
   (``--arb-centre``) the same tile with the arb backend in this process: the baseline
   of the compiled speed-up (the arb enclosure is wider: if it fails on the largest
   passing tile, the next smaller passing trial is timed, so both runs pass);
3. checks some passing tiles against float simulation
   (:func:`certify.region.hybrid_sampling.sample_enclosures`: random starts in the tile,
   simulated to the first apex, must land inside the image, time and DP enclosures);
4. predicts the cost of proving every drop with ``|theta0|, |phi0| <= R``: tiles
   ``N = integral over the square of 1 / (2 w)^2`` with ``w`` interpolated
   (log-linearly) in the ring coordinate ``s = max(|theta0|, |phi0|)`` between the
   measured diagonal centres (and, beside it, with the smallest ``w`` measured on each
   ring), times the per-passage time, times ``--returns`` passages per tile, printed
   for 2 cores and for 40 workers.

Only the FIRST return is measured.  A proof of the drops needs later returns to be
carried into the proven core of the gait too (the chain), and their tiles' images are
much smaller than the drops' but not measured here; failed trials (splitting) are not
counted either.  ``w`` is measured at the listed centres only; below the smallest
measured ring the prediction uses that ring's ``w`` (drops close to upright, whose
touchdowns are near-simultaneous, are not measured).  The bisection assumes a tile that
passes at ``w`` passes at every smaller ``w``.

Run: ``nice .venv/bin/python bench/bench_region_far.py [--quick] [--trials 7]
[--samples 100] [--no-offdiag] [--arb-centre 0.3,0.3] [--lift 1e-6]``.

``--lift W`` runs only the C^0 first return of the tile ``(0.3, 0.3) +- W`` through the
variational lift (``--region-dp variational``: its Lohner set is a C^2 set of the
hopper's flow), with arb steps, and prints its image width or why it fails.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

Z0 = 3.5  # drop height [m]
DIAGONAL = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
OFF_DIAGONAL = ((0.3, 0.0), (0.0, 0.3), (0.3, 0.15), (0.15, 0.3))


@dataclass
class Trial:
    w: float
    ok: bool
    wall: float
    cpu: float
    width: float  # largest image width (2 rad) in the chart, nan when failed
    why: str
    res: Any = None


def _box(w: float) -> list[tuple[float, float]]:
    return [(0.0, 0.0), (-w, w), (-w, w), (0.0, 0.0), (0.0, 0.0)]


def _run(prob: Any, w: float, derivative: bool = True) -> Trial:
    from certify.region.crossing import CrossingError
    from certify.region.hybrid_map import enclose_hybrid_box
    from certify.region.intervals import ball_of

    t0, c0 = time.perf_counter(), time.process_time()
    try:
        res = enclose_hybrid_box(prob, [ball_of(a, b) for a, b in _box(w)], derivative)
    except CrossingError as e:
        return Trial(w, False, time.perf_counter() - t0, time.process_time() - c0,
                     math.nan, " ".join(str(e).split()))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    width = max(2 * float(v.rad()) for v in res.image)
    return Trial(w, True, wall, cpu, width, "", res)


def _problem(spec: Any, th: float, ph: float, backend: str, order: int) -> Any:
    from certify.region.hybrid_map import HybridRegion
    from certify.region.spec import Settings

    st = Settings(order=order, h0=0.02, tol=1e-15, backend=backend)
    return HybridRegion.of(spec, (Z0, th, ph, 0.0, 0.0), np.eye(5), settings=st)


def _bisect(prob: Any, lo: float, hi: float, trials: int) -> tuple[Trial | None, list[Trial]]:
    """Largest passing half-width in [lo, hi] by bisection of log10 w; ``None`` when
    even ``lo`` fails.  ``hi`` is tried first (it may pass)."""
    log: list[Trial] = []
    best: Trial | None = None
    t = _run(prob, hi)
    log.append(t)
    if t.ok:
        return t, log
    t = _run(prob, lo)
    log.append(t)
    if not t.ok:
        return None, log
    best = t
    a, b = math.log10(lo), math.log10(hi)
    for _ in range(max(trials - 2, 0)):
        m = 0.5 * (a + b)
        t = _run(prob, 10.0 ** m)
        log.append(t)
        if t.ok:
            best, a = t, m
        else:
            b = m
    return best, log


def _stored(w: float, res: Any) -> dict[str, Any]:
    from certify.region.certificate import box_record

    return box_record(_box(w), res)


def _interp(s: float, rings: Sequence[float], vals: Sequence[float]) -> float:
    """Log-linear interpolation of ``vals`` (positive) in ``s``; constant outside."""
    if s <= rings[0]:
        return vals[0]
    if s >= rings[-1]:
        return vals[-1]
    return float(10.0 ** np.interp(s, rings, np.log10(vals)))


def _tiles(R: float, rings: Sequence[float], ws: Sequence[float], n: int = 4000) -> float:
    """Tiles of half-width w(s) covering |theta|, |phi| <= R: the square ring at
    s = max(|theta|, |phi|) has area 8 s ds, covered by 8 s ds / (2 w(s))^2 tiles."""
    ss = (np.arange(n) + 0.5) * (R / n)
    return float(sum(8 * s * (R / n) / (2 * _interp(s, rings, ws)) ** 2 for s in ss))


def _fmt_time(sec: float) -> str:
    if sec < 120:
        return f"{sec:.3g} s"
    if sec < 7200:
        return f"{sec / 60:.3g} min"
    if sec < 2 * 86400:
        return f"{sec / 3600:.3g} h"
    if sec < 2 * 365 * 86400:
        return f"{sec / 86400:.3g} days"
    return f"{sec / (365 * 86400):.3g} years"


def _args() -> tuple[argparse.Namespace, list[tuple[float, float]], Sequence[float],
                   tuple[float, float]]:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true",
                    help="two centres, 4 trials, 20 samples, no off-diagonal centres")
    ap.add_argument("--only", default="",
                    help="measure only these centres: 'theta,phi;theta,phi;...'")
    ap.add_argument("--trials", type=int, default=7, help="bisection trials per centre")
    ap.add_argument("--lo", type=float, default=1e-8, help="smallest half-width tried")
    ap.add_argument("--hi", type=float, default=1e-2, help="largest half-width tried")
    ap.add_argument("--samples", type=int, default=100, help="float samples per checked tile")
    ap.add_argument("--check", type=int, default=3, help="passing tiles checked by sampling")
    ap.add_argument("--order", type=int, default=14)
    ap.add_argument("--returns", type=float, default=2.0, help="passages per tile")
    ap.add_argument("--no-offdiag", action="store_true", help="skip (0.3, 0) and (0, 0.3)")
    ap.add_argument("--no-arb", action="store_true", help="skip the arb baseline")
    ap.add_argument("--arb-centre", default="0.3,0.3",
                    help="centre 'theta,phi' of the arb baseline (a measured centre)")
    ap.add_argument("--lift", type=float, default=None, metavar="W",
                    help="only the C^0 first return of the tile (0.3, 0.3) +- W through the "
                         "variational lift (a C^2 Lohner set), arb steps (about 10 min)")
    args = ap.parse_args()
    if args.lift is not None and not 0 < args.lift < 0.1:
        ap.error("--lift W must be a half-width in (0, 0.1)")
    if not 0 < args.lo < args.hi:
        ap.error("--lo and --hi must satisfy 0 < lo < hi")
    if args.trials < 2 or args.samples < 1 or args.check < 0 or args.order < 1:
        ap.error("--trials >= 2, --samples >= 1, --check >= 0, --order >= 1")
    if not args.returns > 0:
        ap.error("--returns must be > 0")
    try:
        a, b = (float(v) for v in args.arb_centre.split(","))
        arb_c = (a, b)
    except ValueError:
        ap.error("--arb-centre must be 'theta,phi', two numbers")
    diag: Sequence[float] = DIAGONAL
    off: Sequence[tuple[float, float]] = () if args.no_offdiag else OFF_DIAGONAL
    if args.quick:
        diag, off, args.trials, args.samples = (0.1, 0.3), (), min(args.trials, 4), 20
    centres = [(t, t) for t in diag] + list(off)
    if args.only:
        try:
            centres = [(float(a), float(b)) for a, b in
                       (c.split(",") for c in args.only.split(";"))]
        except ValueError:
            ap.error("--only must be 'theta,phi;theta,phi;...'")
        diag = [a for a, b in centres if a == b]
    if arb_c not in centres and args.only:
        args.no_arb = True
    elif arb_c not in centres:
        ap.error(f"--arb-centre {args.arb_centre} is not a measured centre {centres}")

    return args, centres, diag, arb_c


def _measure(spec: Any, centres: Sequence[tuple[float, float]], args: argparse.Namespace,
             ) -> tuple[dict[tuple[float, float], Trial | None],
                        dict[tuple[float, float], list[Trial]]]:
    from certify.region.crossing import CrossingError

    found: dict[tuple[float, float], Trial | None] = {}
    logs: dict[tuple[float, float], list[Trial]] = {}
    for c in centres:
        print(f"centre (theta0, phi0) = ({c[0]}, {c[1]}):")
        try:  # the problem fixes the centre's event sequence from a tiny box around it
            prob = _problem(spec, *c, "compiled", args.order)
        except CrossingError as e:
            print(f"  the centre's own passage is not proven: {' '.join(str(e).split())}")
            found[c] = None
            continue
        best, log = _bisect(prob, args.lo, args.hi, args.trials)
        logs[c] = log
        for t in log:
            state = (f"passes, image width {t.width:.2e}" if t.ok
                     else f"fails: {t.why[:100]}")
            print(f"  w = {t.w:.3e}: {state}  (wall {t.wall:.2f} s, CPU {t.cpu:.2f} s)")
        for why in dict.fromkeys(t.why for t in log if len(t.why) > 100):
            print(f"  in full: {why}")
        if best is None:
            print(f"  largest passing w: below {args.lo:.0e} (not resolved)")
        else:
            fails = [t.w for t in log if not t.ok and t.w > best.w]
            up = f", fails at {min(fails):.3e}" if fails else ""
            print(f"  largest passing w: {best.w:.3e}{up}; image width {best.width:.2e}; "
                  f"passage wall {best.wall:.2f} s, CPU {best.cpu:.2f} s")
        found[c] = best

    return found, logs


def _baseline(spec: Any, arb_c: tuple[float, float], found: dict[Any, Trial | None],
              logs: dict[Any, list[Trial]], args: argparse.Namespace) -> float:
    print("\nbackend baseline (same tile, this process):")
    arb_ratio = math.nan
    b = found.get(arb_c)
    if args.no_arb or b is None:
        print("  skipped" + ("" if args.no_arb else f": no passing tile at {arb_c}"))
    else:
        # the largest passing tile first; the arb enclosure is wider, so it may fail
        # there: then the next smaller passing trial, so both backends pass the tile
        tried = sorted({t.w for t in logs[arb_c] if t.ok}, reverse=True)[:3]
        for w in tried:
            comp = _run(_problem(spec, *arb_c, "compiled", args.order), w)
            slow = _run(_problem(spec, *arb_c, "arb", args.order), w)
            print(f"  centre {arb_c}, w = {w:.3e}: compiled "
                  f"{'passes' if comp.ok else 'fails'}, wall {comp.wall:.2f} s, "
                  f"CPU {comp.cpu:.2f} s, image width {comp.width:.2e}; arb "
                  f"{'passes' if slow.ok else 'fails: ' + slow.why[:60]}, wall "
                  f"{slow.wall:.2f} s, CPU {slow.cpu:.2f} s, image width {slow.width:.2e}")
            if comp.ok and slow.ok:
                arb_ratio = slow.cpu / comp.cpu
                print(f"  arb / compiled CPU on a tile both pass: {arb_ratio:.1f}x")
                break
        else:
            print("  no tried tile passes with both backends: no ratio")

    return arb_ratio


def _sample_check(spec: Any, found: dict[tuple[float, float], Trial | None],
                  args: argparse.Namespace) -> None:
    from certify.region.hybrid_sampling import sample_enclosures

    print("\nfloat simulation of passing tiles (random starts to the first apex):")
    checked = [(c, t) for c, t in found.items() if t is not None][: args.check]
    for c, t in checked:
        chk = sample_enclosures(spec, (Z0, *c, 0.0, 0.0), np.eye(5), _stored(t.w, t.res),
                                n=args.samples)
        verdict = "all inside" if chk.inside == chk.n and chk.failed == 0 else "NOT ALL INSIDE"
        print(f"  centre {c}, w = {t.w:.3e}: {chk.inside}/{chk.n} inside image, time and DP "
              f"(worst excess {chk.worst:.2e}, {chk.failed} stopped): {verdict}")



def _predict(found: dict[tuple[float, float], Trial | None],
             centres: Sequence[tuple[float, float]], diag: Sequence[float],
             args: argparse.Namespace, arb_ratio: float) -> None:
    print("\nprediction (first return only; chains need later returns into the core too):")
    dead = [c for c in centres if found.get(c) is None]
    if dead:
        print(f"  NOT COVERABLE as the path is: no tile passes at {dead}; the counts below "
              f"assume drops there pass at the w interpolated from the passing rings")
    diag_ok = [(t, found[(t, t)]) for t in diag if found.get((t, t)) is not None]
    if len(diag_ok) < 1:
        print("  no passing diagonal centre: no prediction")
    else:
        rings = [t for t, _ in diag_ok]
        ws = [b.w for _, b in diag_ok if b is not None]
        cpus = [b.cpu for _, b in diag_ok if b is not None]
        # the smallest w measured on each ring (off-diagonal centres share a ring)
        ws_min = [min([w] + [tr.w for cc, tr in found.items()
                             if tr is not None and max(map(abs, cc)) == s])
                  for s, w in zip(rings, ws)]
        for label, wv in (("w on the diagonal", ws), ("smallest w per ring", ws_min)):
            if label != "w on the diagonal" and wv == ws:
                continue
            for R in (0.3, 0.05):
                n = _tiles(R, rings, wv)
                # per-passage CPU interpolated like w, weighted by the tiles of each ring
                ss = (np.arange(400) + 0.5) * (R / 400)
                wt = np.array([8 * s / (2 * _interp(s, rings, wv)) ** 2 for s in ss])
                cp = np.array([_interp(s, rings, cpus) for s in ss])
                per = float((wt * cp).sum() / wt.sum())
                total = n * per * args.returns
                print(f"  {label}, |theta0|, |phi0| <= {R}: {n:.3g} tiles x {per:.2f} s CPU"
                      f" x {args.returns:g} returns = {_fmt_time(total)} CPU; "
                      f"2 cores {_fmt_time(total / 2)}, 40 workers {_fmt_time(total / 40)}"
                      + (f"; arb backend x{arb_ratio:.1f}" if arb_ratio == arb_ratio else ""))
        print(f"  w interpolated log-linearly in s = max(|theta0|, |phi0|) between rings "
              f"{rings}; below {rings[0]} taken as at {rings[0]} (not measured)")
        skipped = [t for t in diag if found.get((t, t)) is None]
        if skipped:
            print(f"  diagonal centres with no passing tile, left out of the interpolation "
                  f"(their drops are not provable on this path at all): {skipped}")
        print("  w is the largest PASSING trial (a lower bound of the threshold, within the "
              "bisection's bracket), so the tile counts are upper bounds for this path")


def _lift(spec: Any, w: float, order: int) -> None:
    """The tile ``(0.3, 0.3) +- w``'s C^0 first return through the variational lift.

    Its compiled library is not built: the hopper's lift has 36 states, so its Lohner
    set's variational system has 1332, an 11 MB C file that gcc did not finish in 20
    minutes at -O2 (15 min at -O1).  The arb tapes are replayed instead."""
    from dataclasses import replace

    prob = replace(_problem(spec, 0.3, 0.3, "arb", order), dp_method="variational")
    c0 = time.process_time()
    t = _run(prob, w, derivative=False)
    print(f"tile (0.3, 0.3) +- {w:g} through the variational lift (arb): "
          + (f"image width {t.width:.2e}" if t.ok else f"FAILS: {t.why}")
          + f"; CPU {time.process_time() - c0:.0f} s")


def main() -> None:
    from symhop.models import load_model

    args, centres, diag, arb_c = _args()
    if args.lift is not None:
        _lift(load_model("hopper", {"controller": "symhop"}), args.lift, args.order)
        return
    print(f"load average at start: {os.getloadavg()[0]:.2f} (2 cores)")
    print(f"drops from rest at z = {Z0} m, tile theta0, phi0 in centre +- w, rates 0; "
          f"first return (apex) only; order {args.order}, h0 0.02, tol 1e-15")
    spec = load_model("hopper", {"controller": "symhop"})
    # warm-up: the compiled graphs and tapes of this process (not in any timing)
    t0, c0 = time.perf_counter(), time.process_time()
    _run(_problem(spec, 0.3, 0.3, "compiled", args.order), args.lo)  # a centre that passes
    print(f"warm-up (tapes, compiled graphs): wall {time.perf_counter() - t0:.1f} s, "
          f"CPU {time.process_time() - c0:.1f} s\n")
    found, logs = _measure(spec, centres, args)
    ratio = _baseline(spec, arb_c, found, logs, args)
    _sample_check(spec, found, args)
    _predict(found, centres, diag, args, ratio)
    print(f"\nload average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
