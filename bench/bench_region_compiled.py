"""Benchmark: the compiled validated Taylor step (certify.region.compiled) against the
arb tape step (certify.region.taylor), both in this process, on the hopper's stance
flow (symhop law, every leg in contact) from a box around a mid-stance state.

* per step: the C^1 box step (variational system, 42 components) and the C^0 centre
  step at the same length and order (the arb step's accepted length);
* per passage: a stance segment of ``--passage`` seconds in C^1 Lohner form
  (:func:`certify.region.flow.advance` against :func:`certify.region.compiled.flow.
  advance`; the step rule of the region code, ``crossing._next_h``), which is what a
  tile passage repeats between its events.

* a whole Van der Pol region proof (``certify_region``, ``--vdp-boxes`` boxes, one
  process) as it is and with its Lohner steps compiled;
* per tile passage (on unless ``--no-tile``): one apex-to-apex enclosure of a level
  drop tile (``enclose_contact_box``, half-width ``--tile-box``) by today's region code,
  once as it is (arb tapes) and twice with its Lohner steps made by the compiled
  :func:`~certify.region.compiled.flow.advance` (the bench rebinds the name ``advance``
  in ``certify.region.contact_map`` and ``certify.region.crossing`` for those runs and
  restores it after; the window steps, guards and sections stay in arb).  The second
  compiled run shows the cost once the per-process CasADi graphs are built.

Printed: wall and CPU seconds of each, the load average before and after, the compile
time (cold: the first build of this graph on this machine; warm: from the cache), and
the widths of both enclosures (the compiled one must not be much wider).

Run: ``.venv/bin/python bench/bench_region_compiled.py [--box 1e-5] [--order 14]
[--repeat 3] [--passage 0.005] [--tile-box 1e-4] [--no-tile] [--vdp-boxes 4]``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from typing import Any, Iterator, Sequence

import numpy as np

X_MID_STANCE = (0.47, 0.01, -0.01, -7.0, 0.1, -0.1)
#: the name the region code calls its Lohner step by (rebound for the compiled runs)
HOOK = "advance"


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _since(t: tuple[float, float]) -> tuple[float, float]:
    w, c = _clock()
    return w - t[0], c - t[1]


def main() -> None:
    from flint import arb

    from certify.region.compiled.flow import compile_flow
    from certify.region.contact_map import ContactRegion, contact_tapes
    from certify.region.flow import _identity
    from symhop.hopper.model import LEGS
    from symhop.models import load_model

    ap = argparse.ArgumentParser()
    ap.add_argument("--box", type=float, default=1e-5, help="half-width of the box")
    ap.add_argument("--order", type=int, default=14)
    ap.add_argument("--h", type=float, default=0.02, help="first step [s]")
    ap.add_argument("--tol", type=float, default=1e-15, help="remainder target per step")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--passage", type=float, default=0.005, help="stance segment [s]")
    ap.add_argument("--tile-box", type=float, default=1e-4,
                    help="half-width of the drop tile (theta, phi, rates) [rad, rad/s]")
    ap.add_argument("--no-tile", action="store_true", help="skip the tile passages")
    ap.add_argument("--vdp-boxes", type=int, default=4, help="Van der Pol boxes")
    args = ap.parse_args()
    for name in ("box", "h", "tol", "passage", "tile_box"):
        if not getattr(args, name) > 0:
            ap.error(f"--{name.replace('_', '-')} must be > 0")
    if args.order < 1 or args.repeat < 1 or args.vdp_boxes < 1:
        ap.error("--order, --repeat and --vdp-boxes must be >= 1")
    print(f"load average at start: {os.getloadavg()[0]:.2f} (2 cores)")
    tapes, _ = contact_tapes(ContactRegion.of(load_model("hopper", {"controller": "symhop"})))
    field = tapes.field(frozenset(LEGS))
    params = tapes.params
    t = _clock()
    cfield = compile_flow(field)
    w, c = _since(t)
    print(f"compile (or cache load) of f ({cfield.f.nodes} nodes) and ext ({cfield.ext.nodes} "
          f"nodes): wall {w:.2f} s, CPU {c:.2f} s (this process; gcc runs as a child)")
    x0 = np.array(X_MID_STANCE)
    box = [arb(float(v)).union(arb(float(v - args.box))).union(arb(float(v + args.box)))
           for v in x0]
    n = len(box)
    vbox = list(box) + _identity(n)

    per_step(field, cfield, params, vbox, x0, args)
    passage(field, cfield, params, box, args)
    van_der_pol(args.vdp_boxes)
    if not args.no_tile:
        tile_passages(args.tile_box)
    print(f"load average at end: {os.getloadavg()[0]:.2f} (2 cores)")


def per_step(field: Any, cfield: Any, params: Any, vbox: Any, x0: Any, args: Any) -> None:
    """The C^1 box step and the C^0 centre step, arb tape against compiled."""
    from flint import arb

    from certify.region.compiled import intervals_of
    from certify.region.taylor import validated_step

    p_iv = intervals_of(params)
    for label, tape, cf, start_set in (("box step (ext, C^1)", field.ext, cfield.ext, vbox),
                                       ("centre step (f, C^0)", field.f, cfield.f,
                                        [arb(float(v)) for v in x0])):
        t = _clock()
        for _ in range(args.repeat):
            ast = validated_step(tape, start_set, params, args.h, args.order)
        aw, ac = (v / args.repeat for v in _since(t))
        h = float(ast.h.mid())
        iv = intervals_of(start_set)
        reps = max(args.repeat, 20)
        t = _clock()
        for _ in range(reps):
            cst = cf.step(iv, p_iv, h, args.order)
        cw, cc = (v / reps for v in _since(t))
        free = cf.step(iv, p_iv, args.h, args.order).h
        a_end = ast.at(ast.h)
        c_end = cst.at(cst.h)
        a_width = np.array([2 * float(b.rad()) for b in a_end])
        c_width = np.diff(c_end, axis=1).ravel()
        ratio = float(np.max(c_width / np.maximum(a_width, 1e-300)))
        print(f"{label}, order {args.order}, h = {h:g} s (the arb step's; the compiled one "
              f"alone accepts h = {free:g} s):")
        print(f"  arb tape: wall {aw * 1e3:.1f} ms, CPU {ac * 1e3:.1f} ms per step")
        print(f"  compiled: wall {cw * 1e3:.3f} ms, CPU {cc * 1e3:.3f} ms per step "
              f"(x{aw / cw:.0f} wall, x{ac / max(cc, 1e-12):.0f} CPU)")
        print(f"  widths at h: max arb {a_width.max():.3e}, max compiled {c_width.max():.3e}, "
              f"largest ratio compiled/arb {ratio:.3f}")



def passage(field: Any, cfield: Any, params: Any, box: Any, args: Any) -> None:
    """A stance segment in C^1 Lohner form, arb tape against compiled."""
    from certify.region.compiled.flow import advance as c_advance
    from certify.region.crossing import _next_h
    from certify.region.flow import advance as a_advance
    from certify.region.flow import start

    results = {}
    runs: tuple[tuple[str, Any, Any], ...] = (("arb tape", a_advance, field),
                                              ("compiled", c_advance, cfield))
    for label, adv_fn, fld in runs:
        enc, h, tt, steps = start(box), args.h, 0.0, 0
        t = _clock()
        while tt < args.passage:
            adv = adv_fn(fld, enc, params, min(h, args.passage - tt), args.order)
            tt += float(adv.h.mid())
            steps += 1
            enc = adv.end()
            h = _next_h(adv, args.tol, h)
        results[label] = (_since(t), steps, enc)
    (aw, ac), asteps, aenc = results["arb tape"]
    (cw, cc), csteps, cenc = results["compiled"]
    a_box = np.array([2 * float(b.rad()) for b in aenc.box])
    c_box = np.array([2 * float(b.rad()) for b in cenc.box])
    print(f"stance passage of {args.passage:g} s from a box of half-width {args.box:g} "
          f"(C^1 Lohner form, Lohner algebra in arb for both):")
    print(f"  arb tape: {asteps} steps, wall {aw:.2f} s, CPU {ac:.2f} s")
    print(f"  compiled: {csteps} steps, wall {cw:.2f} s, CPU {cc:.2f} s "
          f"(x{aw / cw:.1f} wall, x{ac / max(cc, 1e-12):.1f} CPU)")
    print(f"  final box widths: arb max {a_box.max():.3e}, compiled max {c_box.max():.3e}; "
          f"per component compiled/arb "
          f"{', '.join(f'{v:.3f}' for v in c_box / np.maximum(a_box, 1e-300))}")
    overlap = all(a.overlaps(b) for a, b in zip(aenc.box, cenc.box))
    print(f"  the two final boxes overlap (enclose the same set): {overlap}")


@contextlib.contextmanager
def compiled_steps(modules: Sequence[Any]) -> Iterator[None]:
    """Inside: the name ``advance`` in ``modules`` is the compiled Lohner step (each
    vector field compiled once, on first use); restored on exit."""
    from certify.region.compiled.flow import advance as c_advance
    from certify.region.compiled.flow import compile_flow

    compiled: dict[str, Any] = {}

    def advance(field: Any, enc: Any, params: Any, h: float, order: int) -> Any:
        cf = compiled.get(field.name)
        if cf is None:
            cf = compiled[field.name] = compile_flow(field)
        return c_advance(cf, enc, params, h, order)

    originals = [getattr(m, HOOK) for m in modules]
    for m in modules:
        setattr(m, HOOK, advance)
    try:
        yield
    finally:
        for m, a in zip(modules, originals):
            setattr(m, HOOK, a)


def tile_passages(r: float) -> None:
    """Today's tile passage (arb) against the same code on compiled Lohner steps."""
    from flint import arb

    import certify.region.contact_map as contact_map
    import certify.region.crossing as crossing
    from certify.region.contact_map import ContactRegion, enclose_contact_box
    from symhop.models import load_model

    modules = [m for m in (contact_map, crossing) if hasattr(m, HOOK)]
    if len(modules) < 2:
        print("tile passage: certify.region no longer calls flow.advance by that name; "
              "not measured")
        return
    box = [arb(3.5)] + [arb(0, r)] * 4
    spec = ContactRegion.of(load_model("hopper", {"controller": "symhop"}))
    print(f"tile passage (apex to apex, level drop from 3.5 m, half-width {r:g}, "
          f"{spec.settings}):")
    widths = {}
    for label in ("arb tape", "compiled (first, builds)", "compiled (warm)"):
        t = _clock()
        with contextlib.ExitStack() as stack:
            if label != "arb tape":
                stack.enter_context(compiled_steps(modules))
            try:
                img = enclose_contact_box(spec, box)
                what = f"enclosed, return time {img.time.str(6)}"
                widths[label] = np.array([2 * float(v.rad()) for v in img.image])
            except Exception as exc:  # a failed proof is a result, reported as such
                what = f"FAILED ({type(exc).__name__}: {exc})"
        w, c = _since(t)
        print(f"  {label}: {what}, wall {w:.2f} s, CPU {c:.2f} s")
    if "arb tape" in widths and "compiled (warm)" in widths:
        ratio = widths["compiled (warm)"] / np.maximum(widths["arb tape"], 1e-300)
        print(f"  image widths (z, theta, phi, thetadot, phidot): arb "
              f"{', '.join(f'{v:.2e}' for v in widths['arb tape'])}; compiled/arb "
              f"{', '.join(f'{v:.3f}' for v in ratio)}")


