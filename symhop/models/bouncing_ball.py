"""A ball bouncing on the ground: the simplest hybrid system with a reset.

State ``(h, v)`` (height [m], velocity [m/s]); in the air ``hdot = v``, ``vdot = -g``; at
``h = 0`` going down the velocity is reversed and scaled, ``v+ = -e v``.  Closed forms:
the apex height ratio of consecutive bounces is ``e^2`` (the apex return map is
``P(h) = e^2 h``, derivative ``e^2``), and the energy ``E = v^2/2 + g h`` [J/kg] is
conserved in flight and multiplied by ``e^2`` at each impact.  Everything is polynomial,
so ``symhop certify`` can prove ``dE/dt = 0`` and ``E(reset) <= E`` exactly.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..hybrid import Guard, HybridSystem, Mode
from .spec import ModelSpec, Parameter, ReturnSection, StateDefaults

PARAMETERS = (
    Parameter("e", 0.8, "1", 0.0, 1.0, "coefficient of restitution"),
    Parameter("g", 9.81, "m/s^2", 0.0, 1000.0, "gravity", low_open=True),
)


def system(restitution: float = 0.8, gravity: float = 9.81) -> HybridSystem:
    """The bouncing ball as a hybrid system (parameters ``e``, ``g``)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 2)
    h, v, e, g = x[0], x[1], p[0], p[1]
    fall = ca.Function("ball_f", [x, u, p], [ca.vertcat(v, -g)], ["x", "u", "p"], ["xdot"])
    above = ca.Function("ball_above", [x, p], [h])
    impact = ca.Function("ball_impact", [x, p], [h + 0.0 * v])
    bounce = ca.Function("ball_bounce", [x, p], [ca.vertcat(0.0 * h, -e * v)])
    energy = ca.Function("ball_E", [x, p], [0.5 * v**2 + g * h], ["x", "p"], ["E"])
    return HybridSystem(
        "bouncing_ball", ("h", "v"), (), ("e", "g"),
        modes=(Mode("air", fall, (above,), energy=energy),),
        guards=(Guard("impact", "air", "air", impact, "impact", bounce),),
        params=np.array([restitution, gravity]),
    )


def build(controller: str = "none") -> ModelSpec:
    """The bouncing ball dropped from 1 m; its section is the apex (``v`` falling
    through 0).  With ``e < 1`` the apexes shrink geometrically to 0 (no cycle: the only
    fixed point of the apex map is ``h = 0``); ``e = 1`` gives a continuum of cycles."""
    return ModelSpec(
        "bouncing_ball", system(PARAMETERS[0].default, PARAMETERS[1].default), PARAMETERS,
        StateDefaults(("h", "v"), (1.0, 0.0)),
        ReturnSection("v", guess=(1.0, 0.0), direction="falling", eliminate="v"),
        controller=controller, polynomial=True, t_end=3.0,
        description="a ball bouncing with restitution e",
        references=("closed form: apex ratio e^2",))
