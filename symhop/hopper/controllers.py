"""The registry of the hopper's control laws: name -> law class.

Each law is one small module (:mod:`~symhop.hopper.law_none`,
:mod:`~symhop.hopper.law_paper`, :mod:`~symhop.hopper.ours`,
:mod:`~symhop.hopper.law_poly`, :mod:`~symhop.hopper.law_sat`) implementing the
:class:`~symhop.hopper.law.Controller` protocol; adding a law is adding a file and one
line to :data:`CONTROLLERS`.  The laws import only :mod:`symhop.hopper.law`, never this
registry, so there is no import cycle.
"""

from __future__ import annotations

from typing import Callable

from .law import Controller, Switch
from .law_none import NoController
from .law_paper import PSI_CHOICES, PaperController, saturation
from .law_poly import PolySymhopController
from .law_sat import SatSymhopController, angle_saturated
from .ours import SymhopController

__all__ = ["CONTROLLERS", "PSI_CHOICES", "Controller", "NoController", "PaperController",
           "PolySymhopController", "SatSymhopController", "Switch", "SymhopController",
           "make_controller", "saturation"]

#: name -> factory of the law (``psi`` is passed to the laws that take it).
CONTROLLERS: dict[str, Callable[..., Controller]] = {
    "none": NoController,
    "paper": PaperController,
    "symhop": SymhopController,
    "symhop-poly": PolySymhopController,
    "symhop-sat": SatSymhopController,
    "symhop-sat-angle": angle_saturated,
}
#: The laws that take the ``psi`` option.
TAKES_PSI: frozenset[str] = frozenset({"paper"})


def make_controller(name: str, psi: str = "sign") -> Controller:
    """The controller called ``name`` (see :data:`CONTROLLERS`; ``psi`` for ``paper``)."""
    if name not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    if name in TAKES_PSI:
        return CONTROLLERS[name](psi=psi)
    return CONTROLLERS[name]()
