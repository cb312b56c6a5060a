"""``symhop sweep``: basin maps and parameter sweeps, on local cores or a Dask cluster."""

from __future__ import annotations

import argparse
import json
import sys

from .common import add_model_options, at_least, model_from_args, params_record, positive


def _values(text: str) -> list[float]:
    """``a,b,c`` or ``LO:HI:N`` (N evenly spaced values)."""
    import numpy as np

    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            if int(n) < 1:
                raise ValueError
            return [float(v) for v in np.linspace(float(lo), float(hi), int(n))]
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a,b,c or LO:HI:N with N >= 1, got {text!r}") from None


HELP = "basin maps (hopper) and parameter sweeps of a cycle"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help=HELP,
                       description="Many independent runs with a progress bar: all local "
                                   "cores by default, a Dask cluster with --scheduler.")
    kinds = p.add_subparsers(dest="kind", required=True)
    b = kinds.add_parser("basin", help="basin of the gait over theta0 x phi0")
    t = kinds.add_parser("param", help="spectral radius of a model's cycle against one "
                                       "parameter")
    for q in (b, t):
        add_model_options(q)
        q.add_argument("--height", type=positive, default=None,
                       help="hopper: drop / apex height [m] (default 3.5)")
        q.add_argument("--scheduler", metavar="ADDRESS",
                       help="Dask scheduler address (default: local processes)")
        q.add_argument("--workers", type=at_least(1), help="local processes (default: all cores)")
        q.add_argument("--plot", metavar="FILE.png", help="save a figure")
        q.add_argument("--json", action="store_true", help="print one JSON object")
        q.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.add_argument("--n", type=at_least(1), default=41, help="grid points per axis (default 41)")
    b.add_argument("--extent", type=positive, default=1.0,
                   help="half-width of the square of tilts [rad] (default 1)")
    b.add_argument("--t-end", type=positive, default=12.0, help="simulated time [s] (default 12)")
    b.add_argument("--rtol", type=positive, default=None,
                   help="the engine's relative tolerance for every drop (default: the "
                        "engine's, 1e-12; the apex test below needs far less)")
    b.add_argument("--atol", type=positive, default=None,
                   help="the engine's absolute tolerance (default: the engine's, 1e-14)")
    b.add_argument("--tol", type=positive, default=1e-3,
                   help="distance to the fixed point that counts as converged (default 1e-3)")
    t.add_argument("--name", required=True, help="the parameter to sweep (e.g. Gamma2)")
    t.add_argument("--values", type=_values, required=True,
                   help="values: a,b,c or LO:HI:N")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.plot is not None and not args.plot.lower().endswith(".png"):
        raise ValueError(f"--plot must end in .png, got {args.plot!r}")
    from .common import check_outputs

    check_outputs(files={"--plot": args.plot})  # before any work
    from certify.orbit.basin import basin_map
    from certify.orbit.figures import plot_basin, plot_sweep
    from certify.orbit.hopper import analyse_gait, param_sweep

    from ..models.hopper import HopperSpec

    spec = model_from_args(args)
    is_hopper = isinstance(spec, HopperSpec)
    if args.height is not None and not is_hopper:
        raise ValueError(f"--height is the hopper's; model {spec.name!r} starts from its "
                         "section's guess")
    progress = not args.no_progress
    if args.kind == "param":  # every value checked before any worker starts
        for value in args.values:
            spec.with_params({args.name: value})
    if args.kind == "basin":
        if not isinstance(spec, HopperSpec):
            raise ValueError(f"sweep basin (a grid of initial tilts) is defined for the hopper "
                             f"only, not --model {args.model}; use sweep param")
        height = 3.5 if args.height is None else args.height
        gait = analyse_gait(spec.the_hopper, height=height, check_fd=False, certify=False)
        if not gait.full.converged:
            raise ValueError(f"no fixed point to measure the basin against: {gait.full.message}")
        basin = basin_map(spec, gait.full.x, n=args.n, extent=args.extent,
                          height=height, t_end=args.t_end, tol=args.tol, rtol=args.rtol,
                          atol=args.atol,
                          scheduler=args.scheduler, workers=args.workers, progress=progress)
        if args.plot:
            plot_basin(basin, args.plot)
        if args.json:
            _dump_json({**basin.as_dict(), "params": params_record(spec)})
            sys.stdout.write("\n")
        else:
            print(f"{args.n}x{args.n} basin of the {spec.controller} gait in "
                  f"{basin.wall_time:.1f} s ({basin.engine})")
            print(f"outcomes {basin.counts()}")
            print(basin.summary())
        return 0
    sweep = param_sweep(spec, args.name, args.values, height=args.height,
                        step=spec.step, scheduler=args.scheduler, workers=args.workers,
                        progress=progress)
    if args.plot:
        plot_sweep(sweep, args.plot)
    if args.json:
        fixed = {k: v for k, v in params_record(spec).items() if k != args.name}
        _dump_json({**sweep.as_dict(), "params": fixed})
        sys.stdout.write("\n")
    else:
        print(f"{args.name} sweep of the {spec.name} cycle ({spec.controller}) in "
              f"{sweep.wall_time:.1f} s ({sweep.engine})")
        for v, r in zip(sweep.values, sweep.results):
            where = (f"apex {r.apex:.6g} m" if is_hopper else
                     ", ".join(f"{k}={x:.6g}" for k, x in r.state))
            print(f"  {args.name} = {v:.6g}: spectral radius {r.spectral_radius:.6g}, "
                  f"{r.stability}, {where}")
    return 0


def _dump_json(data: dict) -> None:
    """``data`` as strict JSON on stdout: a number that is not finite (a hopper-only
    quantity such as ``apex`` of another model, a failed cell) is ``null``, and
    ``unmeasured`` names each such field."""
    from certify.orbit.cycle import finite_or_null

    why: dict[str, str] = {}
    out = finite_or_null(data, "", why)
    out["unmeasured"] = why
    json.dump(out, sys.stdout, allow_nan=False)
