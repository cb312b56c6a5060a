"""``symhop report``: regenerate ``reports/``."""

from __future__ import annotations

import argparse

from ..report import build_report, section_names


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="regenerate the reports/ folder (figures and README)")
    p.add_argument("--out", default="reports", help="output folder (default: reports)")
    p.add_argument("--only", action="append", choices=section_names(), default=None,
                   help="build only these sections (repeatable)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    path = build_report(args.out, tuple(args.only) if args.only else None)
    print(f"wrote {path}")
    return 0
