"""``symhop``: a physically consistent hopping controller (see ``docs/controller.md``).

The law keeps the paper's two ideas -- regulate the hopping energy to
``V_LC* = g z_m`` and damp the transverse motion -- but keeps the springs'
restoring force, respects the actuator stroke ``|u_i| < u_max``, never changes the
contact condition of a leg, and returns the angles themselves (not only their
rates) to zero.

For a leg ``i`` in contact, with sign pair ``(s_theta_i, s_phi_i)`` and passive
compression ``c0_i = z0 - z_i`` (the compression the leg would have with its actuator
at rest)::

    H      = 1/2 zdot^2 + g z + k/(2M) sum_{j in contact} c0_j^2      [J/kg]
    e      = H - g z_m                                                  [J/kg]
    a_z    = -Gamma2 tanh(e / psi_width) zdot                          [m]
    a_th   = -(Kp_theta theta + Gamma11 thetadot)                       [m]
    a_ph   = -(Kp_phi phi + Gamma12 phidot)                             [m]
    v_i    = a_z + s_theta_i a_th + s_phi_i a_ph                        [m]
    u_i    = u_max tanh(v_i / u_max) tanh(c0_i / u_max)                 [m]

and ``u_i = 0`` for legs in the air.  ``H`` is the passive mechanical energy per unit
mass without the rotational kinetic energy: it equals ``V_LC`` in flight and is the
apex height times ``g`` of the vertical bounce, so it is conserved in stance by the
passive hop (``V_LC`` alone is not).  The factor ``tanh(c0_i/u_max)`` makes ``u_i``
vanish at touchdown and at lift-off and guarantees ``c_i = c0_i + u_i`` has the sign of
``c0_i`` (because ``|u_i| < u_max`` and ``|tanh s| <= |s|``): the contact of each leg
is decided by the body alone (``z_i = z0``), so the law cannot cause Zeno chattering.
The law is smooth: it has no :class:`~symhop.hopper.controllers.Switch`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .controllers import Switch
from .model import LEGS, SIGNS, Contact, HopperModel


@dataclass(frozen=True)
class SymhopController:
    """``symhop``: energy-regulating, attitude-PD hopping law (module docstring)."""

    name: str = "symhop"

    def switches(self, model: HopperModel) -> tuple[Switch, ...]:
        return ()

    def hop_energy(self, model: HopperModel, contact: Contact) -> ca.SX:
        """``H = 1/2 zdot^2 + g z + k/(2M) sum_{i in contact} (z0 - z_i)^2`` [J/kg]."""
        k, mass, z0 = model.par("k"), model.par("M"), model.par("z0")
        h = model.V_LC()
        for leg in contact:
            h = h + k / (2 * mass) * (z0 - model.leg_height(leg)) ** 2
        return h

    def weight(self, model: HopperModel, leg: str) -> ca.SX:
        """``tanh(c0_i / u_max)`` with ``c0_i = z0 - z_i`` the passive compression."""
        return ca.tanh((model.par("z0") - model.leg_height(leg)) / model.par("u_max"))

    def full_contact(self, model: HopperModel, contact: Contact) -> ca.SX:
        """``prod_i tanh(c0_i / u_max)`` over all four legs in the all-legs mode, else 0:
        the angle terms act only while the body stands on all four legs."""
        if len(contact) < len(LEGS):
            return ca.SX(0)
        out = ca.SX(1)
        for leg in LEGS:
            out = out * self.weight(model, leg)
        return out

    def commands(self, model: HopperModel, contact: Contact) -> dict[str, ca.SX]:
        """The unsaturated commands ``v_i`` [m] of the legs in ``contact``."""
        e = self.hop_energy(model, contact) - model.V_LC_star()
        a_z = -model.par("K_E") * ca.tanh(e / model.par("psi_width")) * model.s("zdot")
        half = model.par("a_sat")
        full = self.full_contact(model, contact)
        a_th = -(full * half * ca.tanh(model.par("Kp_theta") * model.s("theta") / half)
                 + model.par("Kd_theta") * model.s("thetadot"))
        a_ph = -(full * half * ca.tanh(model.par("Kp_phi") * model.s("phi") / half)
                 + model.par("Kd_phi") * model.s("phidot"))
        return {leg: a_z + SIGNS[leg][0] * a_th + SIGNS[leg][1] * a_ph for leg in contact}

    def law(self, model: HopperModel, contact: Contact, branch: tuple[int, ...]) -> ca.SX:
        u_max, z0 = model.par("u_max"), model.par("z0")
        v = self.commands(model, contact)
        out = []
        for leg in LEGS:
            if leg in contact:
                c0 = z0 - model.leg_height(leg)
                eps = model.par("u_eps")
                out.append(eps + (u_max - eps) * ca.tanh(v[leg] / u_max) * ca.tanh(c0 / u_max))
            else:
                out.append(ca.SX(0))
        return ca.vertcat(*out)
