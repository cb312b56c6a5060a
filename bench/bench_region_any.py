"""Benchmark: rigorous regions of attraction of any hybrid cycle (events as sections).

* Rimless wheel, closed form: at the zoo defaults and two other (alpha, gamma), the core
  ``S = v* +- --core`` (mid-stance speed, ``--core-tiles`` tiles, by contraction) and the
  set of mid-stance speeds of every post-impact speed in ``[1.02 w_min, 3 w*]``
  (``w_min^2 = 2 (g/l)(1 - cos(alpha - gamma))``: the start passes the vertical) chained
  into it (``--tiles`` tiles, C^0 enclosures).  It prints whether the certified set
  covers ``[1.02 w_min, 3 w*]`` and lies in ``w > w_min`` (converted exactly by energy:
  ``v^2 = w^2 - w_min^2``), with the float baseline a user would write (the stride map
  iterated from 1000 starts: proves nothing).
* Van der Pol, mu = 1, through the generic path: ``y* +- --vdp`` on the zoo's section
  ``x = 0`` rising, ``--vdp-tiles`` tiles.
* Compass gait: the core ``+- --cg`` in the real Jordan coordinates ``z``; and, with
  ``--cg-chart R``, the axis box ``|y - y*|_inf <= R`` of its chart chained into the
  core ``+-2e-3`` (the CLI's ``--region-outer-chart``, ``--cg-chart-tiles`` tiles along
  the widest side) in waves, against the same tiles each chained into the core alone
  (the method without waves) and the float check a user would write: the engine's
  return map iterated 30 times from 1000 random starts in the box (proves nothing).

Run: ``.venv/bin/python bench/bench_region_any.py [--quick] [--workers 2] [--verify]
[--cg-chart R [--cg-chart-tiles N]]``.
Wall and CPU seconds (this process and its workers) are printed with the load average.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import time

import numpy as np

WHEELS = ((math.pi / 8, 0.08), (0.3, 0.1), (0.35, 0.06))  # (alpha, gamma) [rad]


def _cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def wheel_sets(alpha: float, gamma: float, g_l: float = 9.81) -> dict[str, float]:
    """The closed form: ``w*``, ``w_min`` and the mid-stance speeds of ``1.02 w_min`` and
    ``3 w*``."""
    ws = math.sqrt(4 * g_l * math.sin(alpha) * math.sin(gamma)) / math.tan(2 * alpha)
    wmin = math.sqrt(2 * g_l * (1 - math.cos(alpha - gamma)))

    def v(w: float) -> float:
        return math.sqrt(w * w - wmin * wmin)

    return {"w_star": ws, "w_min": wmin, "v_star": v(ws), "v_lo": v(1.02 * wmin),
            "v_hi": v(3 * ws)}


def run_wheel(alpha: float, gamma: float, args: argparse.Namespace) -> dict[str, object]:
    from certify.orbit.model import analyse_model
    from certify.region import certify_region, verify_region
    from certify.region.chain import ChainPlan
    from certify.region.hybrid_map import HybridRegion
    from symhop.models import load_model

    ref = wheel_sets(alpha, gamma)
    model = load_model("rimless_wheel", overrides={"alpha": alpha, "gamma": gamma})
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    spec = HybridRegion.of(model, fp.y, [[1.0]])
    vs = spec.centre[0]
    # the set D in z = v - v*, padded outwards by 1e-3 of its width (covers the target)
    lo, hi = ref["v_lo"] - vs, ref["v_hi"] - vs
    pad = 1e-3 * (hi - lo)
    plan = ChainPlan((lo - pad,), (hi + pad,), (args.tiles,), max_links=24,
                     min_side=1.0 / (args.tiles * 4), shrink=1.0)
    t0, c0 = time.perf_counter(), _cpu()
    res = certify_region(spec, [-args.core], [args.core], [args.core_tiles], np.eye(1),
                         workers=args.workers, progress=False, drops=plan)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    proven = res.proven_tiles
    covered = res.drops_ok
    v_min_proven = vs + min((c["box"][0][0] for c in proven), default=math.nan)
    out: dict[str, object] = {"alpha": alpha, "gamma": gamma, **ref, "v_star_float": vs,
           "core_certified": res.certified, "core_bound": res.contraction,
           "tiles": len(res.chains), "tiles_proven": len(proven), "covers_target": covered,
           "inside_w_gt_w_min": bool(v_min_proven > 0),
           "max_links": max((len(c["links"]) for c in proven), default=0),
           "first_failure": next(((c["box"], c["error"]) for c in res.chains
                                  if "error" in c), None),
           "wall_s": round(wall, 1), "cpu_s": round(cpu, 1)}
    if args.verify and res.certified:
        t0, c0 = time.perf_counter(), _cpu()
        ok, why = verify_region(res.as_dict(), workers=args.workers, progress=False)
        out.update(verified=ok, verify_reason=why, verify_wall_s=round(time.perf_counter() - t0, 1),
                   verify_cpu_s=round(_cpu() - c0, 1))
    t0 = time.perf_counter()
    c2 = math.cos(2 * alpha) ** 2
    k = 4 * 9.81 * math.sin(alpha) * math.sin(gamma)
    for w in np.linspace(1.02 * ref["w_min"], 3 * ref["w_star"], 1000):
        for _ in range(40):
            w = math.sqrt(c2 * (w * w + k))
    out["float_baseline_s"] = round(time.perf_counter() - t0, 4)
    return out


def run_core(name: str, half: float, tiles: int, args: argparse.Namespace) -> dict[str, object]:
    from certify.orbit.model import analyse_model
    from certify.region import certify_region, verify_region
    from certify.region.hybrid_map import HybridRegion, region_chart
    from symhop.models import load_model

    model = load_model(name)
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    spec = HybridRegion.of(model, fp.y, region_chart(fp.jacobian))
    k = len(fp.y)
    t0, c0 = time.perf_counter(), _cpu()
    res = certify_region(spec, [-half] * k, [half] * k, [tiles] * k, np.eye(k),
                         workers=args.workers, progress=False)
    out: dict[str, object] = {"model": name, "half_width_z": half, "tiles_per_side": tiles,
           "certified": res.certified, "reason": res.reason, "bound": res.contraction,
           "spectral_radius": fp.spectral_radius,
           "wall_s": round(time.perf_counter() - t0, 1), "cpu_s": round(_cpu() - c0, 1)}
    if args.verify and res.certified:
        ok, why = verify_region(res.as_dict(), workers=args.workers, progress=False)
        out.update(verified=ok)
    return out


def run_chart(r: float, tiles: int, args: argparse.Namespace) -> dict[str, object]:
    from certify.orbit.model import analyse_model, return_map
    from certify.region import certify_region, verify_region
    from certify.region.chain import certify_chains, chart_plan, proves
    from certify.region.hybrid_map import HybridRegion
    from symhop.models import load_model

    model = load_model("compass_gait")
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    spec = HybridRegion.at_cycle(model, fp)
    k = len(fp.y)
    plan = chart_plan(spec.basis, [-r] * k, [r] * k, tiles, max_links=24,
                      min_side=1.0 / tiles, shrink=1.0)
    t0, c0 = time.perf_counter(), _cpu()
    res = certify_region(spec, [-2e-3] * k, [2e-3] * k, [4] * k, np.eye(k),
                         workers=args.workers, progress=False, drops=plan)
    out: dict[str, object] = {
        "chart_half_width": r, "core_certified": res.certified, "converges": res.drops_ok,
        "tiles": len(res.chains), "outside": res.outside_tiles,
        "chained": len(res.proven_tiles),
        "max_links": max((len(c["links"]) for c in res.proven_tiles), default=0),
        "wall_s": round(time.perf_counter() - t0, 1), "cpu_s": round(_cpu() - c0, 1)}
    out.update(links=sum(len(c["links"]) for c in res.proven_tiles),
               core_wall_s=round(res.seconds, 1), chains_wall_s=round(res.chain_seconds, 1))
    if res.certified:  # the baseline: the same tiles, each chain into S alone
        t0, c0 = time.perf_counter(), _cpu()
        alone = certify_chains(spec, plan, res.region, workers=args.workers, progress=False,
                               waves=False)
        proven = [c for c in alone if proves(c)]
        out.update(into_s_alone_chained=len(proven),
                   into_s_alone_links=sum(len(c["links"]) for c in proven),
                   into_s_alone_max_links=max((len(c["links"]) for c in proven), default=0),
                   into_s_alone_wall_s=round(time.perf_counter() - t0, 1),
                   into_s_alone_cpu_s=round(_cpu() - c0, 1))
    if args.verify and res.certified:
        t0, c0 = time.perf_counter(), _cpu()
        ok, _ = verify_region(res.as_dict(), workers=args.workers, progress=False)
        out.update(verified=ok, verify_wall_s=round(time.perf_counter() - t0, 1),
                   verify_cpu_s=round(_cpu() - c0, 1))
    rm, sec = return_map(model), model.section
    ys = np.asarray(fp.y, dtype=float)
    rm.coords(np.insert(ys, model.system.state_names.index(sec.state), sec.value))
    rng = np.random.default_rng(5)
    t0, worst = time.perf_counter(), 0.0
    for _ in range(1000):
        y = ys + rng.uniform(-r, r, k)
        for _ in range(30):
            y = rm.evaluate(y, jacobian=False, guess=sec.value).y1
        worst = max(worst, float(np.max(np.abs(y - ys))))
    out.update(float_baseline_s=round(time.perf_counter() - t0, 1),
               float_worst_after_30=float(f"{worst:.2g}"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the zoo wheel only, 8 tiles")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--verify", action="store_true")
    ap.add_argument("--core", type=float, default=0.05)
    ap.add_argument("--core-tiles", type=int, default=100)
    ap.add_argument("--tiles", type=int, default=32)
    ap.add_argument("--vdp", type=float, default=0.04)
    ap.add_argument("--vdp-tiles", type=int, default=10)
    ap.add_argument("--cg", type=float, default=1e-6)
    ap.add_argument("--cg-chart", type=float, default=None, metavar="R")
    ap.add_argument("--cg-chart-tiles", type=int, default=4)
    args = ap.parse_args()
    if args.cg_chart is not None:
        print(f"load average before: {os.getloadavg()}")
        print("compass_gait chart", run_chart(args.cg_chart, args.cg_chart_tiles, args))
        print(f"load average after: {os.getloadavg()}")
        return
    print(f"load average before: {os.getloadavg()}")
    wheels = WHEELS[:1] if args.quick else WHEELS
    if args.quick:
        args.tiles = 8
    for alpha, gamma in wheels:
        print("rimless_wheel", run_wheel(alpha, gamma, args), flush=True)
    print("van_der_pol", run_core("van_der_pol", args.vdp, args.vdp_tiles, args), flush=True)
    if not args.quick:
        print("compass_gait", run_core("compass_gait", args.cg, 1, args), flush=True)
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
