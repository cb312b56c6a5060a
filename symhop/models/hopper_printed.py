"""The paper's printed identities on the hopper as claims: one builder per equation, in
:data:`PAPER_CLAIMS`.

A builder maps a :class:`~symhop.models.hopper_settings.Setting` to ``(lhs, rhs)``
(CasADi); the claim is ``lhs == rhs`` (``kind="eq"``) or ``lhs <= 0`` (``kind="le0"``).
:mod:`certify.identities` decides them.
"""

from __future__ import annotations

from typing import Callable

import casadi as ca
import sympy

from ..hopper.model import LEGS, SIGNS
from .hopper_settings import Setting
from .identities import IdentityClaim as Claim


def _printed_leg(setting: Setting, st: int, sp: int) -> ca.SX:
    """The printed leg-height form: ``z + st l theta + sp d phi`` (small) or
    ``z + st l sin(theta) + sp d sin(phi)`` (the printed middle form, exact kinematics)."""
    m = setting.model
    th, ph = m.s("theta"), m.s("phi")
    if m.kinematics == "exact":
        th, ph = ca.sin(th), ca.sin(ph)
    return m.s("z") + st * m.par("l") * th + sp * m.par("d") * ph


_PRINTED_TABLE = {"l1": (-1, -1), "l2": (1, -1), "r1": (1, -1), "r2": (1, 1)}


def _table_r1(s: Setting) -> tuple[ca.SX, ca.SX]:
    return _printed_leg(s, *_PRINTED_TABLE["r1"]), s.model.leg_height("r1")


def _table_others(s: Setting) -> tuple[ca.SX, ca.SX]:
    legs = ("l1", "l2", "r2")
    return (ca.vertcat(*[_printed_leg(s, *_PRINTED_TABLE[g]) for g in legs]),
            ca.vertcat(*[s.model.leg_height(g) for g in legs]))


def _alloc_sum(s: Setting, weight: Callable[[str], float]) -> ca.SX:
    return sum((weight(g) * s.law[LEGS.index(g)] for g in LEGS if g in s.contact), ca.SX(0))


def _eq12_force(s: Setting) -> tuple[ca.SX, ca.SX]:
    return _alloc_sum(s, lambda g: 1.0), s.u_parts()["u_LC"]


def _eq12_pitch(s: Setting) -> tuple[ca.SX, ca.SX]:
    return _alloc_sum(s, lambda g: float(SIGNS[g][0])), s.u_parts()["u_T1"]


def _eq12_roll(s: Setting) -> tuple[ca.SX, ca.SX]:
    return _alloc_sum(s, lambda g: float(SIGNS[g][1])), s.u_parts()["u_T2"]


def _eq12_span(s: Setting) -> tuple[sympy.Matrix, tuple[str, ...]]:
    """``[1; s_theta l; s_phi d]``, one column per leg in contact, and its parameters."""
    legs = [g for g in LEGS if g in s.contact]
    l_, d_ = sympy.Symbol("l"), sympy.Symbol("d")
    a = sympy.Matrix([[1] * len(legs), [SIGNS[g][0] * l_ for g in legs],
                      [SIGNS[g][1] * d_ for g in legs]]) if legs else sympy.zeros(3, 0)
    return a, ("l", "d")


def _lk_m(s: Setting) -> ca.SX:
    return s.par("l") * s.par("k") / s.par("M")


