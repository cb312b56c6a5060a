"""``symhop simulate``: one run of the hopper."""

from __future__ import annotations

import argparse
import json
import sys

from ..hopper.analysis import summarize
from ..simulate import simulate
from .common import add_model_options, finite, hopper_from_args, positive


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="simulate the hopper from a tilted drop",
                       description="Simulate the hopper dropped from rest at --height.")
    add_model_options(p)
    p.add_argument("--height", type=positive, default=3.5,
                   help="initial height z [m] (default 3.5)")
    p.add_argument("--theta0", type=finite, default=0.0, help="initial pitch [rad] (default 0)")
    p.add_argument("--phi0", type=finite, default=0.0, help="initial roll [rad] (default 0)")
    p.add_argument("--zdot0", type=finite, default=0.0, help="initial vertical speed [m/s]")
    p.add_argument("--t-end", type=positive, default=5.0, help="final time [s] (default 5)")
    p.add_argument("--step", type=positive, default=5e-4, help="RK8 step [s] (default 5e-4)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="FILE", help="save the trajectory (.npz or .csv)")
    p.add_argument("--plot", metavar="FILE.png", help="plot height, angles and mode")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for option, name in ((args.out, "--out"), (args.plot, "--plot")):
        if option is not None:
            allowed = (".npz", ".csv") if name == "--out" else (".png",)
            if not option.lower().endswith(allowed):
                raise ValueError(f"{name} must end in {' or '.join(allowed)}, got {option!r}")
    if args.step > args.t_end:
        raise ValueError(f"--step must be in (0, --t-end = {args.t_end}], got {args.step}")
    hopper = hopper_from_args(args)
    x0 = hopper.initial_state(args.height, args.theta0, args.phi0, args.zdot0)
    traj = simulate(hopper.system, x0, args.t_end, step=args.step)
    summary = summarize(hopper, traj)
    if args.out:
        traj.save(args.out)
    if args.plot:
        from ..plots import plot_trajectory

        plot_trajectory(hopper, traj, args.plot)
    if args.json:
        json.dump(summary, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(f"status: {summary['status']} ({summary['message']})")
        visited = ", ".join(summary["modes_visited"])
        print(f"events: {summary['n_events']}, modes visited: {visited}")
        apexes = ", ".join(f"{a:.4f}" for a in summary["apex_heights"]) or "none"
        print(f"apex heights [m]: {apexes}")
        final = ", ".join(f"{k}={v:.6g}" for k, v in summary["final_state"].items())
        print(f"final state at t={summary['t_final']:.6g} s: {final}")
        print(f"relative drift of mechanical energy: {summary['energy_drift']:.3e}")
    return 0
