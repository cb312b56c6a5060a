"""``symhop codegen``: write the controller, supervisor and flows as C99 sources."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from . import UsageError
from .common import add_model_options, check_outputs, model_from_args

HELP = "export the controller, supervisor and mode flows as C99"
#: what --help says of the command (argparse refills the lines)
DESCRIPTION = """
Write C99 sources (no heap; gcc -std=c99 -Wall -Wextra -Werror clean), a documented header,
a closed-loop example main.c printing the apex heights, and a Makefile.  The folder is built
whole and lists what it owns in {manifest}: a later export replaces exactly those files
(sources, objects, binary) and keeps any other file."""


def register(sub: argparse._SubParsersAction) -> None:
    from ..codegen import DEFAULT_CONTROLLER, PRECISIONS
    from ..codegen.folder import MANIFEST

    p = sub.add_parser("codegen", help=HELP, description=DESCRIPTION.format(manifest=MANIFEST))
    add_model_options(p, hopper_controller=DEFAULT_CONTROLLER)
    p.add_argument("--out", default="build/c", help="output folder (default: build/c)")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty folder that symhop codegen did not create "
                        "(same-named files are replaced, others kept)")
    p.add_argument("--precision", choices=PRECISIONS, default="double",
                   help="casadi_real of the generated code (default: double)")
    p.add_argument("--prefix", default=None,
                   help="the <model> of every C name (default: hopper_<controller>_<kinematics>"
                        " for the hopper, the system name for another model)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..codegen.export import check_prefix
    from ..codegen.folder import check_folder

    # refuse before the slow part: the folder, its parent, the prefix
    check_outputs(folders={"--out": args.out})
    check_folder(Path(args.out), args.force)
    if args.prefix is not None:
        try:
            check_prefix(args.prefix)
        except ValueError as exc:
            raise UsageError(f"--prefix: {exc}") from None
    from ..codegen.model import export_model

    spec = model_from_args(args)
    command = "symhop " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:] \
        else "symhop codegen"
    result = export_model(spec, args.out, args.precision, args.prefix, command,
                          force=args.force)
    print(f"wrote {len(result.files)} files for {spec.system.name} "
          f"({len(spec.system.modes)} modes, {len(result.blocks)} blocks, "
          f"casadi_real = {result.precision}) into {result.out}/")
    print(f"header: {result.out}/{result.prefix}.h; work arrays: "
          f"{result.work_bytes} bytes per {result.prefix}_work")
    out = shlex.quote(str(result.out))
    print(f"build and run: make -C {out} && {out}/{result.example}  "
          f"(it prints the `symhop simulate ... --json` command to compare with)")
    return 0
