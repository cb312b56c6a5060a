"""The planar spring-loaded inverted pendulum (SLIP) with a Raibert touchdown law.

A point mass ``m`` on a massless spring leg (stiffness ``k``, rest length ``l0``).  State
``(y, xd, yd, s)``: hip height [m], horizontal and vertical velocity [m/s] and ``s``, the
hip's horizontal position relative to the foot [m] (the absolute position never matters,
so the return map is periodic in these four states).  In flight the mass is ballistic
(modes ``ascent`` and, after the apex, ``descent``) and the leg is held at the
touchdown angle from the apex on

.. math:: \\theta_{td} = \\arcsin\\frac{\\dot x T_s}{2 l_0} + k_r (\\dot x - \\dot x^*)

(Raibert's foot placement: the neutral point ``xd T_s / 2`` with ``T_s = pi sqrt(m/k)``,
plus a correction proportional to the speed error).  Touchdown when the foot reaches the
ground, ``y = l0 cos theta_td`` (then ``s = -l0 sin theta_td``); in stance the spring
pushes along the leg, ``m (xdd, ydd) = k (l0 - r) (s, y) / r - (0, m g)`` with
``r = sqrt(s^2 + y^2)``; lift-off at ``r = l0``.

Known answers (checked in the tests): the energy ``m (xd^2 + yd^2)/2 + m g y + k (l0 -
r)^2 / 2`` is conserved through every phase and event, so the return map (at
mid-stance, ``s = 0`` rising) keeps it and has the multiplier 1 (a family of gaits, one
per energy); the cycle's stance is symmetric (lift-off angle = -touchdown angle, ``yd =
0`` at mid-stance); the other multipliers are the speed regulation of the law.
``controller="fixed"`` holds the leg at ``theta0`` instead.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..hybrid import Guard, HybridSystem, Mode
from .spec import ModelError, ModelSpec, Parameter, ReturnSection, StateDefaults

STATES = ("y", "xd", "yd", "s")
PARAMETERS = (
    Parameter("m", 80.0, "kg", 0.0, math.inf, "mass", low_open=True),
    Parameter("k", 20000.0, "N/m", 0.0, math.inf, "leg stiffness", low_open=True),
    Parameter("l0", 1.0, "m", 0.0, math.inf, "leg rest length", low_open=True),
    Parameter("g", 9.81, "m/s^2", 0.0, 1000.0, "gravity", low_open=True),
    Parameter("xd_des", 3.0, "m/s", 0.0, 20.0, "desired forward speed (raibert)"),
    Parameter("k_r", 0.02, "rad s/m", 0.0, 1.0, "speed-error gain of the touchdown law"),
    Parameter("theta0", 0.3, "rad", -1.0, 1.0, "touchdown angle of the fixed law"),
)
CONTROLLERS = ("raibert", "fixed")


def build(controller: str = "raibert") -> ModelSpec:
    """The SLIP runner with the touchdown law ``controller`` (``raibert`` or ``fixed``)."""
    if controller not in CONTROLLERS:
        raise ModelError(f"slip: controller must be one of {', '.join(CONTROLLERS)}, "
                         f"got {controller!r}")
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u", 0), ca.SX.sym("p", 7)
    y, xd, yd, s = x[0], x[1], x[2], x[3]
    m, k, l0, g, xd_des, k_r, theta0 = (p[i] for i in range(7))
    if controller == "raibert":
        t_stance = ca.pi * ca.sqrt(m / k)
        angle = ca.asin(xd * t_stance / (2 * l0)) + k_r * (xd - xd_des)
    else:
        angle = theta0 + 0 * xd
    r = ca.sqrt(s**2 + y**2)
    force = k * (l0 - r)
    flight_f = ca.Function("slip_flight", [x, u, p], [ca.vertcat(yd, 0, -g, xd)],
                           ["x", "u", "p"], ["xdot"])
    stance_f = ca.Function("slip_stance", [x, u, p],
                           [ca.vertcat(yd, force * s / (m * r), force * y / (m * r) - g, xd)],
                           ["x", "u", "p"], ["xdot"])
    kinetic = 0.5 * m * (xd**2 + yd**2) + m * g * y
    e_flight = ca.Function("slip_E_flight", [x, p], [kinetic], ["x", "p"], ["E"])
    e_stance = ca.Function("slip_E_stance", [x, p], [kinetic + 0.5 * k * (l0 - r) ** 2],
                           ["x", "p"], ["E"])
    foot = ca.Function("slip_foot", [x, p], [y - l0 * ca.cos(angle)])  # foot height
    place = ca.Function("slip_place", [x, p], [ca.vertcat(y, xd, yd, -l0 * ca.sin(angle))])
    spring = ca.Function("slip_spring", [x, p], [l0 - r])  # compression
    rising = ca.Function("slip_rising", [x, p], [yd])
    # the leg swings to the touchdown angle at the apex: on the way up it is tucked (a
    # foot placed at lift-off would touch down again at once, the stance being symmetric)
    # stance first: a state with the leg compressed (r <= l0) starts in stance
    modes = (Mode("stance", stance_f, (spring,), energy=e_stance, contact=frozenset({"foot"})),
             Mode("ascent", flight_f, (rising,), energy=e_flight),
             Mode("descent", flight_f, (foot,), energy=e_flight))
    guards = (Guard("apex", "ascent", "descent", rising, "apex"),
              Guard("touchdown", "descent", "stance", foot, "touchdown", place),
              Guard("liftoff", "stance", "ascent", spring, "liftoff"))
    values = np.array([q.default for q in PARAMETERS])
    system = HybridSystem(f"slip_{controller}", STATES, (), tuple(q.name for q in PARAMETERS),
                          modes, guards, values, contact_names=("foot",))
    return ModelSpec(
        "slip", system, PARAMETERS, StateDefaults(STATES, (1.1, 3.0, 0.0, 0.0)),
        # mid-stance, the hip above the foot (s = 0 rising); a rough guess of the cycle
        ReturnSection("s", guess=(0.9, 3.0, 0.0, 0.0), direction="rising",
                      modes=("stance",), eliminate="s"),
        controllers=CONTROLLERS, controller=controller, polynomial=False, t_end=5.0,
        description="planar SLIP runner with Raibert's touchdown-angle law",
        references=("M. H. Raibert, Legged Robots that Balance, MIT Press, 1986",
                    "R. Blickhan, The spring-mass model for running and hopping, "
                    "J. Biomech. 22, 1989"))
