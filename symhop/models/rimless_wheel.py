"""The rimless wheel rolling down a slope (McGeer 1990; Coleman, Chatterjee, Ruina 1997).

A hub of mass ``m`` on massless spokes of length ``l``, ``2 alpha`` apart, on a slope of
angle ``gamma``.  State ``(theta, thetadot)``: the stance spoke's angle from the vertical
[rad] (positive downhill) and its rate [rad/s].  In stance the wheel is an inverted
pendulum, ``thetaddot = (g / l) sin theta``.  The next spoke hits the slope at
``theta = gamma + alpha`` (guard ``gamma + alpha - theta`` falling); the impact is
plastic and conserves angular momentum about the new contact: ``theta+ = theta - 2 alpha``,
``thetadot+ = cos(2 alpha) thetadot``.  Rolling back onto the previous spoke
(``theta = gamma - alpha`` going uphill) is the mirror impact.

Closed form of the steady rolling gait (Tedrake, Underactuated Robotics, ch. 4): the
stride map on the post-impact speed is ``w' = cos(2 alpha) sqrt(w^2 + 4 (g/l) sin(alpha)
sin(gamma))``, with the fixed point

.. math:: \\omega^* = \\cot(2\\alpha) \\sqrt{4 (g/l) \\sin\\alpha \\sin\\gamma}

and derivative ``cos(2 alpha)^2`` there, which is the gait's nontrivial multiplier on any
section.  The section here is mid-stance, ``theta = 0`` rising, where the speed is
``sqrt(w*^2 - 2 (g/l) (1 - cos(gamma - alpha)))`` (:func:`closed_form`).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..hybrid import Guard, HybridSystem, Mode
from .spec import ModelSpec, Parameter, ReturnSection, StateDefaults

PARAMETERS = (
    Parameter("alpha", math.pi / 8, "rad", 0.0, math.pi / 2, "half the angle between spokes",
              low_open=True, high_open=True),
    Parameter("gamma", 0.08, "rad", 0.0, math.pi / 2, "slope angle", high_open=True),
    Parameter("g", 9.81, "m/s^2", 0.0, 1000.0, "gravity", low_open=True),
    Parameter("l", 1.0, "m", 0.0, 100.0, "spoke length", low_open=True),
)


def closed_form(alpha: float, gamma: float, g: float, l: float) -> dict[str, float]:  # noqa: E741
    """``post_impact_speed`` w*, ``midstance_speed`` (at ``theta = 0``) [rad/s] and the
    ``multiplier`` ``cos(2 alpha)^2`` of the steady rolling gait (module docstring)."""
    w = math.sqrt(4 * (g / l) * math.sin(alpha) * math.sin(gamma)) / math.tan(2 * alpha)
    mid2 = w * w - 2 * (g / l) * (1 - math.cos(gamma - alpha))
    return {"post_impact_speed": w, "midstance_speed": math.sqrt(mid2) if mid2 > 0 else math.nan,
            "multiplier": math.cos(2 * alpha) ** 2}


def build(controller: str = "none") -> ModelSpec:
    """The passive rimless wheel (no controller)."""
    x, u, p = ca.SX.sym("x", 2), ca.SX.sym("u", 0), ca.SX.sym("p", 4)
    th, thd = x[0], x[1]
    alpha, gamma, g, l = p[0], p[1], p[2], p[3]
    flow = ca.Function("rw_f", [x, u, p], [ca.vertcat(thd, g / l * ca.sin(th))],
                       ["x", "u", "p"], ["xdot"])
    energy = ca.Function("rw_E", [x, p], [0.5 * l**2 * thd**2 + g * l * ca.cos(th)],
                         ["x", "p"], ["E"])  # per unit mass, relative to the stance foot
    c2 = ca.cos(2 * alpha)
    forward = Guard("impact", "stance", "stance",
                    ca.Function("rw_fwd", [x, p], [gamma + alpha - th]), "impact",
                    ca.Function("rw_fwd_r", [x, p], [ca.vertcat(th - 2 * alpha, c2 * thd)]))
    back = Guard("back_impact", "stance", "stance",
                 ca.Function("rw_back", [x, p], [th - (gamma - alpha)]), "back_impact",
                 ca.Function("rw_back_r", [x, p], [ca.vertcat(th + 2 * alpha, c2 * thd)]))
    domain = (ca.Function("rw_dom_fwd", [x, p], [gamma + alpha - th]),
              ca.Function("rw_dom_back", [x, p], [th - (gamma - alpha)]))
    values = np.array([q.default for q in PARAMETERS])
    system = HybridSystem("rimless_wheel", ("theta", "thetadot"), (), ("alpha", "gamma", "g", "l"),
                          (Mode("stance", flow, domain, energy=energy),), (forward, back),
                          values)
    return ModelSpec(
        "rimless_wheel", system, PARAMETERS, StateDefaults(("theta", "thetadot"), (0.0, 1.0)),
        # a rough guess (the closed form is 0.4986 rad/s): Newton has to find it
        ReturnSection("theta", guess=(0.0, 0.6), direction="rising", eliminate="theta"),
        controller=controller, polynomial=False, t_end=10.0,
        description="a rimless wheel rolling down a slope",
        references=("T. McGeer, Passive dynamic walking, IJRR 9(2), 1990",
                    "M. J. Coleman, A. Chatterjee, A. Ruina, Motions of a rimless spoked "
                    "wheel, Dynamics and Stability of Systems 12(3), 1997",
                    "R. Tedrake, Underactuated Robotics, ch. 4 (the rimless wheel)"))
