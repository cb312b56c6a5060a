"""Options shared by the hopper sub-commands."""

from __future__ import annotations

import argparse

from ..hopper import build_hopper, make_controller
from ..hopper.controllers import CONTROLLERS, PSI_CHOICES
from ..hopper.model import KINEMATICS
from ..hopper.params import HopperParams, parse_assignment
from ..hopper.system import Hopper


def add_model_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", choices=sorted(CONTROLLERS), default="none",
                        help="control law (default: none)")
    parser.add_argument("--psi", choices=PSI_CHOICES, default="sign",
                        help="psi of the paper's laws: sign or saturation (default: sign)")
    parser.add_argument("--kinematics", choices=KINEMATICS, default="small",
                        help="leg heights: small-angle (paper) or exact (default: small)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="override a model parameter (repeatable); see `symhop params`")


def hopper_from_args(args: argparse.Namespace) -> Hopper:
    overrides = dict(parse_assignment(text) for text in args.param)
    params = HopperParams().with_overrides(overrides)
    return build_hopper(params, make_controller(args.controller, args.psi), args.kinematics)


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
