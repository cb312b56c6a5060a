"""The four-spring hopping robot of Rajaoarisoa & M'Sirdi (ICINCO 2007)."""

from .controllers import Controller, NoController, PaperController, make_controller
from .model import LEGS, PAPER_LABELS, SIGNS, HopperModel, all_contacts, contact_name
from .params import PARAM_NAMES, SPECS, HopperParams, ParameterError
from .system import Hopper, build_hopper

__all__ = [
    "LEGS", "PAPER_LABELS", "PARAM_NAMES", "SIGNS", "SPECS", "Controller", "Hopper",
    "HopperModel", "HopperParams", "NoController", "PaperController", "ParameterError",
    "all_contacts", "build_hopper", "contact_name", "make_controller",
]
