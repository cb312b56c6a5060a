"""Which claims a model offers the exact checks, and the model a certificate names.

:func:`lyapunov_claims` is the one entry point of the checks into a model
(:class:`~.claims.LyapunovClaims`): the hopper supplies its own (:mod:`.hopper_claims`),
any other polynomial model its mode energies (:func:`~.claims.energy_claims`).
:func:`claims_from_origin` builds them again from a certificate's ``origin``.
"""

from __future__ import annotations

from typing import Any, Mapping

from ..hopper.system import Hopper
from .claims import LyapunovClaims, energy_claims
from .hopper_claims import hopper_claims, hopper_from_origin
from .registry import load_model
from .spec import ModelError, ModelSpec


def lyapunov_claims(model: object) -> LyapunovClaims:
    """The claims about ``model``: a :class:`ModelSpec` (the hopper's spec supplies its
    own), or a :class:`symhop.hopper.system.Hopper`."""
    if isinstance(model, Hopper):
        return hopper_claims(model)
    hopper = getattr(model, "hopper", None)
    if isinstance(hopper, Hopper):
        return hopper_claims(hopper)
    if isinstance(model, ModelSpec):
        return energy_claims(model)
    raise ModelError(f"expected a model spec or a hopper, got {type(model).__name__}")


def claims_from_origin(origin: Mapping[str, Any]) -> LyapunovClaims:
    """The claims about the model a certificate's ``origin`` names, built again: through
    the model loader when it names a ``target`` (a zoo model or a user's file: the caller
    decides whether that code may run), else by the model's own rebuild (the hopper)."""
    if "target" in origin:
        spec = load_model(origin["target"], dict(origin["options"]),
                          {k: float(v) for k, v in origin["params"].items()})
        if spec.name != origin["model"]:
            raise ModelError(f"target {origin['target']!r} builds model {spec.name!r}, not "
                             f"{origin['model']!r}")
        return lyapunov_claims(spec)
    if origin.get("model") == "hopper":
        return hopper_from_origin(origin)
    raise ModelError(f"unknown model {origin.get('model')!r} (known: hopper, or an origin "
                     "with a model loader target)")


__all__ = ["claims_from_origin", "lyapunov_claims"]
