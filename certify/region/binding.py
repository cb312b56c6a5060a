"""Bind a region proof to the exact closed loop it is about.

A region problem carries the CasADi functions it is proven with, extracted from the
very model object the user gave (:func:`contact_loop` for a system with named
unilateral contacts, read against the contact physics its model supplies;
:func:`vdp_loop`): each mode's flow and feedback law (every gain is inside the
feedback's expression), each contact guard, and the parameter doubles.  The enclosures
are computed from these functions and nothing else, so no law is ever rebuilt from its
name.

A certificate records the :func:`digest` of those functions (SHA-256 of their CasADi
serialisations and of the parameters' hex doubles) and a readable origin (the model
loader's target, options and parameter overrides, :func:`origin_of`).  ``symhop
verify`` rebuilds the model from the origin (:func:`rebuild`), extracts its functions
again and requires the same digest before it recomputes any enclosure: a certificate
of one law presented as another's is rejected.  An origin outside the model registry
(a user's model file) is code the file names: verify imports it only with
``--trust-model``, as for SOS certificates.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Iterable, Mapping, Sequence

import casadi as ca

__all__ = ["BindingError", "ContactLoop", "contact_loop", "digest", "origin_of", "rebuild",
           "vdp_loop", "VdpLoop"]


class BindingError(ValueError):
    """A model cannot be bound to a region proof, or a certificate is not its model's."""


def digest(tag: str, functions: Iterable[tuple[str, str]], params: Sequence[float]) -> str:
    """SHA-256 (hex) of ``tag``, the ``(key, serialised CasADi function)`` pairs in the
    order given and the parameters as hex doubles (exact: two values that differ in one
    bit differ here)."""
    h = hashlib.sha256()

    def put(text: str) -> None:
        h.update(text.encode())
        h.update(b"\0")

    put(tag)
    for key, text in functions:
        put(key)
        put(text)
    put(" ".join(float(v).hex() for v in params))
    return h.hexdigest()


def _contact_key(contact: frozenset) -> str:
    return "+".join(sorted(contact)) or "flight"


@dataclass(frozen=True)
class ContactLoop:
    """A closed loop with named unilateral contacts as the region proof uses it: per
    contact set its flow ``f(x, u, p)`` and feedback ``u = k(x, p)``, per contact set and
    contact the guard ``g(x, p)`` of that contact's change (breaking it while in
    contact, making it while not), all serialised; the parameters; the variant of the
    model's physics (:class:`symhop.models.contacts.ContactPhysics`) whose flows they
    are, and the tag its digest starts with."""

    kinematics: str  # the physics' variant
    functions: tuple[tuple[str, str], ...]  # (key, CasADi serialisation), sorted by key
    params: tuple[float, ...]
    tag: str = ""

    @cached_property
    def digest(self) -> str:
        return digest(f"{self.tag} {self.kinematics}", self.functions, self.params)

    def function(self, key: str) -> ca.Function:
        return ca.Function.deserialize(dict(self.functions)[key])

    def flow(self, contact: frozenset) -> ca.Function:
        return self.function("flow:" + _contact_key(contact))

    def law(self, contact: frozenset) -> ca.Function:
        return self.function("law:" + _contact_key(contact))

    def guard(self, contact: frozenset, leg: str) -> ca.Function:
        return self.function(f"guard:{_contact_key(contact)}:{leg}")


