"""Benchmark: how wide a box around the hopper's apex fixed point one return encloses.

The hopper (``symhop`` law) on the contact path, compiled steps, C^0 (the image only):
a box ``y* +- w`` of the apex chart ``(z, theta, phi, thetadot, phidot)`` is carried
through one return, with every coordinate at ``+- w`` together and with one coordinate
at ``+- w`` and the others at ``+- 1e-6``.  For each it prints the CPU time, the
enclosure's widest ``|P(y) - y*|`` and the float map's own (``return_map`` of the box's
corners and ``--samples`` random points: what a user would compute, and what no
enclosure can beat), in the same process.  It shows where the core's width is lost:
each coordinate alone at ``+- 1e-3`` returns inside ``+- 1e-4``, all of them together
fail at ``+- 5e-4``, because every coordinate's spread of the touchdown and lift-off
times adds to the same contact windows.  Two tiles of a 5 x 5 x 5 x 5 grid of the box
``+- 1e-3`` (``z`` whole, the others ``+- 2e-4``) show what chaining that box into the
core would meet: the centre tile returns inside ``+- 1e-4``, the corner tile's legs no
longer lift off together and its lift-off is not proven.  ``--corners`` adds small
tiles centred ``9e-4`` off ``y*`` in every coordinate (four sign patterns, half-widths
``1e-4``, ``2e-5``, ``1e-5``), each printed with whether its image is inside the core
``y* +- 2e-4``: how small the tiles of that box must be where legs lift off apart.

Run: ``nice .venv/bin/python bench/bench_region_core.py [--widths 1e-4,3e-4,1e-3]
[--alone 1e-3] [--samples 200] [--corners]``.
"""

from __future__ import annotations

import argparse
import itertools
import os
import time
from typing import Any

import numpy as np


def float_images(rm: Any, y: np.ndarray, half: np.ndarray, n: int, guess: float
                 ) -> tuple[np.ndarray, int]:
    """The float first return (``return_map``, the engine: what a user would compute) of
    the corners of ``y +- half`` (its sides of nonzero width) and ``n`` random points of
    it: ``(the images, one per row; how many sequences of modes they pass)``."""
    rng = np.random.default_rng(3)
    wide = np.flatnonzero(half)
    points = []
    for c in itertools.product((-1.0, 1.0), repeat=wide.size):
        p = np.zeros(y.size)
        p[wide] = c
        points.append(p)
    points += [rng.uniform(-1.0, 1.0, y.size) for _ in range(n)]
    images, orders = [], set()
    for p in points:
        mp = rm.evaluate(y + half * p, jacobian=False, guess=guess)
        images.append(mp.y1)
        orders.add(tuple(mp.passage.modes))
    return np.array(images), len(orders)


def enclosed(problem: Any, y: np.ndarray, half: np.ndarray,
             star: np.ndarray) -> tuple[float, str, float]:
    """``(widest |P(y) - y*| of the enclosure (nan where it fails), why, CPU seconds)``."""
    from flint import arb

    from certify.region.contact_map import enclose_contact_box
    from certify.region.crossing import CrossingError

    c0 = time.process_time()
    try:
        img = enclose_contact_box(problem, [arb(v, r) for v, r in zip(y, half)],
                                  derivative=False).image
    except CrossingError as exc:
        return float("nan"), str(exc), time.process_time() - c0
    widest = max(float(abs(v - c).upper()) for v, c in zip(img, star))
    return widest, "", time.process_time() - c0


def _widths(text: str) -> list[float]:
    try:
        ws = [float(v) for v in text.split(",")]
    except ValueError:
        ws = []
    if not ws or not all(0 < w < 0.1 for w in ws):
        raise argparse.ArgumentTypeError(f"{text!r}: give half-widths in (0, 0.1), "
                                         "comma-separated")
    return ws


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--widths", type=_widths, default="1e-4,3e-4,5e-4,1e-3",
                    help="half-widths w of the box with every coordinate at +- w")
    ap.add_argument("--alone", type=float, default=1e-3,
                    help="half-width of one coordinate alone (the others +- 1e-6)")
    ap.add_argument("--samples", type=int, default=200,
                    help="random points of the float map per box, beside its corners")
    ap.add_argument("--corners", action="store_true",
                    help="also tiles 9e-4 off y* in every coordinate (about 2 min)")
    a = ap.parse_args()

    from certify.orbit.model import analyse_model, return_map
    from certify.region.contact_map import ContactRegion
    from symhop.models import load_model

    spec = load_model("hopper", {"controller": "symhop"})
    fp = analyse_model(spec, check_fd=False, check_step=False, certify=False).full
    y = np.asarray(fp.y, dtype=float)
    rm, guess = return_map(spec), spec.section.value
    problem = ContactRegion.of(spec, backend="compiled")
    enclosed(problem, y, np.full(y.size, 1e-6), y)  # builds the tapes and the library
    print(f"hopper (symhop law), one return of y* +- w on the contact path, compiled "
          f"steps; load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("  box                         enclosure |P-y*|   float map |P-y*|   CPU s")
    boxes = [(f"all at +-{w:g}", np.full(y.size, float(w))) for w in a.widths]
    for k, name in enumerate(problem.coordinates):
        half = np.full(y.size, 1e-6)
        half[k] = a.alone
        boxes.append((f"{name} alone at +-{a.alone:g}", half))
    tile = np.array([1e-3, 2e-4, 2e-4, 2e-4, 2e-4])  # a tile of a 5x5x5x5 grid of +-1e-3
    boxes.append(("tile z 1e-3, rest 2e-4", tile))
    shift = np.array([0.0, 8e-4, 8e-4, 8e-4, 8e-4])  # its grid's corner tile
    boxes.append(("the same at rest +8e-4", tile))
    centres = [y + (shift if label.startswith("the same") else 0.0) for label, _ in boxes]
    if a.corners:
        for signs in ((1, 1, 1, 1, 1), (1, 1, 1, 1, -1), (1, 1, 1, -1, 1), (1, 1, 1, -1, -1)):
            for w in (1e-4, 2e-5, 1e-5):
                pattern = "".join("+" if v > 0 else "-" for v in signs)
                boxes.append((f"corner {pattern} at +-{w:g}", np.full(y.size, w)))
                centres.append(y + 9e-4 * np.array(signs, dtype=float))
    for (label, half), centre in zip(boxes, centres):
        widest, why, cpu = enclosed(problem, centre, half, y)
        enc = "fails" if why else f"{widest:.2g}"
        if label.startswith("corner") and not why:
            enc += " in core" if widest < 2e-4 else " not in core"
        true = float(np.abs(float_images(rm, centre, half, a.samples, guess)[0] - y).max())
        print(f"  {label:27s} {enc:18s} {true:<18.2g} {cpu:.1f}"
              + (f"\n      ({why})" if why else ""), flush=True)
    print(f"  load after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
