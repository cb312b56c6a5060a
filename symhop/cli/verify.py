"""``symhop verify``: re-check a certificate exactly, against the model it names."""

from __future__ import annotations

import argparse
import json
import sys

MAX_LISTED = 60  # failures printed one per line; the rest are counted
HELP = "re-check a certificate against its model, in exact arithmetic"
#: what --help says of the command (argparse refills the lines)
DESCRIPTION = """
Rebuild the model that CERT.json names (controller, psi, kinematics, exact parameters,
modes), re-extract its system, Lyapunov functions and claims, and require the file to match
them exactly; then check every stored Gram matrix, multiplier, witness and counterexample in
exact rational arithmetic (no solver, no floating point).  Exit 0 when every certified and
refuted claim is proven, 1 when any check fails (each reason listed), 2 when CERT.json
cannot be read as a certificate."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help=HELP, description=DESCRIPTION)
    p.add_argument("certificate", metavar="CERT.json", nargs="?")
    p.add_argument("--merge", nargs="+", metavar="SHARD.json", default=None,
                   help="region shards (symhop orbit --region-shard): verify each, then check "
                   "exactly that together they tile the drop set with one core and one model")
    p.add_argument("--standalone", action="store_true",
                   help="check only the file's internal consistency, without rebuilding its "
                   "model (says nothing about which system it is about)")
    p.add_argument("--trust-model", action="store_true",
                   help="let the certificate's origin name a model outside the registry "
                   "(a module or file, which verification then imports and runs); off by "
                   "default")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .region_verify import region_file, run_merge, run_verify

    if (args.certificate is None) == (args.merge is None):
        raise ValueError("symhop verify needs CERT.json or --merge SHARD.json ..., not "
                         + ("both" if args.merge else "neither"))
    if args.merge is not None:
        return run_merge(args)
    from ..io import read_text_bounded

    # read once, bounded, before anything else: a FIFO, a device or a huge file is one
    # line (exit 2) at once, never a wait or a MemoryError (the readers below re-read a
    # file that passed)
    read_text_bounded(args.certificate, "certificate")

    region = region_file(args.certificate)
    if region is not None:  # a region of attraction (certify.region), not an SOS file
        return run_verify(args, region)
    from certify.sos.files.verify import STANDALONE_WARNING, verify_file

    result = verify_file(args.certificate, standalone=args.standalone,
                         trust_model=args.trust_model)
    failed = [c for c in result.checks if not c.ok]
    if args.standalone:
        print(f"symhop verify: {STANDALONE_WARNING}", file=sys.stderr)
    if args.json:
        json.dump({"ok": result.ok, "standalone": result.standalone,
                   "bound_to_model": result.rebuilt, "errors": result.errors,
                   "notes": result.notes, "counts": result.counts(),
                   "failed": [{"id": c.id, "status": c.status, "reason": c.reason}
                              for c in failed]}, sys.stdout)
        sys.stdout.write("\n")
        return 0 if result.ok else 1
    lines = [f"NOT VERIFIED: {e}" for e in result.errors]
    lines += [f"NOT VERIFIED {c.id} (claimed {c.status}): {c.reason}" for c in failed]
    for line in lines[:MAX_LISTED]:
        print(line)
    if len(lines) > MAX_LISTED:
        print(f"... and {len(lines) - MAX_LISTED} more problems (--json lists every one)")
    for note in result.notes:
        print(f"note: {note}")
    counts = ", ".join(f"{k} {v}" for k, v in sorted(result.counts().items()))
    scope = (STANDALONE_WARNING if args.standalone else "bound to its model (re-extracted)"
             if result.rebuilt else "not bound: the model it names was not rebuilt")
    from certify.sos.hybrid.casadi_poly import NUMBERS_READING

    print(("verified: " if result.ok else "rejected: ") + (counts or "no conditions")
          + f" [{scope}] ({NUMBERS_READING})")
    return 0 if result.ok else 1