def contact_loop(system: Any, physics: Any) -> ContactLoop:
    """The closed loop of the hybrid system ``system`` (its own functions and parameter
    doubles), read against ``physics`` (a :class:`symhop.models.contacts.ContactPhysics`:
    the contacts, their reference flows and guard names); :class:`BindingError` when it
    is not one the region proof covers: one mode per contact set, each without a law
    switch, with the reference flow (compared by serialisation: the proof's jump formula
    is the physics') and a feedback law (the user's), and per contact one guard into the
    mode with that contact flipped, without reset."""
    x, u, p = physics.x, physics.u, physics.p
    contacts, name = tuple(physics.contacts), physics.name
    funcs: dict[str, str] = {}
    by_name = {m.name: m for m in system.modes}
    for mode in system.modes:
        if mode.branch:
            raise BindingError(f"--certify-region: mode {mode.name!r} is a branch of a law "
                               "switch; the proof supports laws without switches")
        key = _contact_key(mode.contact)
        if "flow:" + key in funcs:
            raise BindingError(f"--certify-region: two modes have the contact set {key}")
        ref = ca.Function(mode.flow.name(), [x, u, p], [physics.flow(mode.contact)],
                          ["x", "u", "p"], ["xdot"])
        if mode.flow.serialize() != ref.serialize():
            raise BindingError(f"--certify-region: mode {mode.name!r}'s flow is not the "
                               f"{name} model's (the proof's contact physics)")
        if mode.feedback is None:
            raise BindingError(f"--certify-region: mode {mode.name!r} has no feedback law")
        funcs["flow:" + key] = mode.flow.serialize()
        funcs["law:" + key] = mode.feedback.serialize()
        guards = {g.event: g for g in system.guards_from(mode.name)}
        for leg in contacts:
            event = physics.event(leg, leg in mode.contact)
            g = guards.get(event)
            target = by_name.get(g.target) if g is not None else None
            if g is None or g.reset is not None or target is None or (
                    target.contact != mode.contact ^ {leg}):
                raise BindingError(f"--certify-region: mode {mode.name!r} needs one guard "
                                   f"{event!r} into the mode with leg {leg} flipped and no "
                                   "reset")
            funcs[f"guard:{key}:{leg}"] = g.function.serialize()
        bound = {physics.event(leg, leg in mode.contact) for leg in contacts}
        extra = sorted(g.name for g in system.guards_from(mode.name) if g.event not in bound)
        if extra:  # a guard the proof does not follow would change the map unseen
            raise BindingError(f"--certify-region: mode {mode.name!r} has guards beyond its "
                               f"contacts' touchdowns and lift-offs ({', '.join(extra)}); "
                               "the proof covers only those")
        # the rest of the mode is bound too, so the digest names the whole system
        for i, h in enumerate(mode.domain):
            funcs[f"domain:{key}:{i}"] = h.serialize()
        for c in mode.constraints:
            funcs[f"constraint:{key}:{c.name}"] = c.function.serialize()
    if len(system.modes) != 2 ** len(contacts):
        raise BindingError(f"--certify-region: the {name} needs one mode per contact set "
                           f"({2 ** len(contacts)}), it has {len(system.modes)}")
    return ContactLoop(physics.variant, tuple(sorted(funcs.items())),
                       tuple(float(v) for v in system.params), physics.tag)


@dataclass(frozen=True)
class VdpLoop:
    """A one-mode planar system ``x' = f(x, p)`` with one parameter (Van der Pol)."""

    flow: str  # serialised f(x, u, p), u of size 0
    params: tuple[float, ...]

    TAG = "symhop.region.planar-loop/1"

    @cached_property
    def digest(self) -> str:
        return digest(self.TAG, [("flow", self.flow)], self.params)


def vdp_loop(system: Any) -> VdpLoop:
    """The flow and parameters of a one-mode system with two states and one parameter
    (the region proof's Van der Pol problem), from the system itself."""
    if (system.nx, system.npar, system.nu, len(system.modes), len(system.guards)) != (
            2, 1, 0, 1, 0):
        raise BindingError("--certify-region: van_der_pol must have 2 states, 1 parameter, "
                           "no input, one mode and no guards")
    mode = system.modes[0]
    if mode.feedback is not None:
        raise BindingError("--certify-region: van_der_pol has no feedback law")
    return VdpLoop(mode.flow.serialize(), tuple(float(v) for v in system.params))


def origin_of(spec: Any) -> str:
    """The readable origin of ``spec`` (canonical JSON): model name, loader target,
    options and parameter overrides, enough for :func:`rebuild`."""
    src = spec.source
    if src is None:
        raise BindingError(f"model {spec.name!r} was not loaded by reference "
                           "(symhop.models.load_model): a certificate could not name it")
    return json.dumps({"model": spec.name, "controller": spec.controller,
                       "target": src.target, "options": dict(src.options),
                       "overrides": dict(src.overrides)}, sort_keys=True)


def rebuild(origin: Mapping[str, Any], trust_model: bool = False) -> Any:
    """The model spec ``origin`` names (:func:`origin_of`).  A target outside the model
    registry is imported only with ``trust_model`` (``symhop verify --trust-model``)."""
    from symhop.models import load_model
    from symhop.models.registry import check_trusted
    from symhop.models.spec import ModelError

    if set(origin) != {"model", "controller", "target", "options", "overrides"}:
        raise BindingError(f"the origin's fields {sorted(origin)} are not model, controller, "
                           "target, options, overrides")
    target = origin["target"]
    if not isinstance(target, str):
        raise BindingError(f"the origin's target must be a string, got {target!r}")
    try:
        check_trusted(target, trust_model)
    except ModelError as exc:
        raise BindingError(str(exc)) from None
    try:
        spec = load_model(target, dict(origin["options"]),
                          {k: float(v) for k, v in dict(origin["overrides"]).items()})
    except ModelError as exc:
        raise BindingError(f"its model cannot be rebuilt: {exc}") from None
    if json.loads(origin_of(spec)) != dict(origin):
        raise BindingError(f"its origin rebuilds {origin_of(spec)}, not {json.dumps(origin)}")
    return spec
