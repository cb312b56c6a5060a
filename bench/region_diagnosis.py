"""Diagnosis: is the hopper region's enclosure wide because of the map or the method?

Two measurements on the same boxes (``docs/certified-gait.md``, *What makes it tight*):

* **The map itself** (float engine, rtol 1e-14, atol 1e-16, event_tol 1e-14; proves
  nothing, measures).  Around the fixed point and around level drops, for directions
  ``u`` (|u|_inf = 1) and scales ``s``, the second difference

      e2(s) = |P(c + s u) + P(c - s u) - 2 P(c)|_inf / (2 s^2)

  (the map's second-derivative constant; at ``s <= 1e-5`` it is float noise), and
  the true image radius of a drop tile ``{3.5} x [-w, w]^2 x {0}^2`` and of a 5-D box
  ``y* +- w`` (per coordinate, from its corners and 200 random points).
* **The enclosure** (``--enclose``): the C^0 ball-arithmetic image of the same boxes
  (:func:`certify.region.contact_map.enclose_contact_box`), its radius per coordinate and
  its CPU time.

Run: ``.venv/bin/python bench/region_diagnosis.py [--enclose] [--section 0]`` (the float
part takes seconds; each enclosure ~40 s CPU; ``--section 0`` encloses without the
touchdown section).  Timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

COORDS = "z theta phi thetadot phidot"
DIRECTIONS = {"theta": [0, 1, 0, 0, 0], "phi": [0, 0, 1, 0, 0], "tilt": [0, 1, 1, 0, 0],
              "z": [1, 0, 0, 0, 0], "rates": [0, 0, 0, 1, 1]}


def _setup():  # type: ignore[no-untyped-def]
    from certify.orbit.model import analyse_model, return_map
    from symhop.engine import DEFAULT
    from symhop.hopper import build_hopper, make_controller
    from symhop.models import load_model

    hopper = build_hopper(controller=make_controller("symhop"))
    pm = return_map(load_model("hopper", {"controller": "symhop"}),
                    config=DEFAULT.with_(rtol=1e-14, atol=1e-16, event_tol=1e-14))
    g = analyse_model(load_model("hopper", {"controller": "symhop"}), check_fd=False,
                      check_step=False, certify=False)
    pm.coords(hopper.initial_state(3.5))  # the chart: zdot eliminated
    return pm, np.asarray(g.full.y, dtype=float)


def second_differences(pm, y_star: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    centres = {"fixed point": y_star}
    for r in (1e-4, 1e-2, 0.1, 0.3):
        centres[f"drop ({r:g}, {r:g})"] = np.array([3.5, r, r, 0.0, 0.0])
    scales = (1e-4, 1e-3, 1e-2, 3e-2)
    print("e2 = |P(c+su) + P(c-su) - 2P(c)|_inf / (2 s^2), max over directions "
          f"{', '.join(DIRECTIONS)}; |A|_inf = norm of DP(c)")
    for name, c in centres.items():
        mp = pm.evaluate(c, jacobian=True)
        p0, a = mp.y1, np.asarray(mp.jacobian)
        row = []
        for s in scales:
            e2 = max(float(np.max(np.abs(pm(c + s * np.array(u, float))
                                         + pm(c - s * np.array(u, float)) - 2 * p0)))
                     / (2 * s * s) for u in DIRECTIONS.values())
            row.append(f"s={s:g}: {e2:.2g}")
        print(f"  {name:18s} |A|_inf {np.max(np.sum(np.abs(a), 1)):.3g};  " + "  ".join(row))


def true_radius(pm, c: np.ndarray, hw: np.ndarray, n: int = 200) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Half the spread of ``P`` over the box's corners and ``n`` random points."""
    rng = np.random.default_rng(3)
    free = [i for i in range(5) if hw[i] > 0]
    pts = [c]
    for sg in itertools.product((-1, 1), repeat=len(free)):
        d = np.zeros(5)
        d[free] = np.array(sg) * hw[free]
        pts.append(c + d)
    pts += [c + rng.uniform(-1, 1, 5) * hw for _ in range(n)]
    ys = np.array([pm(p) for p in pts])
    return (ys.max(0) - ys.min(0)) / 2


def boxes(y_star: np.ndarray) -> list[tuple[str, np.ndarray, np.ndarray]]:
    out = [(f"drop tile +-{w:g}", np.array([3.5, 0, 0, 0, 0.0]), np.array([0, w, w, 0, 0.0]))
           for w in (1e-5, 3e-5, 1e-4, 1e-3, 1e-2)]
    out += [(f"5-D box y* +-{w:g}", y_star, np.full(5, w)) for w in (1e-6, 3e-6, 1e-4)]
    return out


def enclosure_radius(c: np.ndarray, hw: np.ndarray,
                     section: float) -> tuple[np.ndarray | None, float, str]:
    from flint import arb

    from certify.region.contact_map import ContactRegion, enclose_contact_box
    from certify.region.intervals import ball_of
    from symhop.models import load_model

    box = [ball_of(a - b, a + b) if b > 0 else arb(float(a)) for a, b in zip(c, hw)]
    t0 = time.process_time()
    try:
        spec = ContactRegion.of(load_model("hopper", {"controller": "symhop"}),
                                touchdown_section=section)
        res = enclose_contact_box(spec, box, derivative=False)
    except (RuntimeError, ValueError) as exc:
        return None, time.process_time() - t0, str(exc)
    return np.array([float(v.rad()) for v in res.image]), time.process_time() - t0, ""


def main() -> None:
    from symhop.models import load_model

    ap = argparse.ArgumentParser()
    ap.add_argument("--enclose", action="store_true",
                    help="also the C^0 enclosures of the boxes up to 1e-4 (~40 s CPU each)")
    parts = load_model("hopper", {"controller": "symhop"}).contact_region()
    assert parts is not None  # the hopper's legs are unilateral contacts
    ap.add_argument("--section", type=float, default=parts.touchdown_section,
                    metavar="M", help="height of the touchdown section above z0 [m] "
                    "(0: none, the enclosure without the section)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    pm, y_star = _setup()
    second_differences(pm, y_star)
    print(f"\nimage radius per coordinate ({COORDS})")
    for name, c, hw in boxes(y_star):
        line = f"  {name:22s} true " + " ".join(f"{v:.2g}" for v in true_radius(pm, c, hw))
        if args.enclose and max(hw) <= 1e-4:
            rad, cpu, err = enclosure_radius(c, hw, args.section)
            line += (f" | enclosure: {err}" if rad is None else
                     " | enclosure " + " ".join(f"{v:.2g}" for v in rad))
            line += f" ({cpu:.0f} s CPU)"
        print(line, flush=True)
    print(f"\n{time.perf_counter() - t0:.0f} s wall")


if __name__ == "__main__":
    main()
