"""Options and checks shared by the sub-commands: the model (``--model``), its law and
parameters, output names, steps.

:func:`add_model_options` and :func:`model_from_args` are the one place the CLI turns
options into a :class:`~symhop.models.spec.ModelSpec`; the commands then work on the
spec (and on its hopper, for the hopper-only analyses).  Every check of user input
lives here, so each command reports a bad value the same way: one line naming the
option and what it accepts (exit 2, see :mod:`symhop.cli`).
"""

from __future__ import annotations

import argparse
from fractions import Fraction
from typing import TYPE_CHECKING, Callable, Sequence

from . import UsageError

if TYPE_CHECKING:
    from ..hopper.system import Hopper
    from ..models.hopper import HopperSpec
    from ..models.spec import ModelSpec


def add_model_options(parser: argparse.ArgumentParser, hopper_controller: str = "none") -> None:
    """``--model`` and the options of its builder; ``hopper_controller`` is this command's
    default law of the hopper (other models default to their own)."""
    from ..hopper.controllers import CONTROLLERS, PSI_CHOICES
    from ..hopper.model import KINEMATICS
    from ..models.registry import DEFAULT_MODEL, REGISTRY

    parser.add_argument("--model", default=DEFAULT_MODEL, metavar="NAME|MODULE:FN|FILE.py:FN",
                        help=f"the model: one of the zoo ({', '.join(REGISTRY)}), "
                             "package.module:build or path/to/file.py:build (default: hopper)")
    parser.add_argument("--controller", default=None, metavar="NAME",
                        help=f"control law of the model (hopper: {', '.join(sorted(CONTROLLERS))};"
                             f" default: {hopper_controller})")
    parser.add_argument("--psi", choices=PSI_CHOICES, default=None,
                        help="hopper, paper's laws: psi = sign or saturation (default: sign)")
    parser.add_argument("--kinematics", choices=KINEMATICS, default=None,
                        help="hopper: leg heights small-angle (paper) or exact (default: small)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="override a model parameter (repeatable, each name once); "
                             "see `symhop params`")
    parser.set_defaults(hopper_controller=hopper_controller)


def is_hopper(ref: str) -> bool:
    """Whether the ``--model`` reference ``ref`` names the hopper."""
    from ..models.registry import DEFAULT_MODEL, REGISTRY

    return REGISTRY.get(ref, ref) == REGISTRY[DEFAULT_MODEL]


def model_from_args(args: argparse.Namespace) -> ModelSpec:
    """The spec the options describe (errors are one-line ``ValueError``s)."""
    from ..models.registry import DEFAULT_MODEL, load_model

    ref = getattr(args, "model", DEFAULT_MODEL)
    options: dict[str, str] = {}
    controller = args.controller
    if controller is None and is_hopper(ref):
        controller = getattr(args, "hopper_controller", "none")
    if controller is not None:
        options["controller"] = controller
    for name in ("kinematics", "psi"):
        value = getattr(args, name, None)
        if value is not None:
            options[name] = value
    spec = load_model(ref, options, param_overrides(args))
    from .. import interrupt

    interrupt.check()  # a Ctrl-C that the model's CasADi code swallowed ends here
    return spec


def param_overrides(args: argparse.Namespace, option: str = "param") -> dict[str, float]:
    """The ``--param NAME=VALUE`` (or ``--init``...) assignments; a name given twice is an
    error.

    Silently keeping the last of two values would run a model the user did not ask
    for, so ``--param M=3 --param M=4`` is refused (exit 2) instead.
    """
    from ..hopper.params import ParameterError, parse_assignment

    out: dict[str, float] = {}
    for text in getattr(args, option):
        name, value = parse_assignment(text)
        if name in out:
            raise ParameterError(f"--{option} {name} given twice ({name}={out[name]:g} and "
                                 f"{name}={value:g}); give each name once")
        out[name] = value
    return out


def hopper_spec_from_args(args: argparse.Namespace, what: str) -> HopperSpec:
    """The hopper spec, or a one-line error saying that ``what`` is hopper-only."""
    from ..models.hopper import HopperSpec

    spec = model_from_args(args)
    if not isinstance(spec, HopperSpec):
        raise ValueError(f"{what} is defined for the hopper only, not --model {args.model}")
    return spec


def hopper_from_args(args: argparse.Namespace) -> Hopper:
    return hopper_spec_from_args(args, f"symhop {getattr(args, 'command', '')}".strip()
                                 ).the_hopper
