"""Parameters of the four-spring hopper, with units, accepted ranges and reasons.

The paper gives ``M``, ``k``, ``g`` and the desired apex ``z_m``; every other number is
a default chosen here and justified in its ``note``.  All are parameters: the CasADi
functions take them as the vector ``p`` in the order of :data:`PARAM_NAMES`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Mapping

import numpy as np


class ParameterError(ValueError):
    """A parameter outside its accepted range; the message names it and the range."""


@dataclass(frozen=True)
class Spec:
    default: float
    unit: str
    low: float
    high: float
    note: str
    low_open: bool = True


SPECS: dict[str, Spec] = {
    "M": Spec(2.6, "kg", 0.0, math.inf, "body mass (paper, robot SAP)"),
    "k": Spec(1100.0, "N/m", 0.0, math.inf, "leg stiffness (paper)"),
    "g": Spec(9.81, "m/s^2", 0.0, math.inf, "gravity (paper)"),
    "I": Spec(0.02, "kg m^2", 0.0, math.inf,
              "pitch = roll inertia (paper uses one I; not given): a 0.3 m x 0.2 m plate "
              "of 2.6 kg has 0.0195 and 0.0087, rounded up to 0.02"),
    "l": Spec(0.15, "m", 0.0, math.inf, "pitch lever arm, half the 0.3 m body length (not given)"),
    "d": Spec(0.10, "m", 0.0, math.inf, "roll lever arm, half the 0.2 m body width (not given)"),
    "z0": Spec(0.5, "m", 0.0, math.inf,
               "leg rest length (not given): a 3.5 m apex compresses four 1100 N/m legs "
               "by about 0.19 m, and a 1 rad tilt moves the feet by +-0.13 m"),
    "z_m": Spec(3.5, "m", 0.0, math.inf, "desired apex height (paper)"),
    "Gamma11": Spec(0.01, "m s/rad", 0.0, math.inf,
                    "pitch-rate gain of eq 21 (not given): (k/M) Gamma ~ 4 1/s damping"),
    "Gamma12": Spec(0.01, "m s/rad", 0.0, math.inf, "roll-rate gain of eq 21 (not given)"),
    "Gamma2": Spec(0.01, "s", 0.0, math.inf,
                   "hopping-energy gain of eq 32 (not given): (k/M) Gamma2 ~ 4 1/s"),
    "psi_width": Spec(1.0, "J/kg", 0.0, math.inf,
                      "saturation width of psi(V - V_LC*) (not given): about 0.1 m of apex"),
    "psi_width_T": Spec(1e-3, "J/kg", 0.0, math.inf,
                        "saturation width of psi(V_T) (not given): V_T = I/(2M) rate^2, "
                        "so 1e-3 J/kg is a rate of about 0.5 rad/s"),
    "u_max": Spec(0.1, "m", 0.0, math.inf, "actuator stroke: abs(u_i) <= u_max (not given)"),
    "c_max": Spec(0.4, "m", 0.0, math.inf,
                  "largest leg compression before the spring bottoms out (80% of z0)"),
    "Kp_theta": Spec(4.0, "m/rad", 0.0, math.inf,
                     "pitch-angle gain of the symhop law (the paper has no angle term); with "
                     "Kd_theta the stance pitch dynamics on four legs has ~330 rad/s, zeta ~1 "
                     "(docs/controller.md)", low_open=False),
    "Kd_theta": Spec(0.02, "m s/rad", 0.0, math.inf,
                     "pitch-rate gain of the symhop law (see Kp_theta)", low_open=False),
    "Kp_phi": Spec(4.0, "m/rad", 0.0, math.inf,
                   "roll-angle gain of the symhop law; with Kd_phi ~260 rad/s, zeta ~0.8 on "
                   "four legs (shorter lever d)", low_open=False),
    "Kd_phi": Spec(0.02, "m s/rad", 0.0, math.inf, "roll-rate gain of the symhop law",
                   low_open=False),
    "K_E": Spec(0.005, "s", 0.0, math.inf,
                "hopping-energy gain of the symhop law, -K_E tanh(e/psi_width) zdot: at most "
                "0.04 m of stroke at the 7.7 m/s touchdown speed of a 3.5 m hop",
                low_open=False),
    "a_sat": Spec(0.3, "m", 0.0, math.inf,
                  "saturation of the angle terms of the symhop law: the attitude approaches "
                  "zero at up to a_sat/Kd = 15 rad/s, so the rate term can always brake"),
    "u_eps": Spec(1e-6, "m", 0.0, math.inf,
                  "contact hysteresis of the symhop law: a leg in contact keeps its actuator "
                  "extended by at least about u_eps, so touchdown and lift-off surfaces are "
                  "u_eps apart (a 1e-3 N force step at touchdown)", low_open=False),
}

PARAM_NAMES: tuple[str, ...] = tuple(SPECS)


@dataclass(frozen=True)
class HopperParams:
    """Physical and control parameters of the hopper (SI units; see :data:`SPECS`)."""

    M: float = SPECS["M"].default
    k: float = SPECS["k"].default
    g: float = SPECS["g"].default
    I: float = SPECS["I"].default  # noqa: E741 - the paper's name
    l: float = SPECS["l"].default  # noqa: E741 - the paper's name
    d: float = SPECS["d"].default
    z0: float = SPECS["z0"].default
    z_m: float = SPECS["z_m"].default
    Gamma11: float = SPECS["Gamma11"].default
    Gamma12: float = SPECS["Gamma12"].default
    Gamma2: float = SPECS["Gamma2"].default
    psi_width: float = SPECS["psi_width"].default
    psi_width_T: float = SPECS["psi_width_T"].default
    u_max: float = SPECS["u_max"].default
    c_max: float = SPECS["c_max"].default
    Kp_theta: float = SPECS["Kp_theta"].default
    Kd_theta: float = SPECS["Kd_theta"].default
    Kp_phi: float = SPECS["Kp_phi"].default
    Kd_phi: float = SPECS["Kd_phi"].default
    K_E: float = SPECS["K_E"].default
    a_sat: float = SPECS["a_sat"].default
    u_eps: float = SPECS["u_eps"].default

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            spec = SPECS[f.name]
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"parameter {f.name!r} must be a number, got {value!r}")
            ok = math.isfinite(value) and (value > spec.low if spec.low_open else value >= spec.low)
            ok = ok and value <= spec.high
            if not ok:
                bracket = "(" if spec.low_open else "["
                raise ParameterError(
                    f"parameter {f.name!r} = {value!r} is outside its accepted range "
                    f"{bracket}{spec.low:g}, {spec.high:g}) [{spec.unit}]"
                )
        if self.u_eps >= self.u_max:
            raise ParameterError(
                f"parameter 'u_eps' = {self.u_eps} must be below the stroke u_max = {self.u_max} m"
            )
        if self.c_max >= self.z0:
            raise ParameterError(
                f"parameter 'c_max' = {self.c_max} must be below the rest length z0 = {self.z0} m"
            )

    def with_overrides(self, overrides: Mapping[str, float]) -> "HopperParams":
        """A copy with ``overrides`` applied; unknown names raise :class:`ParameterError`."""
        unknown = sorted(set(overrides) - set(PARAM_NAMES))
        if unknown:
            raise ParameterError(
                f"unknown parameter {unknown[0]!r}; known: {', '.join(PARAM_NAMES)}"
            )
        return replace(self, **{k: float(v) for k, v in overrides.items()})

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, n) for n in PARAM_NAMES], dtype=float)

    @property
    def v_lc_star(self) -> float:
        """The reference hopping energy ``V_LC* = g z_m`` [J/kg]."""
        return self.g * self.z_m


def parse_assignment(text: str) -> tuple[str, float]:
    """Parse ``NAME=VALUE`` (the CLI's ``--param``)."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise ParameterError(f"--param expects NAME=VALUE, got {text!r}")
    try:
        number = float(value)
    except ValueError:
        raise ParameterError(f"--param {name}: {value!r} is not a number") from None
    return name.strip(), number
