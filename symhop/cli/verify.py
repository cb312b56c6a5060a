"""``symhop verify``: re-check a certificate file exactly, without a solver."""

from __future__ import annotations

import argparse
import json
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "verify", help="re-check a certificate file in exact rational arithmetic",
        description="Re-derive every identity of CERT.json from its problem data and check the "
        "stored Gram matrices, multipliers and counterexamples exactly (no solver, no "
        "floating point).  Exit 0 only when every certified and refuted claim is proven.")
    p.add_argument("certificate", metavar="CERT.json")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from certify.sos.verify import verify_file

    result = verify_file(args.certificate)
    failed = [c for c in result.checks if not c.ok]
    if args.json:
        json.dump({"ok": result.ok, "error": result.error, "counts": result.counts(),
                   "failed": [{"id": c.id, "status": c.status, "reason": c.reason}
                              for c in failed]}, sys.stdout)
        sys.stdout.write("\n")
    else:
        if result.error:
            print(f"NOT VERIFIED: {result.error}")
        for c in failed:
            print(f"NOT VERIFIED {c.id} (claimed {c.status}): {c.reason}")
        counts = ", ".join(f"{k} {v}" for k, v in sorted(result.counts().items()))
        print(("verified: " if result.ok else "rejected: ") + (counts or "no conditions"))
    return 0 if result.ok else 1