def _eq14(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    return s.dot(m.V1()), m.V_T1() * s.dot(m.V_T1()) + m.V_T2() * s.dot(m.V_T2())


def _eq15_16(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    im = s.par("I") / s.par("M")
    return (ca.vertcat(s.dot(m.V_T1()), s.dot(m.V_T2())),
            ca.vertcat(im * m.s("thetadot") * s.flow[4], im * m.s("phidot") * s.flow[5]))


def _eq17(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    bracket = (s.spring("l") - s.spring("r") + s.actuation("r", False)
               - s.actuation("l", False))
    return (s.dot_open(m.V_T1() + m.V_T2()),
            _lk_m(s) * bracket * m.s("thetadot") + _lk_m(s) * bracket * m.s("phidot"))


def _eq20(s: Setting) -> tuple[ca.SX, ca.SX]:
    m, u = s.model, s.u_parts()
    base = s.spring("l") - s.spring("r")
    return (s.dot(m.V_T1() + m.V_T2()),
            _lk_m(s) * (base + u["u_T1"]) * m.s("thetadot")
            + _lk_m(s) * (base + u["u_T2"]) * m.s("phidot"))


def _eq22(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    return (s.dot(m.V_T1() + m.V_T2()),
            -_lk_m(s) * s.par("Gamma11") * s.psi_t1 * m.s("thetadot") ** 2
            - _lk_m(s) * s.par("Gamma12") * s.psi_t2 * m.s("phidot") ** 2)


def _eq24(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    return (s.dot(m.V1()),
            -s.par("Gamma11") * m.V_T1() * s.psi_t1 * m.s("thetadot") ** 2
            - s.par("Gamma12") * m.V_T2() * s.psi_t2 * m.s("phidot") ** 2)


def _eq25(s: Setting) -> tuple[ca.SX, ca.SX]:
    return s.dot(s.model.V1()), ca.SX(0)


def _eq27(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    return s.dot(m.V2()), (m.V_LC() - m.V_LC_star()) * s.dot(m.V_LC())


def _eq27b(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    return s.dot(m.V_LC()), (s.flow[3] + s.par("g")) * m.s("zdot")


def _eq29(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    km = s.par("k") / s.par("M")
    return (s.dot_open(m.V_LC()),
            (-km * (s.spring("l") + s.spring("r"))
             + km * (s.actuation("r", False) + s.actuation("l", False))) * m.s("zdot"))


def _eq31(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    km = s.par("k") / s.par("M")
    return (s.dot(m.V_LC()),
            (-km * (s.spring("l") + s.spring("r")) + km * s.u_parts()["u_LC"]) * m.s("zdot"))


def _eq33(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    km = s.par("k") / s.par("M")
    return s.dot(m.V_LC()), -km * s.par("Gamma2") * s.psi_lc * m.s("zdot") ** 2


def _eq34(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    km = s.par("k") / s.par("M")
    return (s.dot(m.V2()), -km * s.par("Gamma2") * (m.V_LC() - m.V_LC_star()) * s.psi_lc
            * m.s("zdot") ** 2)


def _eq34_le(s: Setting) -> tuple[ca.SX, ca.SX]:
    return s.dot(s.model.V2()), ca.SX(0)


def _eq35_v1(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    return ca.jacobian(m.V1(), m.x[1:3]).T, ca.SX.zeros(2)


def _eq35_rest(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    acc = ca.substitute(s.flow[4:6], m.x[4:6], ca.SX.zeros(2))
    return acc, ca.SX.zeros(2)


def _eq35_restoring(s: Setting) -> tuple[ca.SX, ca.SX]:
    m = s.model
    acc = ca.substitute(s.flow[4:6], m.x[4:6], ca.SX.zeros(2))
    return m.s("theta") * acc[0] + m.s("phi") * acc[1], ca.SX(0)


_RATES = ("thetadot", "phidot")
_VT0 = "V_T = 0 (thetadot = phidot = 0), as printed: 'when t > t1, (V_T, V_T dot) = (0, 0)'"

PAPER_CLAIMS: tuple[Claim, ...] = (
    Claim("table-r1", "3.1", "zr1 = z + l theta - d phi",
          "printed row vs the model's zr1 = z - l theta + d phi (each sign pair once)",
          "eq", _table_r1, uses_psi=False),
    Claim("table-l1l2r2", "3.1", "zl1 = z - l th - d ph, zl2 = z + l th - d ph, "
          "zr2 = z + l th + d ph", "printed rows vs the model (small: linear form; exact: "
          "the printed 'l sin(theta) + d sin(phi)' form)", "eq", _table_others, uses_psi=False),
    Claim("eq12-force", "12", "xi_r u_r + xi_l u_l = u_LC (eq 32)",
          "sum of u_i over legs in contact, eq 12 allocation, equals u_LC", "eq", _eq12_force),
    Claim("eq12-pitch", "12", "pitch moment of the allocation is l k u_T(1)",
          "sum_i s_theta,i u_i over legs in contact equals u_T1 (torque k l u_T1, sign of "
          "eq 20)", "eq", _eq12_pitch),
    Claim("eq12-roll", "12", "roll moment of the allocation is d k u_T(2)",
          "sum_i s_phi,i u_i over legs in contact equals u_T2", "eq", _eq12_roll),
    Claim("eq12-rank", "12", "the contact legs realise (force, pitch, roll) moments",
          "rank of [1; s_theta l; s_phi d] over the legs in contact is 3", "eq",
          _eq12_force, uses_psi=False, span=_eq12_span, span_rows=("force", "pitch", "roll"),
          span_column="leg"),
    Claim("eq14", "14 (=23)", "V1dot = V_T(1) V_T(1)dot + V_T(2) V_T(2)dot",
          "chain rule along the closed-loop flow", "eq", _eq14),
    Claim("eq15-16", "15-16", "V_T(1)dot = I/M thetadot thetaddot, V_T(2)dot = I/M phidot "
          "phiddot", "chain rule, accelerations of the mode's flow", "eq", _eq15_16),
    Claim("eq17", "17", "V_T dot = lk/M (xi_l(z_l-z_l0) - xi_r(z_r-z_r0) + xi_r u_r - xi_l u_l) "
          "(thetadot + phidot)", "open loop (u free), V_T = V_T1 + V_T2, z_l0 = z0, sums over "
          "the left/right legs in contact; the same bracket for pitch and roll, as printed",
          "eq", _eq17, open_loop=True, uses_psi=False),
    Claim("eq20", "20", "V_T dot = lk/M (xi_l(z_l-z_l0) - xi_r(z_r-z_r0) + u_T) thetadot + "
          "(same) phidot", "closed loop; u_T1 in the pitch term, u_T2 in the roll term",
          "eq", _eq20),
    Claim("eq22", "22", "V_T dot = -lk/M Gamma11 psi(V_T1) thetadot^2 - lk/M Gamma12 "
          "psi(V_T2) phidot^2", "closed loop", "eq", _eq22),
    Claim("eq24", "24", "V1dot = -Gamma11 V_T1 psi(V_T1) thetadot^2 - Gamma12 V_T2 psi(V_T2) "
          "phidot^2", "as printed (no lk/M factor, unlike eq 22)", "eq", _eq24),
    Claim("eq25", "25", "V1dot <= 0", "closed loop, in the mode's domain and branch", "le0",
          _eq25),
    Claim("eq27", "27", "V2dot = (V_LC - V_LC*) V_LC dot", "closed loop, V2 of eq 26 with "
          "V_T = V_T1 + V_T2", "eq", _eq27, assume=_RATES, assumption=_VT0),
    Claim("eq27b", "27", "V_LC dot = (zddot + g) zdot", "chain rule", "eq", _eq27b),
    Claim("eq28-29", "28-29", "V_LC dot = (-xi_l k/M (z_l-z_l0) - xi_r k/M (z_r-z_r0) + k/M "
          "(xi_r u_r + xi_l u_l)) zdot", "open loop; garbled 'mu' read as '('",
          "eq", _eq29, open_loop=True, uses_psi=False),
    Claim("eq30-31", "30-31", "V_LC dot = (-xi_l k/M (z_l-z_l0) - xi_r k/M (z_r-z_r0) + k/M "
          "u_LC) zdot", "closed loop, u_LC of eq 32", "eq", _eq31),
    Claim("eq33", "33", "V_LC dot = -k/M Gamma2 psi(V - V_LC*) zdot^2", "closed loop",
          "eq", _eq33),
    Claim("eq34", "34", "V2dot = -k/M Gamma2 (V_LC - V_LC*) psi(V_LC - V_LC*) zdot^2",
          "closed loop; psi is the law's psi(V - V_LC*) (equal when V_T = 0)", "eq", _eq34,
          assume=_RATES, assumption=_VT0),
    Claim("eq34-le", "34", "V2dot <= 0", "closed loop, in the mode's domain and branch",
          "le0", _eq34_le, assume=_RATES, assumption=_VT0),
    Claim("eq35-V1", "35", "theta -> 0 (from V1 -> 0)",
          "dV1/dtheta = dV1/dphi = 0: V1 holds only rates ('holds' means V1 -> 0 says "
          "nothing about theta, phi)", "eq", _eq35_v1, uses_psi=False),
    Claim("eq35-rest", "35", "theta -> 0 (angles driven to 0)",
          "thetaddot = phiddot = 0 whenever thetadot = phidot = 0 ('holds' means every "
          "tilted rest state is a transverse equilibrium: theta is not driven)", "eq",
          _eq35_rest, at_rest=_RATES),
    Claim("eq35-restoring", "35", "theta -> 0 (angles pulled back at rest)",
          "theta thetaddot + phi phiddot <= 0 whenever thetadot = phidot = 0 (the "
          "transverse acceleration never points away from theta = phi = 0 at rest)", "le0",
          _eq35_restoring, at_rest=_RATES),
)


__all__ = ["PAPER_CLAIMS"]
