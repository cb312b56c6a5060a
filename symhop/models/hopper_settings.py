"""The settings of the exact audit of the paper's printed identities on the hopper.

A setting of the audit is one contact mode (which legs are compressed, 16 of them) and
one branch of ``psi`` of the literal paper law.  A :class:`Setting` holds the law, its
closed-loop flow, and the region (the branch's defining inequalities and the mode's
domain, each ``>= 0``) in which a claim is decided.  The claims
(:mod:`symhop.models.hopper_printed`) read a setting, and
:func:`symhop.models.hopper_identities.identity_problem` pairs claims and settings for
:mod:`certify.identities`.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

import casadi as ca
import numpy as np

from ..hopper.controllers import PSI_CHOICES, PaperController
from ..hopper.model import (
    INPUT_NAMES,
    LEGS,
    STATE_NAMES,
    Contact,
    HopperModel,
    contact_name,
    mode_label,
)
from ..hopper.params import PARAM_NAMES, HopperParams
from .identities import Variables


@dataclass(frozen=True)
class Branch:
    """Values of ``(psi(V - V_LC*), psi(V_T1), psi(V_T2))``: ``"+1"``, ``"-1"`` or ``"lin"``
    (the linear part ``s / width`` of the saturation)."""

    psi: str
    lc: str
    t1: str = "+1"
    t2: str = "+1"

    @property
    def name(self) -> str:
        if self.psi == "sign":
            return f"psi={self.lc}"
        return f"psi={self.lc},{self.t1},{self.t2}"


def branches(psi: str) -> tuple[Branch, ...]:
    """The branches of ``psi``: sign -> ``psi(V - V*) = +-1`` (``psi(V_T) rate`` equals the
    rate exactly, no branch); sat -> ``{+1, -1, lin}`` for the energy error times
    ``{+1, lin}`` for each transverse energy (``V_T >= 0``: no ``-1`` branch)."""
    if psi not in PSI_CHOICES:
        raise ValueError(f"psi must be one of {', '.join(PSI_CHOICES)}, got {psi!r}")
    if psi == "sign":
        return (Branch("sign", "+1"), Branch("sign", "-1"))
    return tuple(Branch("sat", a, b, c) for a, b, c in product(("+1", "-1", "lin"),
                                                                ("+1", "lin"), ("+1", "lin")))


def _psi_value(kind: str, s: ca.SX, width: ca.SX) -> tuple[ca.SX, list[ca.SX]]:
    """The value of ``psi(s)`` in a branch and the inequalities ``>= 0`` defining it."""
    if kind == "lin":
        return s / width, [width - s, width + s]
    sign = 1.0 if kind == "+1" else -1.0
    return ca.SX(sign), [sign * s - width]


def _samples(n: int, values: tuple[float, ...], seed: int) -> np.ndarray:
    """Candidate states (rows: the 6 states, then the 4 inputs).

    A third broad (heights up to 5 m, angles up to 0.8 rad, speeds up to 12 m/s, rates up
    to 8 rad/s), a third near the rest length (where the stance domains are), and a third
    on shells of the energy error ``V - V_LC*`` (``zdot`` solved for a target error in
    ``[-2, 2]`` J/kg), where the psi branches meet and ``V_LC - V_LC*`` changes sign."""
    params = HopperParams(**dict(zip(PARAM_NAMES, values)))
    rng = np.random.default_rng(seed)
    k = n // 3
    z = np.concatenate([rng.uniform(0.0, 5.0, k), rng.uniform(0.2, 0.8, n - k)])
    small = np.where(rng.random(n) < 0.3, 0.1, 1.0)
    ang = rng.uniform(-0.8, 0.8, (2, n)) * small
    rates = rng.uniform(-8, 8, (2, n)) * np.where(rng.random(n) < 0.3, 0.05, 1.0)
    rates[:, rng.random(n) < 0.15] = 0.0
    zd = rng.uniform(-12, 12, n)
    shell = np.arange(n) >= n - k
    v_t = params.I / (2 * params.M) * (rates[0] ** 2 + rates[1] ** 2)
    target = rng.uniform(-2, 2, n) + params.v_lc_star - params.g * z - v_t
    ok = shell & (target > 0)
    zd[ok] = np.sign(rng.uniform(-1, 1, ok.sum())) * np.sqrt(2 * target[ok])
    u = rng.uniform(-params.u_max, params.u_max, (4, n))
    return np.vstack([z, ang, zd, rates, u])


def _cost(pts: np.ndarray, values: tuple[float, ...]) -> np.ndarray:
    """Plausible states first: near the rest length, small angles and rates."""
    z0 = values[PARAM_NAMES.index("z0")]
    return (np.abs(pts[0] - z0) + np.abs(pts[1]) + np.abs(pts[2])
            + np.abs(pts[3]) / 10 + (np.abs(pts[4]) + np.abs(pts[5])) / 5)


def variables(model: HopperModel) -> Variables:
    """The hopper's states, inputs and parameters as the audit's variables."""
    return Variables(model.x, model.u, model.p, STATE_NAMES, INPUT_NAMES, PARAM_NAMES,
                     tuple(float(v) for v in HopperParams().vector()), _samples, _cost)


@dataclass(frozen=True, eq=False)
class Setting:
    """One (contact mode, psi branch) of the literal paper law, as CasADi expressions."""

    model: HopperModel
    contact: Contact
    branch: Branch
    psi_lc: ca.SX
    psi_t1: ca.SX
    psi_t2: ca.SX
    region: tuple[ca.SX, ...]  # branch and mode domain, each ``>= 0``
    law: ca.SX
    flow: ca.SX  # closed loop F(x, p)
    open_flow: ca.SX  # f(x, u, p), air legs' u = 0
    variables: Variables

    @property
    def mode_name(self) -> str:
        return contact_name(self.contact)

    @property
    def mode_label(self) -> int:
        return mode_label(self.contact)

    @property
    def branch_name(self) -> str:
        return self.branch.name

    @property
    def n_known(self) -> int:
        """The branch's defining polynomials (each ``>= 0``), which sign proofs may use:
        the region without the mode's domain (its last four entries, the compressions)."""
        return len(self.region) - len(LEGS)

    def dot(self, expr: ca.SX) -> ca.SX:
        """Time derivative along the closed-loop flow (CasADi AD)."""
        return ca.jacobian(expr, self.model.x) @ self.flow

    def dot_open(self, expr: ca.SX) -> ca.SX:
        """Time derivative along the open-loop flow, ``u`` free."""
        return ca.jacobian(expr, self.model.x) @ self.open_flow

    def par(self, name: str) -> ca.SX:
        return self.model.par(name)

    def s(self, name: str) -> ca.SX:
        return self.model.s(name)

    def spring(self, side: str) -> ca.SX:
        """``xi_side (z_side - z0)`` for four legs: ``sum (z_i - z0)`` over ``side`` legs in
        contact (the paper's ``z_l0`` read as the rest length ``z0``)."""
        return sum((self.model.leg_height(g) - self.par("z0") for g in LEGS
                    if g[0] == side and g in self.contact), ca.SX(0))

    def actuation(self, side: str, closed: bool) -> ca.SX:
        """``xi_side u_side``: sum of ``u_i`` over ``side`` legs in contact."""
        u = self.law if closed else self.model.u
        return sum((u[LEGS.index(g)] for g in LEGS if g[0] == side and g in self.contact),
                   ca.SX(0))

    def u_parts(self) -> dict[str, ca.SX]:
        """``u_T1, u_T2, u_LC`` of eqs 21 and 32 (as :class:`PaperController` reads them)."""
        m = self.model
        s_l, s_r = self.spring("l"), self.spring("r")
        return {
            "u_T1": -self.par("Gamma11") * self.psi_t1 * m.s("thetadot") - s_l + s_r,
            "u_T2": -self.par("Gamma12") * self.psi_t2 * m.s("phidot") - s_l + s_r,
            "u_LC": -self.par("Gamma2") * self.psi_lc * m.s("zdot") + s_l + s_r,
        }


