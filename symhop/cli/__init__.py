"""The ``symhop`` command line: it parses arguments and calls library functions.

Each sub-command is a small module of this package with ``register(subparsers)``
that adds its parser and sets ``func``; :data:`COMMANDS` lists them.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import NoReturn, Sequence

#: Sub-command modules, in the order ``symhop --help`` lists them.
COMMANDS: tuple[str, ...] = ("simulate", "report")


class UsageError(Exception):
    """A bad option value: reported on one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="symhop", description=__doc__.splitlines()[0] if __doc__ else None)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name.replace('-', '_')}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UsageError, ValueError, OSError) as exc:
        print(f"symhop {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
