"""Benchmark: how a hopper drop tile's enclosure widens event by event on its first return.

A drop tile is the hopper at rest at 3.5 m with body angles ``(theta0, phi0)`` in
``centre +- w`` (``z`` and the rates fixed), carried by the events path's C^1 Lohner set
(compiled steps, order 14, tol 1e-15) through its touchdowns, stance and lift-offs to
the apex.  For each ``w`` the bench prints the widest radius of the set's box and of
its Jacobian's enclosure after every event and where a window starts, and how the
passage ends.  It shows where the
enclosure outgrows the set: at ``(0.3, 0.3)`` the touchdowns widen the set about 23
times at every ``w`` (the flow's own sensitivity), and the four-leg stance then shrinks
it at ``w = 1e-6`` but lets it run away at ``3e-6``, where the lift-offs' transversality
is lost.  The baseline is the same tile at the smaller ``w``, in the same process,
and the float first return of each tile and of wider ones (its corners and 100 random
starts): at ``(0.3, 0.3)`` it is linear to four digits up to ``w = 1e-3``, with one
sequence of events, so what fails is the enclosure, not the map.  Where it fails, it
also prints ``Df`` of the four-leg field over the set's box at the stance's start: the
tape's interval evaluation (what the validated step's variational part meets) is up to
20 times the sampled range, its mean-value form exact to three digits.

Run: ``nice .venv/bin/python bench/bench_region_stance.py [--centre 0.3,0.3]
[--widths 1e-6,3e-6]``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def float_spread(spec: Any, centre: tuple[float, float], w: float, n: int = 100
                 ) -> tuple[float, int]:
    """What the enclosure is up against: the float first return of the tile's corners
    and ``n`` random points (:func:`bench_region_core.float_images`), as ``(the widest
    half-spread of the image over the coordinates / w, how many event sequences
    occur)``."""
    from bench_region_core import float_images

    from certify.orbit.model import return_map

    y = np.array([3.5, centre[0], centre[1], 0.0, 0.0])
    half = np.array([0.0, w, w, 0.0, 0.0])
    a, orders = float_images(return_map(spec), y, half, n, spec.section.value)
    return float(((a.max(axis=0) - a.min(axis=0)) / 2).max() / w), orders


class _Entered(Exception):
    """The set has entered the four-leg stance."""


def df_on_box(problem: Any, w: float, samples: int = 3000) -> None:
    """Where the Jacobian's enclosure widens: ``Df`` of the four-leg field over the set's
    box where the stance starts, by the tape's own interval evaluation (what a validated
    step's variational part meets), by its mean-value form ``Df(c) + D^2f(box) (box -
    c)``, and sampled in floats (``samples`` points and the corners: what no enclosure
    beats)."""
    import itertools

    import casadi as ca
    from flint import arb

    from certify.region.events import lohner_start
    from certify.region.passage import passage, start_set
    from certify.region.system_tapes import start_mode, system_tapes
    from certify.region.tape import Tape

    tp = system_tapes(problem.loop, problem.settings.backend)
    xc, v0, dev, _, _ = start_set(problem.centre, problem.basis, tp,
                                  [arb(0), arb(0, w), arb(0, w), arb(0), arb(0)])
    seen: dict[str, Any] = {}
    four = "l1+l2+r1+r2"

    def keep(what: str, s: Any) -> None:
        if what.startswith("after ") and what.endswith(":touchdown:r2") and not seen:
            seen["set"] = s
            raise _Entered  # the passage is not needed beyond the stance's start

    enc = lohner_start(xc, v0, dev)
    try:
        passage(tp, enc, start_mode(tp, enc.box), problem.settings, problem.max_events,
                observe=keep)
    except _Entered:
        pass
    if not seen:
        print(f"  w = {w:g}: the set does not enter the four-leg stance by r2's touchdown")
        return
    box, par = list(seen["set"].box), tp.params
    jac = tp.modes[four].field.jac
    n, nn = len(box), len(box) ** 2
    xs, ps = ca.SX.sym("x", n), ca.SX.sym("p", len(par))
    hess = Tape(ca.Function("d2f", [xs, ps],
                            [ca.vec(ca.densify(ca.jacobian(ca.vec(jac.function(xs, ps)), xs)))]))
    natural = jac(box, par)[0]
    h, centre = hess(box, par)[0], jac([arb(b.mid()) for b in box], par)[0]
    mean = [centre[i] + sum((h[i + nn * k] * arb(0, box[k].rad()) for k in range(n)), arb(0))
            for i in range(nn)]
    lo = np.array([float(b.lower()) for b in box])
    hi = np.array([float(b.upper()) for b in box])
    pf, rng = [float(v.mid()) for v in par], np.random.default_rng(0)
    points = [lo + (hi - lo) * rng.uniform(0.0, 1.0, n) for _ in range(samples)]
    points += [lo + (hi - lo) * np.array(c) for c in itertools.product((0.0, 1.0), repeat=n)]
    vals = np.array([np.asarray(jac.function(x, pf)).reshape(-1) for x in points])
    true = (vals.max(axis=0) - vals.min(axis=0)) / 2
    i = int(np.argmax([float(v.rad()) for v in natural]))
    worst = max(float(v.rad()) / max(t, 1e-300) for v, t in zip(natural, true))
    print(f"  w = {w:g}, Df of the four-leg field over the set's box where the stance "
          f"starts (widest radius {max(float(b.rad()) for b in box):.2g}):\n"
          f"    widest entry (row {i % n}, column {i // n}): interval "
          f"{float(natural[i].rad()):.3g}, mean-value form {float(mean[i].rad()):.3g}, "
          f"sampled {true[i]:.3g}; interval / sampled "
          f"up to {worst:.3g}, mean-value form / sampled up to "
          f"{max(float(v.rad()) / max(t, 1e-300) for v, t in zip(mean, true)):.3g}")


def trace(problem: Any, w: float) -> None:
    """Carry the tile ``+- w`` through its first return, printing the set's radius."""
    from flint import arb

    from certify.region.crossing import CrossingError
    from certify.region.events import lohner_start
    from certify.region.passage import passage, start_set
    from certify.region.system_tapes import start_mode, system_tapes

    tp = system_tapes(problem.loop, problem.settings.backend)
    box = [arb(0), arb(0, w), arb(0, w), arb(0), arb(0)]
    xc, v0, dev, _, _ = start_set(problem.centre, problem.basis, tp, box)
    enc = lohner_start(xc, v0, dev)

    def show(what: str, s: Any) -> None:
        jac = s.jac
        widest = max(float(jac[i, j].rad()) for i in range(s.n) for j in range(s.n))
        print(f"    {max(float(b.rad()) for b in s.box):9.2e}  {widest:9.2e}  {what}")

    print(f"  w = {w:g}: widest radius of the set's box, and of its Jacobian's enclosure")
    t0, w0 = time.process_time(), time.perf_counter()
    try:
        c, _, _ = passage(tp, enc, start_mode(tp, enc.box), problem.settings,
                          problem.max_events, observe=show)
        end = f"at the apex, radius {max(float(b.rad()) for b in c.image):.2e}"
    except CrossingError as exc:
        end = f"not proven: {exc}"
    print(f"    {end} ({time.process_time() - t0:.1f} s CPU, "
          f"{time.perf_counter() - w0:.1f} s wall, load {os.getloadavg()[0]:.1f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--centre", default="0.3,0.3", help="theta0,phi0 of the tile [rad]")
    ap.add_argument("--widths", default="1e-6,3e-6", help="half-widths w, comma-separated")
    args = ap.parse_args()
    try:
        th, ph = (float(v) for v in args.centre.split(","))
        widths = [float(v) for v in args.widths.split(",")]
    except ValueError:
        ap.error("--centre takes two numbers theta0,phi0 and --widths a comma-separated "
                 "list of numbers")
    if not all(w > 0 for w in widths):
        ap.error("--widths: every half-width must be > 0")

    from certify.region.hybrid_map import HybridRegion
    from certify.region.spec import Settings
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    st = Settings(order=14, h0=0.02, tol=1e-15, backend="compiled")
    problem = HybridRegion.of(spec, (3.5, th, ph, 0.0, 0.0), np.eye(5), settings=st)
    print(f"hopper drop tile ({th:g}, {ph:g}), events path, dp {problem.dp_method}:")
    for w in widths:
        trace(problem, w)
    print("where the Jacobian's enclosure widens:")
    df_on_box(problem, min(widths))
    print("the float map (the engine) over the same tiles, and wider ones:")
    for w in sorted({*widths, 1e-4, 1e-3}):
        ratio, orders = float_spread(spec, (th, ph), w)
        print(f"  w = {w:g}: image half-spread <= {ratio:.4g} w, {orders} event "
              f"sequence{'s' if orders > 1 else ''} (104 starts)")


if __name__ == "__main__":
    main()
