"""The passive compass-gait walker (Goswami, Thuilot, Espiau 1996/1998).

Two straight legs of length ``l = a + b`` with a point mass ``m`` at distance ``a`` from
the foot (``b`` from the hip) and a hip mass ``mH``, walking down a slope of angle
``phi``.  State ``(theta_ns, theta_s, dtheta_ns, dtheta_s)``: the swing and stance
leg angles from the vertical [rad] and their rates [rad/s], in the authors' convention.
In single support (their eq. 1)::

    M(q) qddot + N(q, qdot) qdot + G(q) = 0,   q = (theta_ns, theta_s)
    M = [[m b^2, -m l b cos(theta_s - theta_ns)],
         [-m l b cos(theta_s - theta_ns), (mH + m) l^2 + m a^2]]
    N = [[0, m l b sin(theta_s - theta_ns) dtheta_s],
         [-m l b sin(theta_s - theta_ns) dtheta_ns, 0]]
    G = g [m b sin(theta_ns), -(mH l + m a + m l) sin(theta_s)]

The swing foot strikes the slope when ``theta_ns + theta_s + 2 phi = 0`` after the legs
have crossed (mode ``swing_ahead``; the same condition before the crossing is the
foot scuffing at mid-stance, which the model ignores, so ``swing_behind`` has only the
crossing guard ``theta_ns = theta_s``).  The impact is plastic and conserves angular
momentum: the legs swap, ``q+ = (theta_s, theta_ns)``, and ``Q+(alpha) qdot+ = Q-(alpha)
qdot-`` with ``2 alpha = theta_ns - theta_s`` (their eq. 4).  The energy ``T + V``
[J] is conserved in single support.

The classic gait (a = b = 0.5 m, m = 5 kg, mH = 10 kg, phi = 3 deg, g = 9.8 m/s^2) has
the post-impact state ``(-0.3234, 0.2187, -0.3772, -1.0918)`` (4 decimals).  Provenance:
these digits, with g = 9.8, are the passive-gait initial condition of public code citing
Spong, Holm and Lee, "Passivity-based control of bipedal locomotion", IEEE Robotics &
Automation Magazine 14(2), 2007 (github.com/TheCoolKidsTable/CompassGait,
``parameters.m``); this project has not seen them in Goswami et al.'s text, and a
reading of INRIA RR-2996 (github.com/nyasuto/crane, ``src/crane/references_goswami.py``)
says the report prints no fixed-point state, only the Jacobian of its Poincare map
(eq. 3.43) and its eigenvalue moduli 0.332, 0.332, 0.014, 2.554e-9 (eq. 3.44).  Those
are not reproduced here by any definition of the map (one step or two, any section,
the 3x3 chart or the 4x4 state; see ``docs/models.md``).  The return map here is taken at
mid-stance, the stance leg vertical (``theta_s = 0`` falling); the post-impact state of
the cycle is reported by :func:`certify.orbit.model.cycle_events`.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..hybrid import Guard, HybridSystem, Mode
from .spec import ModelSpec, Parameter, ReturnSection, StateDefaults

STATES = ("theta_ns", "theta_s", "dtheta_ns", "dtheta_s")
PARAMETERS = (
    Parameter("m", 5.0, "kg", 0.0, math.inf, "leg mass", low_open=True),
    Parameter("mH", 10.0, "kg", 0.0, math.inf, "hip mass"),
    Parameter("a", 0.5, "m", 0.0, math.inf, "foot to leg mass", low_open=True),
    Parameter("b", 0.5, "m", 0.0, math.inf, "leg mass to hip", low_open=True),
    Parameter("g", 9.8, "m/s^2", 0.0, 1000.0, "gravity (the paper's 9.8)", low_open=True),
    Parameter("phi", math.radians(3.0), "rad", 0.0, math.pi / 4, "slope angle"),
)


def _solve2(A: ca.SX, r: ca.SX) -> ca.SX:
    """``A^-1 r`` for a 2x2 ``A`` by Cramer's rule (a small closed expression for C)."""
    det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return ca.vertcat(A[1, 1] * r[0] - A[0, 1] * r[1], A[0, 0] * r[1] - A[1, 0] * r[0]) / det


