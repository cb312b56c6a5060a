"""The ``symhop`` command line: it parses arguments and calls library functions.

Each sub-command is a small module of this package with a one-line ``HELP`` and
``register(subparsers)`` that adds its parser and sets ``func``; the modules are
discovered, so adding a command is adding a file.  Only the command being run is
registered in full (the others are listed by their ``HELP``), and a command module
imports the libraries it needs inside ``register`` and ``run``, never at its top: so
``symhop --help`` loads no numerical library and ``symhop simulate`` none of the
checks' (``bench/bench_startup.py`` measures it, ``tests/test_cli_startup.py`` pins it).

Exit codes (one convention for every command):

* ``0``: done; ``1``: the command ran but its answer is negative (a verification
  rejected, a Newton solve that did not converge), with the reasons on stdout;
* ``2``: unusable input (an option, a file, a parameter or a model): one line on
  stderr naming it and what is accepted, nothing written;
* ``130``: interrupted (Ctrl-C; ``143`` for SIGTERM): one line on stderr; files
  already in place are intact, since every output is written to a temporary sibling
  and renamed only if no signal was recorded (:mod:`symhop.interrupt`), and the
  half-built sibling is removed.  (A signal that comes after an output was renamed
  says so: "it had written FILE".)

Every output path is checked before any work (:func:`.common.check_outputs`), and
the outputs of one command are renamed together at its end (:func:`symhop.io.
atomic_paths`), so a refused one leaves nothing written.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import re
import signal
import sys
from typing import NoReturn, Sequence

from .. import interrupt
from ..interrupt import Terminated, sigterm_handler

__all__ = ["EXIT_INTERRUPTED", "EXIT_TERMINATED", "UsageError", "build_parser",
           "command_modules", "main"]

#: Exit status of an interrupted command (128 + SIGINT, what a shell reports).
EXIT_INTERRUPTED = 130
#: Exit status of a terminated command (128 + SIGTERM).
EXIT_TERMINATED = 143


#: SIGTERM raised as an exception (:class:`symhop.interrupt.Terminated`)
_Terminated = Terminated
#: the handler main() installs, for a process's pid (forked workers die of SIGTERM quietly)
_sigterm_handler = sigterm_handler


def command_modules() -> list[str]:
    """Names of the modules of this package that define a sub-command."""
    names = []
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "register"):
            names.append(info.name)
    return sorted(names)


class UsageError(Exception):
    """A bad option value: reported on one line, exit code 2."""


# A token that starts with '-' followed by a digit, '.' or inf/nan is a value, not an
# option: argparse's own pattern misses '-1e6' and '-inf' ("expected one argument").
# Safe because no option of symhop starts with a digit.
_NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_VALUE

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


class _Version(argparse.Action):
    """``--version``: looked up only when asked (importlib.metadata costs ~30 ms a start)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS,
                 default: str = argparse.SUPPRESS, help: str | None = None) -> None:
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: object, option_string: str | None = None) -> NoReturn:
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("symhop")
        except PackageNotFoundError:  # pragma: no cover - running from a source tree
            text = "unknown (not installed)"
        print(f"symhop {text}")
        parser.exit()


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``symhop`` parser with the discovered sub-commands.

    Parameters
    ----------
    only : str, optional
        Register only the sub-command ``only`` with its options (what ``main`` does for
        the command it runs); the others are listed with their ``HELP`` line.  ``None``:
        every sub-command in full.
    """
    parser = _Parser(prog="symhop", description=(
        "symhop: the four-spring hopper of Rajaoarisoa & M'Sirdi (ICINCO 2007) as a "
        "symbolic hybrid system: simulate it, audit the paper's identities, certify "
        "Lyapunov conditions, analyse the gait's orbital stability, export C."))
    parser.add_argument("--version", action=_Version, help="show the version and exit")
    # Not required=True: argparse would then answer `symhop --bogus` with "the
    # following arguments are required" instead of naming --bogus; main() checks it.
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    for name in command_modules():
        module = importlib.import_module(f"{__name__}.{name}")
        if only is None or name == only:
            module.register(sub)
        else:
            sub.add_parser(name, help=module.HELP)
    return parser


def _command_of(argv: Sequence[str]) -> str:
    """The sub-command named in ``argv``: its first word that is not an option (``""``
    when there is none; a misspelt one registers nothing and argparse names it)."""
    return next((a for a in argv if not a.startswith("-")), "")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``symhop`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code
    (see the module docstring: 2 and one line on stderr for bad input).

    SIGINT and SIGTERM are recorded as well as raised (:mod:`symhop.interrupt`): a
    command whose ``KeyboardInterrupt`` was swallowed on the way (by CasADi, say) is
    stopped at its next output and still exits 130 (143), and outputs it had not yet
    renamed into place are untouched."""
    words = list(sys.argv[1:] if argv is None else argv)
    # named before parsing: a Ctrl-C while the commands are imported says which one
    command = f"symhop {words[0]}" if words and not words[0].startswith("-") else "symhop"
    with interrupt.handling():
        try:
            parser = build_parser(only=_command_of(words))
            args = parser.parse_args(words)
            if args.command is None:
                parser.error("a command is required: one of " + ", ".join(command_modules())
                             + " (symhop --help for more)")
            command = f"symhop {args.command}"
            code = int(args.func(args) or 0)
            interrupt.check()  # a Ctrl-C swallowed on the way still ends as one
            return code
        except BaseException as exc:  # noqa: BLE001 - sorted below, others re-raised
            interrupt.quiet()  # a second Ctrl-C must not turn the message into a traceback
            return _ending(command, exc)


def _ending(command: str, exc: BaseException) -> int:
    """The exit code of ``command`` ended by ``exc`` (one line on stderr), or ``exc``
    raised again when it is not symhop's to report."""
    signum = interrupt.received()
    if signum is None and isinstance(exc, KeyboardInterrupt):
        signum = signal.SIGINT
    if signum is None and isinstance(exc, Terminated):
        signum = signal.SIGTERM
    if signum is not None:  # whatever the exception: a swallowed interrupt may surface
        word, code = (("terminated", EXIT_TERMINATED) if signum == signal.SIGTERM
                      else ("interrupted", EXIT_INTERRUPTED))
        done = interrupt.written()
        tail = ("files already in place are unchanged" if not done else
                f"it had written {', '.join(map(str, done))}; other files already in "
                "place are unchanged")
        print(f"{command}: {word}; {tail}", file=sys.stderr)
        return code
    if isinstance(exc, BrokenPipeError):  # `symhop ... | head`: the reader left
        sys.stderr.close()
        return 0
    if isinstance(exc, (UsageError, ValueError, OSError)):
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 2
    raise exc


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
