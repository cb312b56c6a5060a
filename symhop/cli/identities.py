"""``symhop identities``: the exact audit of the paper's printed identities."""

from __future__ import annotations

import argparse
import json
import sys

HELP = "decide the paper's identities exactly in every contact mode"
#: what --help says of the command (argparse refills the lines)
DESCRIPTION = """
Decide each printed identity of the paper (eqs 12-35, the leg table) in each of the 16
contact modes and each psi branch of the literal paper law: holds exactly / fails (with a
counterexample) / holds under the printed assumption / undecided."""


def register(sub: argparse._SubParsersAction) -> None:
    from ..hopper.law_paper import PSI_CHOICES
    from ..hopper.model import KINEMATICS

    p = sub.add_parser("identities", help=HELP, description=DESCRIPTION)
    p.add_argument("--model", default="hopper", metavar="NAME",
                   help="the audit is of the paper's printed identities, so of the hopper "
                        "only (default: hopper)")
    p.add_argument("--kinematics", choices=KINEMATICS, default="small",
                   help="leg heights: small-angle (paper, default) or exact (sin/cos are "
                        "reduced exactly modulo sin^2 + cos^2 = 1)")
    p.add_argument("--psi", choices=PSI_CHOICES, default="sign",
                   help="psi of the law: sign (2 branches, default) or sat (12 branches)")
    p.add_argument("--claim", action="append", default=None, metavar="KEY",
                   help="only this claim (repeatable); see the table for the keys")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from certify.identities import format_text, run_audit

    from ..models.hopper_identities import identity_problem
    from .common import is_hopper

    if not is_hopper(args.model):
        raise ValueError(f"identities audits the hopper paper's printed identities; it does "
                         f"not apply to --model {args.model} (orbit, sweep, codegen and, for "
                         "polynomial models, certify do)")
    problem = identity_problem(args.kinematics, args.psi)
    known = [c.key for c in problem.claims]
    for key in args.claim or []:
        if key not in known:
            raise ValueError(f"--claim must be one of {', '.join(known)}, got {key!r}")
    keys = tuple(args.claim) if args.claim else None
    from .. import progress

    with progress.working(f"symhop identities: deciding {len(keys or known)} claims in "
                          f"every mode and branch (psi = {args.psi})"):
        audit = run_audit(problem, keys)
    if args.json:
        json.dump(audit.as_dict(), sys.stdout)
        sys.stdout.write("\n")
    else:
        print(format_text(audit))
    return 0
