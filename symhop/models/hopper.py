"""The four-spring hopper as a model spec (the default model of every command).

:class:`HopperSpec` is a :class:`~symhop.models.spec.ModelSpec` that also carries the
:class:`~symhop.hopper.system.Hopper` (its symbolic model and law), which the
hopper-only analyses (the paper's identities and Lyapunov claims, the vertical
subsystem, the tilt basin) need.  Its return map is the apex: ``zdot`` falling through
0 in the flight modes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np

from ..engine.observers import Observer
from ..hopper import HopperParams, build_hopper, make_controller
from ..hopper.controllers import CONTROLLERS, TAKES_PSI
from ..hopper.params import SPECS, ParameterError
from ..hopper.system import Hopper
from .contacts import ContactRegionParts
from .hopper_region import physics, physics_of, touchdown_height
from .spec import ModelError, ModelSpec, Parameter, ReturnSection, StartFamily, Subsystem

PARAMETERS: tuple[Parameter, ...] = tuple(
    Parameter(name, s.default, s.unit, s.low, s.high, s.note, low_open=s.low_open)
    for name, s in SPECS.items())


@dataclass(frozen=True)
class HopperStart:
    """The hopper's initial state: a drop from ``height`` [m] with pitch ``theta0``,
    roll ``phi0`` [rad] and vertical speed ``zdot0`` [m/s], angular rates zero."""

    keys: tuple[str, ...] = ("height", "theta0", "phi0", "zdot0")
    defaults: tuple[float, ...] = (3.5, 0.0, 0.0, 0.0)

    def __call__(self, values: Mapping[str, float]) -> np.ndarray:
        v = dict(zip(self.keys, self.defaults))
        for k, val in values.items():
            if k not in self.keys:
                raise ModelError(f"initial state of the hopper: unknown name {k!r}; "
                                 f"accepted: {', '.join(self.keys)}")
            v[k] = float(val)
        return np.array([v["height"], v["theta0"], v["phi0"], v["zdot0"], 0.0, 0.0])


def level_drops(r: float, values: Mapping[str, float]) -> tuple[tuple[float, ...], ...]:
    """The states of the level drops from rest (:class:`HopperStart` with ``values``,
    e.g. the height) with ``|theta0|, |phi0| <= r``: the corners of the box
    ``{height} x [-r, r]^2 x {0}^3``, every state an apex (``zdot = 0``)."""
    start = HopperStart()
    return tuple(tuple(float(v) for v in start({**values, "theta0": s, "phi0": s}))
                 for s in (-r, r))


@dataclass(frozen=True)
class HopperSpec(ModelSpec):
    """A hopper model spec; ``hopper`` is the hopper it describes."""

    hopper: Hopper | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.hopper is None or self.hopper.system is not self.system:
            raise ModelError("HopperSpec: hopper must be the Hopper whose system is `system`")

    @property
    def the_hopper(self) -> Hopper:
        assert self.hopper is not None  # checked at construction
        return self.hopper

    def observers(self) -> tuple[Observer, ...]:
        """The apex (the section) and the limits of the kinematics' validity
        (:func:`symhop.hopper.validity.validity_observers`), located like events."""
        from ..hopper.validity import validity_observers

        return (self.section_observer(), *validity_observers(self.the_hopper))

    def contact_region(self) -> ContactRegionParts:
        """The legs as unilateral contacts for the region proof: the library model's
        contact physics of this kinematics, the flight section 1 cm above touchdown,
        the level drops, the enclosure's settings; :class:`ModelError` when the hopper's
        model is not the library's :class:`~symhop.hopper.model.HopperModel` (its
        contact physics is the proof's)."""
        try:
            physics_of(self.the_hopper)
        except TypeError as exc:
            raise ModelError(str(exc)) from None
        return ContactRegionParts(physics, self.the_hopper.model.kinematics,
                                  flight_section=touchdown_height, drops=level_drops,
                                  order=14, h0=0.02, tol=1e-15, window_step=1e-5,
                                  touchdown_section=0.01)

    def with_params(self, overrides: Mapping[str, float]) -> "HopperSpec":
        """A copy with ``overrides`` applied, checked by :class:`HopperParams` (ranges and
        the relations between parameters)."""
        if not overrides:
            return self
        h = self.the_hopper
        try:
            params = h.params.with_overrides(dict(overrides))
        except ParameterError as exc:
            raise ModelError(str(exc)) from None
        system = replace(h.system, params=params.vector())
        return replace(self, system=system, hopper=replace(h, params=params, system=system),
                       source=self.source_with(overrides))


def build(controller: str = "none", kinematics: str = "small", psi: str = "sign") -> HopperSpec:
    """The hopper with the law ``controller`` (:data:`~symhop.hopper.controllers.CONTROLLERS`),
    ``kinematics`` ``small`` or ``exact`` and, for the paper's law, ``psi`` ``sign`` or
    ``sat``."""
    if psi != "sign" and controller not in TAKES_PSI:
        raise ModelError(f"psi={psi!r} applies to the controllers {', '.join(sorted(TAKES_PSI))}"
                         f" only, not {controller!r}")
    hopper = build_hopper(HopperParams(), make_controller(controller, psi), kinematics)
    start = HopperStart()
    flight = tuple(m.name for m in hopper.system.modes if not m.contact)
    level = tuple(m.name for m in hopper.system.modes if len(m.contact) in (0, 4))
    options = (("kinematics", kinematics), ("psi", psi))
    return HopperSpec(
        "hopper", hopper.system, PARAMETERS, start,
        ReturnSection("zdot", guess=tuple(start({})), modes=flight, eliminate="zdot",
                      t_max=30.0, name="apex"),
        subsystems=(Subsystem("vertical", ("z", "zdot"), level,
                              "vertical subsystem (theta=phi=rates=0, 1-D)"),),
        starts=(StartFamily("tilt", ("theta0", "phi0"), 1.0, lost=("z", 0.5),
                            description="drops from rest with pitch theta0 and roll phi0"),),
        controllers=tuple(CONTROLLERS), controller=controller, options=options,
        polynomial=kinematics == "small" and psi == "sign", t_end=5.0,
        description="the four-spring hopper of Rajaoarisoa & M'Sirdi (ICINCO 2007)",
        references=("L. Rajaoarisoa, N. K. M'Sirdi, ICINCO 2007",), hopper=hopper)
