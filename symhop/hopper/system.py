"""The hopper assembled as a :class:`~symhop.hybrid.HybridSystem`.

Modes are (contact set, branch) pairs: 16 contact subsets, times ``2**n`` branches for
a law with ``n`` switches, or the branches the law declares per contact set
(:func:`~symhop.hopper.law.branches_of`: a saturation splits only the modes where it
acts).  Guards, all in the falling-through-zero convention:

* touchdown of leg ``i`` (in the air): ``g = z_i - z0`` (its actuator is at rest);
* lift-off of leg ``i`` (in contact): ``g = c_i = z0 + u_i(x) - z_i`` with the
  mode's feedback substituted;
* a switch of the law: ``g = b * sigma(x)`` for branch ``b``.

Constraints stop a run when the physics leaves the model's validity: the body
below the ground, a leg compressed past ``c_max``, an actuator past its stroke.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import casadi as ca
import numpy as np

from ..hybrid import Constraint, Guard, HybridSystem, Mode
from .law import Controller, acting_switches, branches_of, switch_functions_of
from .law_none import NoController
from .model import (
    INPUT_NAMES,
    LEGS,
    STATE_NAMES,
    Contact,
    HopperModel,
    all_contacts,
    contact_name,
    mode_label,
)
from .params import PARAM_NAMES, HopperParams


def mode_name(contact: Contact, branch: tuple[int, ...], switch_names: tuple[str, ...],
              acting: tuple[int, ...] | None = None) -> str:
    """``contact`` then ``|name+`` / ``|name-`` for each switch acting there (all of them
    unless ``acting`` lists their indices)."""
    name = contact_name(contact)
    for j, (s, b) in enumerate(zip(switch_names, branch)):
        if acting is None or j in acting:
            name += f"|{s}{'+' if b > 0 else '-'}"
    return name


@dataclass(frozen=True)
class _Branching:
    """The modes a law's switches make: per contact set its branches and the indices of
    the switches acting there (:mod:`symhop.hopper.law`)."""

    controller: Controller
    switch_names: tuple[str, ...]
    branches: dict[Contact, tuple[tuple[int, ...], ...]]
    acting: dict[Contact, tuple[int, ...]]

    @classmethod
    def of(cls, controller: Controller, model: HopperModel) -> "_Branching":
        names = tuple(s.name for s in controller.switches(model))
        branches = {c: branches_of(controller, model, c) for c in all_contacts()}
        return cls(controller, names, branches,
                   {c: acting_switches(b, len(names)) for c, b in branches.items()})

    @property
    def per_contact(self) -> bool:
        """Some switch acts in some contact sets only (e.g. a leg's stroke saturation)."""
        return any(len(a) != len(self.switch_names) for a in self.acting.values())

    def name(self, contact: Contact, branch: tuple[int, ...]) -> str:
        label = getattr(self.controller, "branch_label", None)
        if label is not None:
            return contact_name(contact) + str(label(contact, branch))
        return mode_name(contact, branch, self.switch_names, self.acting[contact])

    def entry(self, contact: Contact, branch: tuple[int, ...]) -> tuple[int, ...]:
        """The branch a contact change into ``contact`` carries ``branch`` to: each switch
        keeps its value; one not acting in ``contact`` takes its only value there.  A
        switch that starts acting keeps the value it had where it did not act (the law's
        rest branch); if the state lies beyond it, that switch's guard is already past
        zero in the new mode and the engine takes it at the same instant (a cascade), so
        no time is spent outside a domain.  That is exact only if the modes the cascade
        passes through fire no other row: the law must make its commands continuous
        across the contact change and its branches agree there (``symhop-sat``: the ramps
        vanish at the touching leg, ``docs/certifiable-laws.md``); a command that jumps makes
        carried branches wrong and their constraint rows fire spuriously."""
        only = self.branches[contact][0]
        out = tuple(b if j in self.acting[contact] else only[j] for j, b in enumerate(branch))
        if out not in self.branches[contact]:
            raise ValueError(f"law {self.controller.name!r}: branch {out} carried into "
                             f"{contact_name(contact)} is not one of its branches")
        return out


@dataclass(frozen=True)
class Hopper:
    """The hopper: parameters, controller, symbolic model and hybrid system."""

    params: HopperParams
    controller: Controller
    model: HopperModel
    system: HybridSystem

    def contact(self, mode_index: int) -> Contact:
        return self.system.modes[mode_index].contact

    def label(self, mode_index: int) -> int:
        """The paper's selector label (1-8; 9-16 for unnamed subsets) of a mode."""
        return self.system.modes[mode_index].label

    def initial_state(self, height: float, theta0: float = 0.0, phi0: float = 0.0,
                      zdot0: float = 0.0) -> np.ndarray:
        return np.array([height, theta0, phi0, zdot0, 0.0, 0.0])

    def energy_function(self, mode_index: int) -> ca.Function:
        """Mechanical energy ``E(x, p)`` [J] of a mode, its feedback substituted."""
        return cast(ca.Function, self.system.modes[mode_index].energy)

    def energy(self, x: np.ndarray, modes: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        """Mechanical energy of each sample of a trajectory."""
        p = self.system.params if p is None else p
        out = np.empty(len(modes))
        for m in np.unique(modes):
            idx = np.flatnonzero(modes == m)
            f = self.energy_function(int(m)).map(idx.size)
            out[idx] = np.asarray(f(x[idx].T, p)).ravel()
        return out


def _switch_rows(br: _Branching, model: HopperModel, contact: Contact,
                 branch: tuple[int, ...], fid: str, name: str) -> tuple[list, list]:
    """The domain rows ``b_j sigma_j >= 0`` of the switches acting in the mode and its
    guards to the modes with one of them flipped (none to a branch the law does not have)."""
    x, p = model.x, model.p
    functions = switch_functions_of(br.controller, model, contact, branch)
    domain, guards = [], []
    for j in br.acting[contact]:
        sw = br.switch_names[j]
        g = branch[j] * functions[sw]
        flipped = tuple(-b if i == j else b for i, b in enumerate(branch))
        domain.append(ca.Function(f"{fid}_sw_{sw}", [x, p], [g]))
        if flipped in br.branches[contact]:
            guards.append(Guard(f"{name}:switch:{sw}", name, br.name(contact, flipped),
                                ca.Function(f"{fid}_swg_{sw}", [x, p], [g]), f"switch:{sw}"))
    return domain, guards


def build_hopper(params: HopperParams | None = None, controller: Controller | None = None,
                 kinematics: str = "small") -> Hopper:
    """Build the closed-loop hopper as a hybrid system (one mode per contact set and
    branch of that set, :class:`_Branching`)."""
    params = HopperParams() if params is None else params
    law_of: Controller = NoController() if controller is None else controller
    model = HopperModel(kinematics)
    x, u, p = model.x, model.u, model.p
    br = _Branching.of(law_of, model)
    active = not isinstance(law_of, NoController)
    modes: list[Mode] = []
    guards: list[Guard] = []
    pairs = [(c, b) for c in all_contacts() for b in br.branches[c]]
    for index, (contact, branch) in enumerate(pairs):
        name = br.name(contact, branch)
        fid = f"mode{index}"  # CasADi function names must be identifiers
        law = law_of.law(model, contact, branch)
        feedback = ca.Function(f"{fid}_u", [x, p], [law], ["x", "p"], ["u"])
        flow = ca.Function(f"{fid}_f", [x, u, p], [model.flow(contact)], ["x", "u", "p"], ["xdot"])
        leg_guards: list[Guard] = []
        domain, constraints = [], [
            Constraint("body_above_ground", ca.Function("zpos", [x, p], [model.s("z")]),
                       "the body went below the ground (z <= 0)")]
        for leg in LEGS:
            c = model.compression(leg, law)
            if leg in contact:
                domain.append(ca.Function(f"{fid}_in_{leg}", [x, p], [c]))
                after = contact - {leg}
                leg_guards.append(Guard(f"{name}:liftoff:{leg}", name,
                                        br.name(after, br.entry(after, branch)),
                                        ca.Function(f"{fid}_lo_{leg}", [x, p], [c]),
                                        f"liftoff:{leg}"))
                constraints.append(Constraint(
                    f"compression_{leg}",
                    ca.Function(f"{fid}_cmax_{leg}", [x, p], [model.par("c_max") - c]),
                    f"leg {leg} compressed past c_max (the spring bottoms out)"))
                if active:
                    ui = law[LEGS.index(leg)]
                    for sgn, word in ((1, "upper"), (-1, "lower")):
                        constraints.append(Constraint(
                            f"stroke_{word}_{leg}",
                            ca.Function(f"{fid}_st{word}_{leg}", [x, p],
                                        [model.par("u_max") - sgn * ui]),
                            f"actuator {leg} commanded past its stroke abs(u) <= u_max"))
            else:
                domain.append(ca.Function(f"{fid}_out_{leg}", [x, p], [-c]))
                after = contact | {leg}
                leg_guards.append(Guard(f"{name}:touchdown:{leg}", name,
                                        br.name(after, br.entry(after, branch)),
                                        ca.Function(f"{fid}_td_{leg}", [x, p], [-c]),
                                        f"touchdown:{leg}"))
        rows, switch_guards = _switch_rows(br, model, contact, branch, fid, name)
        domain += rows
        # The engine takes a bag's rows in this order.  A switch acting only where its leg
        # is down has no guard after that leg's lift-off, so in a bag with both its row
        # must come first; laws with global switches keep the historical order.
        guards += switch_guards + leg_guards if br.per_contact else leg_guards + switch_guards
        energy = ca.Function(f"{fid}_E", [x, p], [model.energy(contact, law)], ["x", "p"], ["E"])
        modes.append(Mode(name, flow, tuple(domain), feedback, tuple(constraints),
                          energy=energy, contact=contact, branch=branch,
                          label=mode_label(contact)))
    system = HybridSystem(
        f"hopper_{law_of.name}_{kinematics}", STATE_NAMES, INPUT_NAMES, PARAM_NAMES,
        tuple(modes), tuple(guards), params.vector(), contact_names=LEGS,
    )
    return Hopper(params, law_of, model, system)
