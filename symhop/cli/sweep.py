"""``symhop sweep``: basin maps and parameter sweeps, on local cores or a Dask cluster."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from .common import (
    add_model_options,
    at_least,
    model_from_args,
    params_record,
    positive,
)
from .tolerances import add_tolerance_options, refuse_with_fixed_step

if TYPE_CHECKING:
    import numpy as np

    from ..models.spec import ModelSpec, StartFamily


def _values(text: str) -> list[float]:
    """``a,b,c`` or ``LO:HI:N`` (N evenly spaced values), at most
    :data:`certify.orbit.model.MAX_SWEEP_VALUES` of them."""
    import numpy as np

    from certify.orbit.model import MAX_SWEEP_VALUES

    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            count = int(n)
            if count < 1:
                raise ValueError
        else:
            count = text.count(",") + 1
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a,b,c or LO:HI:N with N >= 1, got {text!r}") from None
    if count > MAX_SWEEP_VALUES:
        raise argparse.ArgumentTypeError(
            f"at most {MAX_SWEEP_VALUES} values per sweep, got {count}")
    try:
        if ":" in text:
            return [float(v) for v in np.linspace(float(lo), float(hi), count)]
        return [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a,b,c or LO:HI:N with N >= 1, got {text!r}") from None


HELP = "basin maps and parameter sweeps of a model's cycle"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help=HELP,
                       description="Many independent runs with a progress bar: all local "
                                   "cores by default, a Dask cluster with --scheduler.")
    kinds = p.add_subparsers(dest="kind", required=True)
    b = kinds.add_parser("basin", help="basin of the cycle over the model's family of "
                                       "starts (the hopper: theta0 x phi0)")
    t = kinds.add_parser("param", help="spectral radius of a model's cycle against one "
                                       "parameter")
    for q in (b, t):
        add_model_options(q)
        q.add_argument("--height", type=positive, default=None,
                       help="a model whose initial state has a height (the hopper): drop / "
                            "apex height [m] (default: the model's, 3.5 for the hopper)")
        q.add_argument("--scheduler", metavar="ADDRESS",
                       help="Dask scheduler address (default: local processes)")
        q.add_argument("--workers", type=at_least(1), help="local processes (default: all cores)")
        q.add_argument("--plot", metavar="FILE.png", help="save a figure")
        q.add_argument("--json", action="store_true", help="print one JSON object")
        q.add_argument("--no-progress", action="store_true", help="no progress bar")
    b.add_argument("--n", type=at_least(1), default=41,
                   help="grid points per axis (default 41; at most 500)")
    b.add_argument("--extent", type=positive, default=None,
                   help="half-width of the square of starts (default: the family's, 1 rad "
                        "of tilt for the hopper)")
    b.add_argument("--t-end", type=positive, default=12.0, help="simulated time [s] (default 12)")
    add_tolerance_options(b)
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
    from certify.orbit import ReturnMapError
    from certify.orbit.basin import MAX_BASIN_CELLS
    from certify.orbit.model import analyse_model, param_sweep

    from .orbit import seed_of

    if args.kind == "basin" and args.n * args.n > MAX_BASIN_CELLS:
        raise ValueError(f"--n: at most {int(MAX_BASIN_CELLS ** 0.5)} per axis "
                         f"({MAX_BASIN_CELLS} cells), got {args.n}")
    spec = model_from_args(args)
    seed = seed_of(args, spec)
    spec.the_section()
    progress = not args.no_progress
    if args.kind == "param":  # every value checked before any worker starts
        for value in args.values:
            spec.with_params({args.name: value})
    if args.kind == "basin":
        family = spec.start_family()  # a model without one: a usage error, before any work
        if spec.step is not None:
            refuse_with_fixed_step(args, f"model {spec.name!r} runs with its own fixed step "
                                         f"{spec.step:g} s")
        try:
            gait = analyse_model(spec, seed=seed, check_fd=False, check_step=False,
                                 certify=False, subsystems=False)
            answer = "" if gait.full.converged else gait.full.message
        except ReturnMapError as exc:
            answer = str(exc)
        if answer:  # an answer, not a usage error: exit 1
            print(f"NO CYCLE: model {spec.name} ({spec.controller}) has no cycle to measure "
                  f"the basin against: {answer}; exit status 1")
            return 1
        return _basin(args, spec, family, gait.full.x, seed, progress)
    sweep = param_sweep(spec, args.name, args.values, seed=seed, scheduler=args.scheduler,
                        workers=args.workers, progress=progress)
    if args.plot:
        from certify.orbit.figures import plot_sweep

        plot_sweep(sweep, args.plot)
    if args.json:
        fixed = {k: v for k, v in params_record(spec).items() if k != args.name}
        _dump_json({**sweep.as_dict(), "params": fixed})
        sys.stdout.write("\n")
        return 0
    found = sum(r.converged for r in sweep.results)
    print(f"{args.name} sweep of the {spec.name} cycle ({spec.controller}, return map on the "
          f"section {sweep.section}) in {sweep.wall_time:.1f} s ({sweep.engine}): a cycle at "
          f"{found} of {len(sweep.results)} values")
    for v, r in zip(sweep.values, sweep.results):
        if not r.converged:
            print(f"  {args.name} = {v:.6g}: no cycle ({r.message or r.stability})")
            continue
        where = ", ".join(f"{k}={x:.6g}" for k, x in r.state)
        rho = (f"{r.spectral_radius:.6g}" if r.resolved(r.spectral_radius)
               else f"< {r.resolution:.1e}")
        print(f"  {args.name} = {v:.6g}: spectral radius {rho}, {r.stability}, {where}")
    return 0


def _basin(args: argparse.Namespace, spec: ModelSpec, family: StartFamily,
           target: np.ndarray, seed: dict[str, float] | None, progress: bool) -> int:
    """The basin map of ``spec``'s cycle (through ``target``) over ``family``."""
    from certify.orbit.basin import basin_map
    from certify.orbit.figures import plot_basin

    basin = basin_map(spec, target, family=family, n=args.n,
                      extent=args.extent, start=seed, t_end=args.t_end, tol=args.tol,
                      rtol=args.rtol, atol=args.atol, scheduler=args.scheduler,
                      workers=args.workers, progress=progress)
    if args.plot:
        plot_basin(basin, args.plot)
    if args.json:
        _dump_json({**basin.as_dict(), "params": params_record(spec)})
        sys.stdout.write("\n")
    else:
        print(f"{args.n}x{args.n} basin of the {basin.model} cycle ({basin.controller}) over "
              f"{' x '.join(basin.axes)} in {basin.wall_time:.1f} s ({basin.engine})")
        print(f"outcomes {basin.counts()}")
        print(basin.summary())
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
