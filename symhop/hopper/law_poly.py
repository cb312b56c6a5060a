"""``symhop-poly``: a polynomial-per-mode variant of the ``symhop`` law, for SOS certificates.

The ``symhop`` law (:mod:`~symhop.hopper.ours`) is smooth but not polynomial (``tanh``), so
the SOS layer cannot read it.  This law keeps its structure -- hopping energy regulated
to ``V_LC* = g z_m`` with the springs kept, attitude PD on four legs, allocation by the
leg sign table, a touchdown ramp that vanishes with the passive compression -- with every
``tanh`` replaced by a polynomial, so that each contact mode's closed loop is polynomial
in the state (small-angle kinematics).  It has no switch: one mode per contact set.

For a leg ``i`` in the contact set ``C`` with passive compression ``c0_i = z0 - z_i``::

    H      = 1/2 zdot^2 + g z + k/(2M) sum_{j in C} c0_j^2                   [J/kg]
    e      = H - g z_m                                                         [J/kg]
    a_z    = -K_E (e / psi_width) zdot                                         [m]
    F      = 1 if C has all four legs, else 0
    a_th   = -(F kp_theta theta + kd_theta thetadot)                           [m]
    a_ph   = -(F kp_phi phi + kd_phi phidot)                                   [m]
    w_i    = s_theta_i a_th + s_phi_i a_ph                                     [m]
    A      = knee u_max,   sat(w) = w - w^3 / (3 A^2)                          [m]
    v_i    = a_z + sat(w_i)                                                    [m]
    t_i    = c0_i / (ramp u_max),   rho_i = t_i (2 - t_i)                      [-]
    u_i    = rho_i v_i                                                         [m]

and ``u_i = 0`` in the air.  ``sat`` is a cubic soft saturation of each leg's attitude
command ``w_i`` (linear in the state, so ``sat(w_i)`` is cubic and ``u_i`` stays of degree
5, as ``rho_i a_z`` is): odd, ``sat'(w) = 1 - (w/A)^2``, so it is increasing exactly on
``|w| <= A``, where it runs from ``-2A/3`` to ``2A/3``; ``|sat(w)| <= 2A/3`` exactly on
``|w| <= 2A`` (``sat(2A) = -2A/3``), and it turns back (a polynomial cannot saturate)
for ``|w| > A`` and changes sign for ``|w| > sqrt(3) A``.  With ``knee = 3/2`` its peak
``2A/3`` is the stroke ``u_max``: on ``|w_i| <= A`` it is an honest saturation of the
attitude part at ``u_max``, and a law to be read only there (test 2 stays inside:
``max |w_i| = 0.108 m`` small-angle, ``0.110 m`` exact kinematics, ``A = 0.15 m``).  Near
the gait ``w_i`` is tiny and ``sat(w) = w (1 + O((w/A)^2))``: the gait's multipliers are
the linear law's.  ``rho`` is the polynomial touchdown ramp: ``rho(0) = 0``,
``rho <= 1`` (``1`` at ``c0_i = ramp u_max``), ``rho >= 0`` exactly for ``0 <= c0_i <=
2 ramp u_max`` and ``|rho| <= 1`` exactly for ``0 <= c0_i <= (1 + sqrt 2) ramp u_max``.
So ``u_i = 0`` exactly at touchdown, and ``|u_i| <= |v_i|`` only while ``c0_i <= (1 +
sqrt 2) ramp u_max`` (``u_i`` has ``v_i``'s sign only while ``c0_i <= 2 ramp u_max``).
The model bounds the compression ``c_i = c0_i + u_i <= c_max`` and ``|u_i| <= u_max``,
so ``c0_i <= c_max + u_max`` on the states it admits; both statements hold on all of
them only if ``c_max + u_max <= 2 ramp u_max`` (defaults: 0.4 + 0.1 = 0.5 <= 0.5 m, no
margin; ``|rho| <= 1`` alone needs ``<= 0.60 m``).  With a larger ``c_max`` or a smaller
``ramp`` they fail on the deepest compressions.
``c_i = c0_i + u_i = c0_i (1 + v_i (2 - t_i) / (ramp u_max))``: the compression has the
sign of the passive one while the factor is positive (for ``c0_i >= 0``: while ``v_i >
-ramp u_max / 2``): the law does not pull a pressed leg out of the ground, and
touchdown and lift-off both happen at ``c0_i = 0``.

What is not kept, and why (``docs/certifiable-laws.md``):

* **no hard saturation**: ``|u_i| <= u_max`` is not true by construction (``|u_i| <=
  |a_z| + |sat(w_i)|`` while ``0 <= rho_i <= 1``, and ``a_z`` is not bounded); it is a
  claim to decide on a sublevel set (``symhop certify --controller symhop-poly``) and it
  holds in the runs of tests 1 and 2.  Test 3 (1 rad, 0.5 rad) is not met: landing on one
  corner spins the body to 28 rad/s before the fourth leg lands (``symhop`` too, whose
  stroke saturation holds the landing leg at ``-u_max``); ``|w_i|`` leaves ``|w| <= A``,
  ``sat`` turns back and changes sign (``u_l1`` goes from -0.06 m to +0.1 m while the
  pitch rate grows from 15 to 27 rad/s), and the stroke is reached at 0.79 s.  The
  gait's pitch multiplier is below 1 only for ``kd_theta >= ~0.006 m s/rad`` (1.68 at
  0.005, 2.6-3.5 at 0.002-0.004), so a rate term linear near the gait asks for ``>= 0.17
  m`` at 28 rad/s, and an odd polynomial increasing up to that rate peaks at ``>= 2/3``
  (cubic) or ``8/15`` (quintic) of it: more than ``u_max`` (``docs/certifiable-laws.md``).
  With hard stroke saturations as mode splits (``symhop-sat``,
  :mod:`~symhop.hopper.law_sat`: 256 modes) test 3 is met;
* **no** ``u_eps``: the ramp's factor ``c0_i`` already makes the compression's sign the
  body's, and a constant offset would inject power ``k u_eps dz_i/dt`` that no
  energy-error claim could absorb;
* the gains are smaller than ``symhop``'s (``kp = 0.5`` against ``4 m/rad``, ``kd =
  0.0075 / 0.01`` against ``0.02 m s/rad``): without the saturations, ``symhop``'s gains
  command strokes past ``u_max`` (0.15 m in test 2).  They were chosen by the gait's
  multipliers (``symhop orbit --controller symhop-poly``: spectral radius 0.024; with
  ``kd_phi = 0.015`` the roll multiplier is -3.9, with ``kd_theta = 0.005`` the pitch one
  -1.7: the gait is unstable) and test 2 (met with ``kd_theta = 0.0075``; with ``kp_theta
  = 1`` test 2 leaves the stroke; both measured before the soft saturation).

The gains and ``knee`` are fields of the law (not ``--param`` parameters: a new
parameter would change the parameter list of every existing certificate file); ``K_E``,
``psi_width``, ``u_max`` are the model's parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..validate import require_finite
from .law import Switch
from .model import LEGS, SIGNS, Contact, HopperModel


@dataclass(frozen=True)
class PolySymhopController:
    """``symhop-poly``: the polynomial variant of ``symhop`` (module docstring).

    Attributes
    ----------
    kp_theta, kp_phi : float
        Angle gains on four legs [m/rad].
    kd_theta, kd_phi : float
        Rate gains [m s/rad].
    ramp : float
        The touchdown ramp reaches 1 at ``c0_i = ramp * u_max`` [-].
    knee : float
        The attitude soft saturation's knee ``A = knee * u_max`` [-]; ``3/2`` puts its
        peak ``2A/3`` at the stroke ``u_max``.
    """

    name: str = "symhop-poly"
    kp_theta: float = 0.5
    kd_theta: float = 0.0075
    kp_phi: float = 0.5
    kd_phi: float = 0.01
    ramp: float = 2.5
    knee: float = 1.5

    def __post_init__(self) -> None:
        require_finite((f, getattr(self, f)) for f in ("kp_theta", "kd_theta", "kp_phi",
                                                       "kd_phi"))
        require_finite([("ramp", self.ramp), ("knee", self.knee)], strict=True)

    def switches(self, model: HopperModel) -> tuple[Switch, ...]:
        return ()

    def passive_compression(self, model: HopperModel, leg: str) -> ca.SX:
        """``c0_i = z0 - z_i`` [m]: the compression of leg ``i`` with its actuator at rest."""
        return model.par("z0") - model.leg_height(leg)

    def hop_energy(self, model: HopperModel, contact: Contact) -> ca.SX:
        """``H = 1/2 zdot^2 + g z + k/(2M) sum_{i in contact} c0_i^2`` [J/kg]."""
        k, mass = model.par("k"), model.par("M")
        h = model.V_LC()
        for leg in (leg for leg in LEGS if leg in contact):  # fixed order: reproducible sums
            h = h + k / (2 * mass) * self.passive_compression(model, leg) ** 2
        return h

    def energy_error(self, model: HopperModel, contact: Contact) -> ca.SX:
        """``e = H - g z_m`` [J/kg]."""
        return self.hop_energy(model, contact) - model.V_LC_star()

    def ramp_of(self, model: HopperModel, leg: str) -> ca.SX:
        """``rho_i = t (2 - t)``, ``t = c0_i / (ramp u_max)`` [-]."""
        t = self.passive_compression(model, leg) / (self.ramp * model.par("u_max"))
        return t * (2 - t)

    def commands(self, model: HopperModel, contact: Contact) -> dict[str, ca.SX]:
        """The commands ``v_i = a_z + sat(w_i)`` [m] of the legs in ``contact``, before the
        ramp."""
        e = self.energy_error(model, contact)
        a_z = -model.par("K_E") * (e / model.par("psi_width")) * model.s("zdot")
        full = 1.0 if len(contact) == len(LEGS) else 0.0
        a_th = -(full * self.kp_theta * model.s("theta") + self.kd_theta * model.s("thetadot"))
        a_ph = -(full * self.kp_phi * model.s("phi") + self.kd_phi * model.s("phidot"))
        return {leg: a_z + self.soft_sat(model, SIGNS[leg][0] * a_th + SIGNS[leg][1] * a_ph)
                for leg in contact}

    def soft_sat(self, model: HopperModel, w: ca.SX) -> ca.SX:
        """``sat(w) = w - w^3 / (3 A^2)``, ``A = knee u_max`` [m]: increasing on ``|w| <= A``
        from ``-2A/3`` to ``2A/3``, ``|sat| <= 2A/3`` on ``|w| <= 2A`` (module docstring)."""
        knee_m = self.knee * model.par("u_max")
        return w - w**3 / (3 * knee_m**2)

    #: The function whose sublevel set the stroke and compression bounds are claimed on.
    sublevel_function: str = "V2H"

    def lyapunov_functions(self, model: HopperModel, contact: Contact) -> dict[str, ca.SX]:
        """The functions this law's claims are about, in ``contact`` [J^2/kg^2]:

        * ``E = 1/2 e^2``, ``e = H - g z_m`` (springs included; conserved by the passive
          level bounce, so its decrease is what the energy term is for);
        * ``V1 = 1/2 V_T1^2 + 1/2 V_T2^2`` (the paper's eq 13: the attitude rates);
        * ``V2H = E + 1/2 (V_T1 + V_T2)^2`` (the paper's eq 26 with ``H`` in place of
          ``V_LC``), whose sublevel sets carry the bound claims.
        """
        e = self.energy_error(model, contact)
        vt = model.V_T1() + model.V_T2()
        return {"E": 0.5 * e**2, "V1": model.V1(), "V2H": 0.5 * e**2 + 0.5 * vt**2}

    def law(self, model: HopperModel, contact: Contact, branch: tuple[int, ...]) -> ca.SX:
        """``u_i = rho_i v_i`` for the legs in ``contact``, ``0`` in the air (4x1, order of
        ``LEGS``) [m]; ``branch`` is unused (no switch)."""
        v = self.commands(model, contact)
        return ca.vertcat(*[self.ramp_of(model, leg) * v[leg] if leg in contact else ca.SX(0)
                            for leg in LEGS])
