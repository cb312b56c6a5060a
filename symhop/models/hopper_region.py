"""The hopper's legs as unilateral contacts, as data for the region proof.

:func:`physics` gives the library :class:`~symhop.hopper.model.HopperModel`'s contact
physics for one kinematics: the legs, each contact set's flow, and the jump of the
closed-loop flow when one leg touches down or lifts off (the leg that changes contact
contributes its spring force, every other leg in contact the change of its command).
:func:`touchdown_height` is the flight section just above the ground that the proof
first crosses; the hopper's spec puts them into its
:class:`~symhop.models.contacts.ContactRegionParts` (:mod:`symhop.models.hopper`).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import casadi as ca

from ..hopper.model import LEGS, HopperModel
from .contacts import ContactPhysics

#: what the digest of a hopper's extracted loop starts with
LOOP_TAG = "symhop.region.hopper-loop/1"


def _jump(model: HopperModel, before: frozenset, after: frozenset, la: ca.SX,
          lb: ca.SX) -> ca.SX:
    """``f_after - f_before`` of the closed loop (laws ``lb`` before, ``la`` after) as
    one expression: the leg that changes contact contributes its force, every other leg
    in contact only the change of its command."""
    m, k = model, model.par("k")
    q = m.x[0:3]
    mass, inertia = m.par("M"), m.par("I")
    acc = ca.SX.zeros(3)
    for leg in (leg for leg in LEGS if leg in after or leg in before):
        i = LEGS.index(leg)
        if leg in after and leg in before:
            force = k * (la[i] - lb[i])
        elif leg in after:
            force = k * m.compression(leg, la)
        else:
            force = -k * m.compression(leg, lb)
        grad = ca.jacobian(m.leg_height(leg), q).T
        acc = acc + force * ca.vertcat(grad[0] / mass, grad[1] / inertia,
                                       grad[2] / inertia)
    return ca.densify(ca.vertcat(ca.SX.zeros(3), acc))


@lru_cache(maxsize=4)
def physics(kinematics: str = "small") -> ContactPhysics:
    """The contact physics of the library hopper model with ``kinematics``."""
    model = HopperModel(kinematics)

    def jump(before: frozenset, after: frozenset, la: Any, lb: Any) -> Any:
        return _jump(model, before, after, la, lb)

    return ContactPhysics("hopper", LOOP_TAG, LEGS, model.x, model.u, model.p, model.flow,
                          jump, variant=kinematics, model=model)


def touchdown_height(phys: ContactPhysics, offset: float) -> Any:
    """``z - z0 - offset``: its zero is the flight section ``offset`` [m] above the
    height at which a level body's legs touch down (crossed falling)."""
    model = phys.model
    return model.s("z") - model.par("z0") - offset


def physics_of(hopper: Any) -> ContactPhysics:
    """The contact physics of ``hopper``'s model (:class:`~symhop.hopper.system.Hopper`),
    whose symbols its system's functions are in; ``TypeError`` when the model is not the
    library's :class:`~symhop.hopper.model.HopperModel` (its physics is the proof's)."""
    model = hopper.model
    if type(model) is not HopperModel:
        raise TypeError(f"the hopper's model must be the library's HopperModel (its contact "
                        f"physics is the proof's), not {type(model).__name__}")
    return ContactPhysics("hopper", LOOP_TAG, LEGS, model.x, model.u, model.p, model.flow,
                          lambda b, a, la, lb: _jump(model, b, a, la, lb),
                          variant=model.kinematics, model=model)


__all__ = ["LOOP_TAG", "physics", "physics_of", "touchdown_height"]