def van_der_pol(n: int) -> None:
    """certify_region on Van der Pol (mu = 1, x* +- 0.02 in n boxes, one process) as
    it is and with its Lohner steps compiled: the whole proof, both ways."""
    import certify.region.crossing as crossing
    from certify.region import VanDerPol, certify_region

    x_star = 2.00861986087484
    print(f"van der pol region proof, x* +- 0.02 in {n} boxes, 1 process:")
    for label in ("arb tape", "compiled"):
        t = _clock()
        with contextlib.ExitStack() as stack:
            if label == "compiled":
                stack.enter_context(compiled_steps([crossing]))
            res = certify_region(VanDerPol(), [x_star - 0.02], [x_star + 0.02], [n],
                                 np.eye(1), workers=1, progress=False)
        w, c = _since(t)
        print(f"  {label}: certified {res.certified}, |DP| <= {res.contraction:.6g}, "
              f"wall {w:.2f} s, CPU {c:.2f} s")
    same_steps(x_star, 0.02 / n)


def same_steps(x: float, r: float) -> None:
    """One Van der Pol box: the compiled steps on the step lengths the arb run chose
    (the step-size rule grows h from each step's remainder, and the compiled remainders
    are smaller, so on its own the compiled run takes longer steps)."""
    from flint import arb

    import certify.region.crossing as crossing
    from certify.region.problems import VanDerPol, _vdp_box

    lengths: list[float] = []
    inner = crossing.advance

    def record(field: Any, enc: Any, params: Any, h: float, order: int) -> Any:
        adv = inner(field, enc, params, h, order)
        lengths.append(float(adv.h.mid()))
        return adv

    out = {}
    crossing.advance = record  # type: ignore[assignment]
    try:
        out["arb tape"] = _vdp_box(VanDerPol(), [arb(x, r)])
    finally:
        crossing.advance = inner
    with compiled_steps([crossing]):
        compiled, todo = crossing.advance, list(lengths)

        def forced(field: Any, enc: Any, params: Any, h: float, order: int) -> Any:
            return compiled(field, enc, params, todo.pop(0) if todo else h, order)

        crossing.advance = forced
        try:
            out["compiled on the arb run's step lengths"] = _vdp_box(VanDerPol(), [arb(x, r)])
        finally:
            crossing.advance = compiled
    print(f"  one box x* +- {r:g}, {len(lengths)} arb steps: " + "; ".join(
        f"{k}: image +- {float(v.image[0].rad()):.4g}, "
        f"|DP| <= {float(abs(v.dp[0, 0]).upper()):.4g}" for k, v in out.items()))


if __name__ == "__main__":
    main()
