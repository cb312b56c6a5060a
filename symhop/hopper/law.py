"""The interface of a hopper control law: :class:`Controller` and its :class:`Switch`.

A controller gives, for a contact set and a *branch*, the actuator displacements
``u(x, p)`` as a CasADi expression.  A branch fixes the value of each discontinuous
switch of the law (``psi = sign`` of something): the hybrid system gets one mode per
(contact set, branch), and the switching surface becomes a guard, so no ``sign()``
is ever integrated.  Continuous kinks stay in the flow unless the law splits them too.

A law may split some contact modes only (a saturation acts only where its leg is down):
the optional methods ``branches(model, contact)`` (the branches of that contact set's
modes, over all of ``switches``; default: every combination), ``switch_functions(model,
contact, branch)`` (the functions of the switches *acting* in that mode, by name; a
switch acts in a contact set when its branches take both values there; default: the
global ``Switch.function``) and ``branch_label(contact, branch)`` (the mode-name suffix;
default ``|name+`` / ``|name-`` for each acting switch).  :func:`branches_of`,
:func:`acting_switches` and :func:`switch_functions_of` read them with those defaults, so
a law without them builds exactly as before.

Actuators of legs in the air are at rest (``u_i = 0``): the paper's eq 12 only fixes
``xi_i u_i``, which leaves ``u_i`` free in flight, and rest is what a real actuator
does between hops.

Each law is one module of this package (``law_none``, ``law_paper``, ``ours``) that
imports only this file; :mod:`symhop.hopper.controllers` is their registry.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Protocol

import casadi as ca

from .model import Contact, HopperModel


@dataclass(frozen=True)
class Switch:
    """A discontinuity of a law: the branch is ``+1`` where ``function >= 0``, else ``-1``."""

    name: str
    function: ca.SX


class Controller(Protocol):
    """A feedback law of the hopper: its ``name``, the switching surfaces it adds to the
    modes (``switches``), and the input ``u`` (4 leg actuators) in each contact mode and
    branch of those switches (``law``)."""

    @property
    def name(self) -> str: ...

    def switches(self, model: HopperModel) -> tuple[Switch, ...]: ...

    def law(self, model: HopperModel, contact: Contact, branch: tuple[int, ...]) -> ca.SX: ...


def exact_guess(controller: Controller, model: HopperModel) -> ca.SX | None:
    """``controller``'s condition on ``p`` under which the *passive* guess of the contact
    mode (leg ``i`` down iff ``z0 - z_i > 0``) always lies in that mode's domain, or
    ``None`` when the law proves no such thing.  A law opts in with a method
    ``exact_guess(model)`` whose docstring gives the proof; the C export's
    ``P_mode_select`` then skips the domain check (which evaluates the law) there."""
    method = getattr(controller, "exact_guess", None)
    return None if method is None else method(model)


def branches_of(controller: Controller, model: HopperModel,
                contact: Contact) -> tuple[tuple[int, ...], ...]:
    """The branches of ``contact``'s modes: ``controller.branches(model, contact)`` when
    the law has it, else every ``+-1`` combination of its switches (``+1`` first)."""
    method = getattr(controller, "branches", None)
    if method is not None:
        return tuple(tuple(b) for b in method(model, contact))
    return tuple(product((1, -1), repeat=len(controller.switches(model))))


def acting_switches(branches: tuple[tuple[int, ...], ...], n: int) -> tuple[int, ...]:
    """The indices of the switches that take both values among ``branches`` (``n``
    switches): those that split the contact set's modes and get a domain row and guards."""
    return tuple(j for j in range(n) if len({b[j] for b in branches}) > 1)


def switch_functions_of(controller: Controller, model: HopperModel, contact: Contact,
                        branch: tuple[int, ...]) -> dict[str, ca.SX]:
    """The switch functions ``sigma_j(x, p)`` of the mode (``contact``, ``branch``), by
    switch name: ``controller.switch_functions`` when the law has it (a function may then
    depend on the mode, e.g. a stroke saturation's argument on the angle branch), else the
    global ``Switch.function`` of every switch."""
    method = getattr(controller, "switch_functions", None)
    if method is not None:
        return dict(method(model, contact, branch))
    return {s.name: s.function for s in controller.switches(model)}