def make_setting(model: HopperModel, contact: Contact, branch: Branch) -> Setting:
    """The literal paper law of ``model`` in contact mode ``contact`` (the compressed legs)
    and psi branch ``branch``: its closed- and open-loop flows and its region, the
    branch's defining inequalities followed by the mode's domain (each ``>= 0``)."""
    m = model
    s = m.V() - m.V_LC_star()
    region: list[ca.SX] = []
    if branch.psi == "sign":
        psi_lc, reg = _psi_value(branch.lc, s, ca.SX(0))
        psi_t1 = psi_t2 = ca.SX(1.0)
        region += reg
    else:
        psi_lc, reg = _psi_value(branch.lc, s, m.par("psi_width"))
        region += reg
        psi_t1, reg1 = _psi_value(branch.t1, m.V_T1(), m.par("psi_width_T"))
        psi_t2, reg2 = _psi_value(branch.t2, m.V_T2(), m.par("psi_width_T"))
        region += reg1 + reg2
    law = PaperController(psi=branch.psi).law_with_psi(m, contact, psi_lc, psi_t1, psi_t2)
    for leg in LEGS:  # the mode's domain: legs of ``contact`` compressed, others not
        c = m.compression(leg, law)
        region.append(c if leg in contact else -c)
    flow = ca.substitute(m.flow(contact), m.u, law)
    air = ca.vertcat(*[m.u_of(g) if g in contact else 0 for g in LEGS])
    open_flow = ca.substitute(m.flow(contact), m.u, air)
    return Setting(m, contact, branch, psi_lc, psi_t1, psi_t2, tuple(region), law, flow,
                   open_flow, variables(m))


__all__ = ["Branch", "Setting", "branches", "make_setting", "variables"]
