"""The adaptive engine's error targets, ``--rtol`` and ``--atol``: one definition (help
text, range, refusal with a fixed step) for every command that runs the engine
(``simulate``, ``sweep basin``).

The ranges are :data:`symhop.validate.RTOL_RANGE` and :data:`~symhop.validate.ATOL_RANGE`
(checked by :func:`.common.rtol` and :func:`.common.atol`); a value outside is refused by
argparse with one line naming the option and the range (exit 2).
"""

from __future__ import annotations

import argparse

from . import UsageError
from .common import atol, rtol

__all__ = ["add_tolerance_options", "refuse_with_fixed_step"]


def add_tolerance_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--rtol`` and ``--atol`` (default ``None``: the engine's own,
    :data:`symhop.engine.DEFAULT`)."""
    from ..engine import DEFAULT
    from ..validate import ATOL_RANGE, RTOL_RANGE

    for option, kind, check, bounds, default in (
            ("--rtol", "relative", rtol, RTOL_RANGE, DEFAULT.rtol),
            ("--atol", "absolute", atol, ATOL_RANGE, DEFAULT.atol)):
        parser.add_argument(option, type=check, default=None,
                            help=f"{kind} error target of each adaptive step, in "
                                 f"[{bounds[0]:g}, {bounds[1]:g}] (default {default:g}); "
                                 "refused with a fixed step, which has no error control")


def refuse_with_fixed_step(args: argparse.Namespace, why: str) -> None:
    """A :class:`~symhop.cli.UsageError` naming ``--rtol`` (or ``--atol``) if it was
    given although the run takes fixed steps; ``why`` says whose step it is
    (``"--step gives a fixed step"``)."""
    for option in ("--rtol", "--atol"):
        if getattr(args, option[2:], None) is not None:
            raise UsageError(f"{option} sets the adaptive engine's error target, but {why} "
                             "(no error control): drop one of them")
