"""``symhop simulate``: one run of a model (the hopper by default)."""

from __future__ import annotations

import argparse
import json
import sys

from .common import (
    add_model_options,
    check_outputs,
    check_suffix,
    finite,
    listing,
    model_from_args,
    param_overrides,
    positive,
    step_and_end,
)
from .tolerances import add_tolerance_options, refuse_with_fixed_step

HELP = "simulate a model (the hopper from a tilted drop)"
#: The hopper's initial-state options (keys of its initial-state builder).
HOPPER_START = ("height", "theta0", "phi0", "zdot0")


def register(sub: argparse._SubParsersAction) -> None:
    from ..engine import DEFAULT

    p = sub.add_parser("simulate", help=HELP,
                       description="Simulate a model from its initial state: the hopper "
                                   "dropped from rest at --height, another model from its "
                                   "default start changed by --init NAME=VALUE.  The JSON "
                                   "records every parameter of the run and a `warnings` list: "
                                   "for the hopper, angles past the small-angle model's range "
                                   "(0.5 rad) or an exact-kinematics body that turned over.")
    add_model_options(p)
    p.add_argument("--height", type=positive, default=None,
                   help="hopper: initial height z [m] (default 3.5)")
    p.add_argument("--theta0", type=finite, default=None, help="hopper: initial pitch [rad]")
    p.add_argument("--phi0", type=finite, default=None, help="hopper: initial roll [rad]")
    p.add_argument("--zdot0", type=finite, default=None,
                   help="hopper: initial vertical speed [m/s]")
    p.add_argument("--init", action="append", default=[], metavar="NAME=VALUE",
                   help="an initial value by name (repeatable): a state of the model, or a "
                        "key of its initial-state builder")
    p.add_argument("--t-end", type=positive, default=None,
                   help="final time [s] (default: the model's, 5 for the hopper); memory "
                        f"stays bounded for any value: at most {DEFAULT.max_samples} samples "
                        "are kept (every other one dropped when full), and a run stops after "
                        f"{DEFAULT.max_events} events or {DEFAULT.max_steps} steps")
    add_tolerance_options(p)
    p.add_argument("--step", type=positive, default=None,
                   help="a fixed step [s] with no error control, only if you want one, "
                        f"in [--t-end / {DEFAULT.max_steps:,}, --t-end] "
                        "(default: adaptive DOP853 at --rtol/--atol; a model that sets its own "
                        "fixed step says so in the output, and refuses --rtol/--atol)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="FILE", help="save the trajectory (.npz or .csv)")
    p.add_argument("--plot", metavar="FILE.png", help="plot height, angles and mode")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import progress
    from ..engine import GRID_1MS
    from ..io import atomic_paths
    from ..models.analysis import summarize
    from ..models.hopper import HopperSpec
    from ..simulate import simulate

    check_suffix("--out", args.out, (".npz", ".csv"))
    check_suffix("--plot", args.plot, (".png",))
    check_outputs(files={"--out": args.out, "--plot": args.plot})  # before any work
    spec = model_from_args(args)
    t_end = spec.t_end if args.t_end is None else args.t_end
    step = step_and_end(args.step, t_end, spec.step)
    if step is not None:
        refuse_with_fixed_step(args, "--step gives a fixed step" if args.step is not None else
                               f"model {spec.name!r} runs with its own fixed step {spec.step:g} s")
    values = param_overrides(args, "init")
    for name in HOPPER_START:
        if getattr(args, name) is not None:
            values[name] = getattr(args, name)
    if args.plot and not isinstance(spec, HopperSpec):
        raise ValueError(f"--plot draws the hopper's height, angles and mode; not available "
                         f"for --model {args.model}")
    x0 = spec.initial_state(values)
    # saved or drawn runs get a 1 ms grid of the dense output (one sample per adaptive
    # step would draw a flight as straight segments); the JSON summary is the same run
    config = GRID_1MS if (args.out or args.plot) else None
    with progress.engine_time(t_end, f"symhop simulate --t-end {t_end:g}"):
        traj = simulate(spec.system, x0, t_end, step=step, rtol=args.rtol, atol=args.atol,
                        config=config, observers=spec.observers())
    summary = summarize(spec, traj)
    outputs = [(name, path) for name, path in (("out", args.out), ("plot", args.plot)) if path]
    # every output written beside its place, then all renamed (errors name the user's path)
    with atomic_paths([path for _, path in outputs]) as tmps:
        for (name, _), tmp in zip(outputs, tmps):
            if name == "out":
                traj.save(tmp)
            elif isinstance(spec, HopperSpec):
                from ..plots import plot_trajectory

                plot_trajectory(spec.the_hopper, traj, tmp)
    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        warnings = summary.get("warnings", [])
        flag = f"; {len(warnings)} validity warning(s), see below" if warnings else ""
        print(f"status: {summary['status']} ({summary['message']}){flag}")
        visited = ", ".join(summary["modes_visited"])
        print(f"events: {summary['n_events']}, modes visited: {visited}")
        if step is not None:
            whose = "--step" if args.step is not None else "the model's fixed step"
            print(f"steps: fixed {step:g} s ({whose}; no error control)")
        if "apex_heights" in summary:
            print(f"apex heights [m]: {listing(summary['apex_heights'], '.4f')}")
        final = ", ".join(f"{k}={v:.6g}" for k, v in summary["final_state"].items())
        print(f"final state at t={summary['t_final']:.6g} s: {final}")
        last = summary.get("last_event")
        if last:
            after = ", ".join(f"{k}={v:.10g}" for k, v in last["state_after"].items())
            print(f"after the last event (t={last['time']:.10g} s, "
                  f"{', '.join(last['guards'])}): {after}")
        section = summary.get("section")
        if section and section["last"]:
            at = ", ".join(f"{k}={v:.6g}" for k, v in section["last"]["state"].items())
            print(f"section {section['name']}: {section['crossings']} crossings, the last at "
                  f"t={section['last']['time']:.10g} s: {at}")
        drift = summary["energy_drift"]
        what = "mechanical energy" if isinstance(spec, HopperSpec) else "the energy"
        print(f"relative drift of {what}: " + ("no energy defined" if drift is None
                                               else f"{drift:.3e}"))
        for w in warnings:
            print(f"WARNING: {w['message']}")
    return 0