def build(controller: str = "none") -> ModelSpec:
    """The passive compass gait (no controller)."""
    x, u, p = ca.SX.sym("x", 4), ca.SX.sym("u", 0), ca.SX.sym("p", 6)
    tn, ts, dn, ds = x[0], x[1], x[2], x[3]
    m, mh, a, b, g, phi = (p[i] for i in range(6))
    l = a + b  # noqa: E741 - the authors' name
    c, s = ca.cos(ts - tn), ca.sin(ts - tn)
    M = ca.blockcat([[m * b**2, -m * l * b * c], [-m * l * b * c, (mh + m) * l**2 + m * a**2]])
    nq = ca.vertcat(m * l * b * s * ds**2, -m * l * b * s * dn**2)  # N(q, qdot) qdot
    G = g * ca.vertcat(m * b * ca.sin(tn), -(mh * l + m * a + m * l) * ca.sin(ts))
    qdd = _solve2(M, -nq - G)
    f = ca.Function("cg_f", [x, u, p], [ca.vertcat(dn, ds, qdd)], ["x", "u", "p"], ["xdot"])
    qd = ca.vertcat(dn, ds)
    kinetic = 0.5 * ca.dot(qd, ca.mtimes(M, qd))
    potential = g * (-m * b * ca.cos(tn) + (mh * l + m * a + m * l) * ca.cos(ts))
    energy = ca.Function("cg_E", [x, p], [kinetic + potential], ["x", "p"], ["E"])
    c2 = ca.cos(tn - ts)  # cos(2 alpha)
    qm = ca.blockcat([[-m * a * b, -m * a * b + (mh * l**2 + 2 * m * a * l) * c2],
                      [0, -m * a * b]])
    qp = ca.blockcat([[m * b * (b - l * c2), m * l * (l - b * c2) + m * a**2 + mh * l**2],
                      [m * b**2, -m * b * l * c2]])
    swap = ca.Function("cg_impact", [x, p], [ca.vertcat(ts, tn, _solve2(qp, ca.mtimes(qm, qd)))])
    behind = ca.Function("cg_behind", [x, p], [ts - tn])  # legs cross when it falls to 0
    strike = ca.Function("cg_strike", [x, p], [tn + ts + 2 * phi])
    ahead = ca.Function("cg_ahead", [x, p], [tn - ts])
    modes = (Mode("swing_behind", f, (behind,), energy=energy),
             Mode("swing_ahead", f, (ahead,), energy=energy))
    guards = (Guard("legs_cross", "swing_behind", "swing_ahead", behind, "legs_cross"),
              Guard("heel_strike", "swing_ahead", "swing_behind", strike, "heel_strike", swap))
    values = np.array([q.default for q in PARAMETERS])
    system = HybridSystem("compass_gait", STATES, (), tuple(q.name for q in PARAMETERS),
                          modes, guards, values)
    start = (-0.3, 0.2, -0.4, -1.1)  # near the post-impact fixed point (module docstring)
    return ModelSpec(
        "compass_gait", system, PARAMETERS, StateDefaults(STATES, start),
        # a rough mid-stance guess (the cycle: theta_ns = 0.0923, rates 1.9745, -0.4234)
        ReturnSection("theta_s", guess=(0.1, 0.0, 2.0, -0.4), direction="falling",
                      modes=("swing_behind", "swing_ahead"), eliminate="theta_s"),
        controller=controller, polynomial=False, t_end=5.0,
        description="the passive compass-gait biped on a slope",
        references=("A. Goswami, B. Thuilot, B. Espiau, Compass-like biped robot part I: "
                    "stability and bifurcation of passive gaits, INRIA RR-2996, 1996",
                    "A. Goswami, B. Thuilot, B. Espiau, A study of the passive gait of a "
                    "compass-like biped robot: symmetry and chaos, IJRR 17(12), 1998"))
