"""``symhop report``: regenerate ``reports/``."""

from __future__ import annotations

import argparse

from . import UsageError
from .common import add_model_options, check_outputs, is_hopper, model_from_args

HELP = "regenerate the reports/ folder (figures and README)"


def register(sub: argparse._SubParsersAction) -> None:
    from ..report import section_names

    p = sub.add_parser("report", help=HELP)
    p.add_argument("--out", default="reports", help="output folder (default: reports)")
    p.add_argument("--only", action="append", choices=section_names(), default=None,
                   help="build only these sections (repeatable)")
    add_model_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..report import build_report

    check_outputs(folders={"--out": args.out})  # before any work
    spec = None
    if not is_hopper(args.model):
        spec = model_from_args(args)  # orbit, certificates and codegen run on any model
    else:
        given = [f"--{k}" for k in ("controller", "psi", "kinematics") if getattr(args, k)]
        if given or args.param:
            raise UsageError(f"{' '.join(given + ['--param'] * bool(args.param))}: the "
                             "report's hopper sections build the paper's hopper with each "
                             "of its laws themselves; model options apply to another --model")
    path = build_report(args.out, tuple(args.only) if args.only else None, spec=spec)
    print(f"wrote {path}")
    return 0
