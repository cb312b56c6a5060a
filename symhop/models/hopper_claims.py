"""The paper's Lyapunov claims on the hopper, as data for the exact checks.

For every mode (contact set x branch of ``psi = sign(V - V_LC*)``) of a hopper built by
:func:`symhop.hopper.build_hopper`, about ``V1`` (eq 13) and ``V2`` (eq 26), or the
functions a law names for itself (``lyapunov_functions(model, contact)`` and its
``sublevel_function``, as ``symhop-poly`` does: ``E``, ``V1``, ``V2H``):

* ``positivity`` globally, ``decrease`` on the mode's domain and constraints (the
  paper's eqs 22/25 and 33/34 claim ``<= 0``), non-increase across every guard;
* the mode is left in finite time from ``D_m cap B``, with ``B`` the box of
  :data:`EXIT_SCALE` around the rest height ``z0``;
* the actuator strokes and leg compressions (:data:`BOUND_PREFIXES`) on ``D_m cap {V2
  <= level}``, the default level ``(g/2)^2/2``, ``V2`` of a rest half a metre below the
  desired apex.

``psi = sat`` and the exact kinematics are not polynomial: the claims say so
(:attr:`LyapunovClaims.not_polynomial`, :attr:`LyapunovClaims.hint`).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any, Mapping

from ..hopper import HopperParams, build_hopper, make_controller
from ..hopper.params import PARAM_NAMES
from ..hopper.system import Hopper
from .claims import ExitSet, LyapunovClaims
from .spec import ModelError

#: Where counterexamples are searched: z, theta, phi [m, rad], rates [m/s, rad/s].
BOX: tuple[tuple[float, float], ...] = ((0.0, 4.0), (-0.5, 0.5), (-0.5, 0.5), (-10.0, 10.0),
                                        (-3.0, 3.0), (-3.0, 3.0))
#: The half-widths of ``B`` (z, theta, phi [m, rad], rates [m/s, rad/s]), and the rate
#: at which the exit function must fall there [1/s].
EXIT_SCALE = (Fraction(1, 2),) * 3 + (Fraction(10), Fraction(3), Fraction(3))
EXIT_EPS = Fraction(1, 100)
#: The bounds checked on the sublevel set: actuator stroke and leg compression (the
#: body-above-ground constraint is implied in contact modes by the compression one).
BOUND_PREFIXES: tuple[str, ...] = ("stroke_", "compression_")


def _decimal(value: float) -> Fraction:
    """A parameter as the decimal it was written as: for the claim's own sets (the ball,
    the level), not for the model (whose doubles the extraction reads exactly)."""
    return Fraction(repr(float(value)))


def default_level(params: HopperParams) -> Fraction:
    """``V2`` of a rest state half a metre below the desired apex, ``(g/2)^2/2`` [J^2/kg^2]."""
    return (_decimal(params.g) / 2) ** 2 / 2


def hopper_claims(hopper: Hopper) -> LyapunovClaims:
    """The claims of the module docstring about ``hopper``."""
    import casadi as ca

    system, model, law = hopper.system, hopper.model, hopper.controller
    own = getattr(law, "lyapunov_functions", None)
    per: dict[str, list[tuple[str, Any]]] = {}
    if own is None:  # the paper's V1, V2: one function for every mode
        for name in ("V1", "V2"):
            f = ca.Function(name, [model.x, model.p], [getattr(model, name)()])
            per[name] = [(m.name, f) for m in system.modes]
        sublevel = "V2"
    else:
        for k, m in enumerate(system.modes):  # a CasADi name is letters, digits, "_"
            for name, expr in own(model, m.contact).items():
                per.setdefault(name, []).append(
                    (m.name, ca.Function(f"{name}_mode{k}", [model.x, model.p], [expr])))
        sublevel = str(getattr(law, "sublevel_function", "V2"))
    params = hopper.params
    origin = (("model", "hopper"), ("controller", law.name),
              ("psi", str(getattr(law, "psi", "-"))), ("kinematics", model.kinematics),
              ("params", {n: repr(float(getattr(params, n))) for n in PARAM_NAMES}))
    center = (_decimal(params.z0),) + (Fraction(0),) * 5
    not_polynomial = ("" if model.kinematics == "small" else
                      "kinematics must be 'small' for certification: the exact kinematics "
                      "has sin/cos, not polynomial")
    return LyapunovClaims(
        system, tuple((name, tuple(fs)) for name, fs in per.items()), origin,
        positivity_on_domain=False, decrease_valid=True,
        exit_set=ExitSet(center, EXIT_SCALE, EXIT_EPS), sublevel=sublevel,
        level=default_level(params), bound_prefixes=BOUND_PREFIXES, box=BOX,
        not_polynomial=not_polynomial,
        hint="(a saturation, psi='sat', or a smooth switch such as tanh is not polynomial; "
             "the paper law with psi='sign' is, branch by branch)")


def hopper_from_origin(origin: Mapping[str, Any]) -> LyapunovClaims:
    """The claims about the hopper a certificate's ``origin`` names (controller, psi,
    kinematics, every parameter), built again."""
    names = set(origin["params"])
    if names != set(PARAM_NAMES):
        missing, extra = sorted(set(PARAM_NAMES) - names), sorted(names - set(PARAM_NAMES))
        raise ModelError(f"params must list every hopper parameter exactly (missing "
                         f"{missing}, unknown {extra})")
    params = HopperParams(**{k: float(v) for k, v in origin["params"].items()})
    hopper = build_hopper(params, make_controller(origin["controller"], origin["psi"]),
                          origin["kinematics"])
    if str(getattr(hopper.controller, "psi", "-")) != origin["psi"]:
        raise ModelError(f"psi {origin['psi']!r} is not the controller's")
    return hopper_claims(hopper)


__all__ = ["BOUND_PREFIXES", "BOX", "EXIT_EPS", "EXIT_SCALE", "default_level",
           "hopper_claims", "hopper_from_origin"]
