"""``symhop-sat``: ``symhop-poly`` with hard stroke saturations as mode splits.

``symhop-poly`` (:mod:`~symhop.hopper.law_poly`) is polynomial per contact mode but cannot
meet test 3 (a drop at 1 rad, 0.5 rad): no polynomial of its structure both keeps the
rate gain the gait needs and stays within the stroke at 30 rad/s
(``docs/certifiable-laws.md``).  This law is polynomial in every *mode*: each hard
saturation is a three-valued switch.  For a leg ``i`` in the contact set ``C``, passive
compression ``c0_i = z0 - z_i``::

    e      = H - g z_m,   H = 1/2 zdot^2 + g z + k/(2M) sum_{j in C} c0_j^2        [J/kg]
    a_z    = -K_E (e / psi_width) zdot                                          [m]
    rho_j  = t_j (2 - t_j),  t_j = c0_j / (ramp u_max)                           [-]
    F      = prod_{j = 1..4} rho_j on four legs, else 0                          [-]
    a_th   = -(F Kp_theta theta + Kd_theta thetadot),  a_ph likewise              [m]
    v_i    = a_z + s_theta_i a_th + s_phi_i a_ph                                [m]
    u_i    = rho_i sat(v_i, u_max),   sat(y, L) = min(max(y, -L), L)            [m]

and ``u_i = 0`` in the air.  ``symhop-sat-angle`` also saturates the angle terms,
``Kp theta -> sat(Kp theta, a_sat)`` (and ``phi``), on four legs.  Gains are the model's
parameters of ``symhop`` (``Kp_theta``, ``Kd_theta``, ``Kp_phi``, ``Kd_phi``, ``a_sat``,
``K_E``, ``psi_width``, ``u_max``: 4 m/rad, 0.02 m s/rad, 0.3 m by default), so
``--param`` changes them; ``ramp`` is ``symhop-poly``'s (a field, 2.5).  Which
saturations, and why ``F`` is a product of ramps, was measured by simulation
(``docs/certifiable-laws.md``): without the stroke saturations, or with ``F`` a step
(``symhop-poly``'s 1 on four legs), test 3 fails; with them it is met (small-angle;
the exact kinematics needs the angle saturations too).

Each saturation ``sat(y, L)`` is two switches, ``NAME_hi`` (``y - L``, ``+`` where
``y >= L``) and ``NAME_lo`` (``-L - y``): three branches, ``(-, -)`` linear, ``(+, -)``
at ``+L``, ``(-, +)`` at ``-L`` (``(+, +)`` is empty: no mode).  Leg ``i``'s stroke
saturation (``NAME = i``) acts only in the contact sets holding ``i``, the angle ones
(``th``, ``ph``) only on four legs: ``sum_C 3^|C| = 4^4 = 256`` modes (``symhop-sat``),
``256 + 81 x 8 = 904`` (``symhop-sat-angle``).  A mode is named by its contact set and
its saturated branches (``l1+r1|l1-``: ``u_l1 = -rho_l1 u_max``); the linear branch has
the contact set's name.

By construction, in every branch (``0 <= rho_i <= 1``, i.e. ``0 <= c0_i <= 2 ramp
u_max``): ``|u_i| <= rho_i u_max <= u_max`` (the stroke); ``c_i = c0_i + u_i >= c0_i (1 -
(2 - t_i) / ramp) > 0`` for ``c0_i > 0`` (a pressed leg is not pulled out; ``ramp = 2.5
> 2``); ``u_i = 0`` at touchdown; the springs are kept (``v_i = 0`` at rest on the target
energy).  Branches at contact changes: ``F`` and ``H`` are continuous across them, so
every ``v_i`` is, and a switch acting before and after keeps a correct branch.  A switch
that starts acting (a leg lands; the angles on the fourth leg) enters its rest branch
(:meth:`SatSymhopController.branches`) and the engine takes it to its branch at the same
instant (a cascade of switch guards); at that instant ``rho_i = 0`` (or ``F = 0``), so all
branches give the same ``u`` and no row but those switches' fires.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import casadi as ca

from .law import Switch
from .law_poly import PolySymhopController
from .model import LEGS, SIGNS, Contact, HopperModel

#: The angle saturations (``symhop-sat-angle``), after the legs' in switch order.
ANGLES: tuple[str, ...] = ("th", "ph")
#: The branches of one saturation ``(hi, lo)``: linear, at ``+L``, at ``-L``.
THREE: tuple[tuple[int, int], ...] = ((-1, -1), (1, -1), (-1, 1))


@dataclass(frozen=True)
class SatSymhopController:
    """``symhop-sat``: ``symhop-poly`` with hard stroke saturations as mode splits
    (module docstring).

    Attributes
    ----------
    ramp : float
        The touchdown ramp ``rho`` reaches 1 at ``c0_i = ramp * u_max`` [-].
    angles : bool
        Saturate the angle terms too (``symhop-sat-angle``).
    """

    name: str = "symhop-sat"
    ramp: float = 2.5
    angles: bool = False

    @property
    def poly(self) -> PolySymhopController:
        """The ``symhop-poly`` law whose energy, ramp and Lyapunov functions this one uses."""
        return PolySymhopController(ramp=self.ramp)

    @property
    def saturations(self) -> tuple[str, ...]:
        """The saturations in switch order: one stroke per leg, then the angles."""
        return (*LEGS, *ANGLES) if self.angles else LEGS

    def switches(self, model: HopperModel) -> tuple[Switch, ...]:
        """``NAME_hi``, ``NAME_lo`` per saturation; the functions are those of the
        linear four-leg mode (:meth:`switch_functions` gives each mode's)."""
        f = self.switch_functions(model, frozenset(LEGS), (-1,) * 2 * len(self.saturations))
        return tuple(Switch(f"{s}_{w}", f[f"{s}_{w}"]) for s in self.saturations
                     for w in ("hi", "lo"))

    def acting(self, contact: Contact) -> tuple[str, ...]:
        """The saturations that act in ``contact``."""
        four = len(contact) == len(LEGS)
        return tuple(s for s in self.saturations if s in contact or (four and s in ANGLES))

    def branches(self, model: HopperModel, contact: Contact) -> tuple[tuple[int, ...], ...]:
        """Three branches per acting saturation; one that does not act keeps its *rest*
        branch, the one a contact change carries into the modes where it starts to act
        (:meth:`symhop.hopper.system._Branching.entry`): linear for the angles, ``-L``
        (``u_i = -rho_i u_max``) for a leg's stroke.  Why ``-L``: at the touchdown of leg
        ``i``, ``c_i = 0`` and ``dc_i/dt = dc0_i/dt (1 + 2 s_i / (ramp u_max))`` with
        ``s_i`` the branch's value of ``sat(v_i)``; it is ``> 0`` (``ramp > 2``) in the
        ``-L`` branch and in every branch the engine's cascade passes through from there
        (``-L``, then linear only if ``v_i > -u_max``, then ``+L``), so that cascade never
        meets a spurious lift-off; entered in the linear branch with ``v_i < -ramp u_max /
        2`` the leg would lift off at once."""
        acting = self.acting(contact)
        per = [THREE if s in acting else (THREE[0],) if s in ANGLES else (THREE[2],)
               for s in self.saturations]
        return tuple(tuple(b for pair in combo for b in pair) for combo in product(*per))

    def state_of(self, branch: tuple[int, ...], sat: str) -> int:
        """``0`` linear, ``+1`` at ``+L``, ``-1`` at ``-L`` for saturation ``sat``."""
        j = 2 * self.saturations.index(sat)
        return 1 if branch[j] > 0 else -1 if branch[j + 1] > 0 else 0

    def branch_label(self, contact: Contact, branch: tuple[int, ...]) -> str:
        """``|NAME+`` / ``|NAME-`` for each acting saturation at ``+-L`` (angles first)."""
        out = ""
        acting = self.acting(contact)
        for s in (s for s in (*ANGLES, *LEGS) if s in acting):
            k = self.state_of(branch, s)
            if k:
                out += f"|{s}{'+' if k > 0 else '-'}"
        return out

    def full_contact(self, model: HopperModel, contact: Contact) -> ca.SX:
        """``F = prod_j rho_j`` over the four legs in the four-leg set, else ``0`` [-]:
        the angle terms act only on four legs and vanish continuously when a leg lands or
        lifts off (``rho_j = 0`` at ``c0_j = 0``, as ``symhop``'s ``prod tanh(c0_j /
        u_max)``), so every ``v_i`` is continuous across contact changes."""
        if len(contact) < len(LEGS):
            return ca.SX(0)
        out = ca.SX(1)
        for leg in LEGS:
            out = out * self.poly.ramp_of(model, leg)
        return out

    def angle_parts(self, model: HopperModel) -> dict[str, ca.SX]:
        """The unsaturated angle terms ``Kp_theta theta``, ``Kp_phi phi`` [m]."""
        return {"th": model.par("Kp_theta") * model.s("theta"),
                "ph": model.par("Kp_phi") * model.s("phi")}

    def commands(self, model: HopperModel, contact: Contact,
                 branch: tuple[int, ...]) -> dict[str, ca.SX]:
        """``v_i`` [m] of the legs in ``contact`` (before the stroke saturation)."""
        e = self.poly.energy_error(model, contact)
        a_z = -model.par("K_E") * (e / model.par("psi_width")) * model.s("zdot")
        full = self.full_contact(model, contact)
        acting = self.acting(contact)
        q = {s: saturated(y, model.par("a_sat"), self.state_of(branch, s)) if s in acting
             else y for s, y in self.angle_parts(model).items()}
        a_th = -(full * q["th"] + model.par("Kd_theta") * model.s("thetadot"))
        a_ph = -(full * q["ph"] + model.par("Kd_phi") * model.s("phidot"))
        return {leg: a_z + SIGNS[leg][0] * a_th + SIGNS[leg][1] * a_ph for leg in contact}

    def switch_functions(self, model: HopperModel, contact: Contact,
                         branch: tuple[int, ...]) -> dict[str, ca.SX]:
        """``y - L`` and ``-L - y`` of each saturation acting in the mode (a stroke
        saturation's ``y = v_i`` depends on the mode's angle branch)."""
        v = self.commands(model, contact, branch)
        ys = {**{leg: (v[leg], model.par("u_max")) for leg in contact},
              **{s: (y, model.par("a_sat")) for s, y in self.angle_parts(model).items()}}
        out = {}
        for s in self.saturations:
            if s in ys:
                y, level = ys[s]
                out[f"{s}_hi"], out[f"{s}_lo"] = y - level, -level - y
        return out

    def law(self, model: HopperModel, contact: Contact, branch: tuple[int, ...]) -> ca.SX:
        """``u_i = rho_i sat(v_i, u_max)`` for the legs in ``contact`` (the branch's value
        of the saturation), ``0`` in the air (4x1, order of ``LEGS``) [m]."""
        v = self.commands(model, contact, branch)
        u_max = model.par("u_max")
        return ca.vertcat(*[
            self.poly.ramp_of(model, leg) * saturated(v[leg], u_max, self.state_of(branch, leg))
            if leg in contact else ca.SX(0) for leg in LEGS])

    #: The function whose sublevel set the bound claims are made on (``symhop-poly``'s).
    sublevel_function: str = "V2H"

    def lyapunov_functions(self, model: HopperModel, contact: Contact) -> dict[str, ca.SX]:
        """``E``, ``V1``, ``V2H`` of ``symhop-poly`` (the same claims, per mode and branch)."""
        return self.poly.lyapunov_functions(model, contact)


def saturated(y: ca.SX, level: ca.SX, state: int) -> ca.SX:
    """``sat(y, level)`` in a branch: ``y`` (``state = 0``), ``+level`` or ``-level``."""
    return y if state == 0 else state * level


def angle_saturated() -> SatSymhopController:
    """``symhop-sat-angle``: ``symhop-sat`` with the angle saturations (904 modes)."""
    return SatSymhopController(name="symhop-sat-angle", angles=True)