def params_record(system: object) -> dict[str, float]:
    """Every parameter value of a model (defaults included), for a JSON output.

    ``system`` is a :class:`~symhop.hybrid.HybridSystem`, or anything with one as
    ``.system`` (a :class:`Hopper`, a model spec)."""
    system = getattr(system, "system", system)
    return {name: float(v) for name, v in zip(system.param_names,  # type: ignore[attr-defined]
                                               system.params)}  # type: ignore[attr-defined]


def check_suffix(option: str, path: str | None, allowed: Sequence[str]) -> None:
    """Refuse an output file name whose extension the command cannot write."""
    if path is not None and not path.lower().endswith(tuple(allowed)):
        raise UsageError(f"{option} must end in {' or '.join(allowed)}, got {path!r}")


def step_and_end(step: float | None, t_end: float,
                 default: float | None = None) -> float | None:
    """The fixed step for ``--step`` and ``--t-end`` (``default``: the model's step;
    ``None``: the engine's adaptive steps).

    Without ``--step`` a fixed-step model shorter than its step takes one step of
    ``t_end`` (so ``--t-end 1e-9`` is not blamed on an option the user never gave);
    an explicit ``--step`` outside :func:`symhop.validate.step_range` (longer than
    ``--t-end``, or so short that the run would spend its step budget first) is an
    error.
    """
    from ..engine import DEFAULT
    from ..validate import step_range

    if step is None:
        return None if default is None else min(default, t_end)
    low, high = step_range(t_end, DEFAULT.max_steps)
    if not low <= step <= high:
        raise UsageError(f"--step must be in [{low:.3g}, {high:g}] s for --t-end {t_end:g} "
                         f"(at most {DEFAULT.max_steps:,} steps), got {step:g}")
    return step


def within(low: float, high: float) -> Callable[[str], float]:
    """An argparse ``type``: a number in ``[low, high]`` (the message names the range)."""
    def parse(text: str) -> float:
        value = finite(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low:g}, {high:g}], got {text}")
        return value

    parse.__name__ = f"number in [{low:g}, {high:g}]"
    return parse


def rtol(text: str) -> float:
    """``--rtol``: within :data:`symhop.validate.RTOL_RANGE`."""
    from ..validate import RTOL_RANGE

    return within(*RTOL_RANGE)(text)


def atol(text: str) -> float:
    """``--atol``: within :data:`symhop.validate.ATOL_RANGE` (above it no step's error
    is controlled at all)."""
    from ..validate import ATOL_RANGE

    return within(*ATOL_RANGE)(text)


def check_outputs(files: dict[str, str | None] | None = None,
                  folders: dict[str, str | None] | None = None) -> None:
    """Refuse, before any work, an output that cannot be written (:func:`symhop.io.
    check_output`): ``files`` and ``folders`` map each option to its path (``None``:
    not given).  Two options naming one file are refused too."""
    from pathlib import Path

    from ..io import check_output, check_output_folder

    seen: dict[Path, str] = {}
    for table, check in ((files or {}, check_output), (folders or {}, check_output_folder)):
        for option, path in table.items():
            if path is None:
                continue
            check(path, option)
            key = Path(path).resolve()
            if key in seen:
                raise UsageError(f"{seen[key]} and {option} name the same path {path!r}")
            seen[key] = option


def listing(values: Sequence[float], fmt: str, head: int = 3, tail: int = 5) -> str:
    """``values`` for one line of a summary: all of them when few, else the count, the
    first ``head`` and the last ``tail`` (the whole list is in ``--json``)."""
    if not values:
        return "none"
    if len(values) <= head + tail + 2:
        return ", ".join(format(v, fmt) for v in values)
    first = ", ".join(format(v, fmt) for v in values[:head])
    last = ", ".join(format(v, fmt) for v in values[-tail:])
    return f"{len(values):,} values: {first}, ..., {last} (every one in --json)"


def positive_fraction(text: str) -> Fraction:
    """An exact rational ``P/Q`` (or decimal) that is ``> 0`` (e.g. a sublevel ``V <= c``:
    ``c <= 0`` bounds a point or nothing, which proves nothing)."""
    try:
        value = Fraction(text)
    except (ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(
            f"expected an exact rational P/Q or a decimal, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def positive(text: str) -> float:
    value = finite(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def at_least(minimum: int) -> Callable[[str], int]:
    """An argparse ``type``: a whole number ``>= minimum`` (a count, a number of jobs)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {text}")
        return value

    parse.__name__ = f"integer >= {minimum}"  # argparse names the type in some errors
    return parse
