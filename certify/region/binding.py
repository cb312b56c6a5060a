"""Bind a region proof to the exact closed loop it is about.

A region problem carries the CasADi functions it is proven with, extracted from the
very model object the user gave (:func:`hopper_loop`, :func:`vdp_loop`): each mode's
flow and feedback law (every gain is inside the feedback's expression), each contact
guard, and the parameter doubles.  The enclosures are computed from these functions
and nothing else, so no law is ever rebuilt from its name.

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

__all__ = ["BindingError", "HopperLoop", "digest", "hopper_loop", "origin_of", "rebuild",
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
class HopperLoop:
    """The hopper's closed loop as the region proof uses it: per contact set its flow
    ``f(x, u, p)`` and feedback ``u = k(x, p)``, per contact set and leg the guard
    ``g(x, p)`` of that leg's contact change (lift-off ``c_i`` in contact, touchdown
    ``z_i - z0`` in the air), all serialised; the parameters; the kinematics of the
    library's :class:`~symhop.hopper.model.HopperModel` whose flows they are."""

    kinematics: str
    functions: tuple[tuple[str, str], ...]  # (key, CasADi serialisation), sorted by key
    params: tuple[float, ...]

    TAG = "symhop.region.hopper-loop/1"

    @cached_property
    def digest(self) -> str:
        return digest(f"{self.TAG} {self.kinematics}", self.functions, self.params)

    def function(self, key: str) -> ca.Function:
        return ca.Function.deserialize(dict(self.functions)[key])

    def flow(self, contact: frozenset) -> ca.Function:
        return self.function("flow:" + _contact_key(contact))

    def law(self, contact: frozenset) -> ca.Function:
        return self.function("law:" + _contact_key(contact))

    def guard(self, contact: frozenset, leg: str) -> ca.Function:
        return self.function(f"guard:{_contact_key(contact)}:{leg}")


def hopper_loop(hopper: Any) -> HopperLoop:
    """The closed loop of the :class:`~symhop.hopper.system.Hopper` ``hopper`` (its
    system's own functions and parameter doubles); :class:`BindingError` when it is not
    one the region proof covers.

    The proof's contact-jump formula (:meth:`.contacts.HopperTapes.jump`) is the
    difference of the library model's flows, so each mode's flow must be exactly the
    library :class:`~symhop.hopper.model.HopperModel`'s (compared by serialisation);
    the law is the user's, read from each mode's feedback function."""
    from symhop.hopper.model import LEGS, HopperModel

    model, system = hopper.model, hopper.system
    if type(model) is not HopperModel:
        raise BindingError("--certify-region: the hopper's model must be the library's "
                           f"HopperModel (its contact physics is the proof's), not "
                           f"{type(model).__name__}")
    x, u, p = model.x, model.u, model.p
    funcs: dict[str, str] = {}
    by_name = {m.name: m for m in system.modes}
    for mode in system.modes:
        if mode.branch:
            raise BindingError(f"--certify-region: mode {mode.name!r} is a branch of a law "
                               "switch; the proof supports laws without switches")
        key = _contact_key(mode.contact)
        if "flow:" + key in funcs:
            raise BindingError(f"--certify-region: two modes have the contact set {key}")
        ref = ca.Function(mode.flow.name(), [x, u, p], [model.flow(mode.contact)],
                          ["x", "u", "p"], ["xdot"])
        if mode.flow.serialize() != ref.serialize():
            raise BindingError(f"--certify-region: mode {mode.name!r}'s flow is not the "
                               "hopper model's (the proof's contact physics)")
        if mode.feedback is None:
            raise BindingError(f"--certify-region: mode {mode.name!r} has no feedback law")
        funcs["flow:" + key] = mode.flow.serialize()
        funcs["law:" + key] = mode.feedback.serialize()
        guards = {g.event: g for g in system.guards_from(mode.name)}
        for leg in LEGS:
            event = f"liftoff:{leg}" if leg in mode.contact else f"touchdown:{leg}"
            g = guards.get(event)
            target = by_name.get(g.target) if g is not None else None
            if g is None or g.reset is not None or target is None or (
                    target.contact != mode.contact ^ {leg}):
                raise BindingError(f"--certify-region: mode {mode.name!r} needs one guard "
                                   f"{event!r} into the mode with leg {leg} flipped and no "
                                   "reset")
            funcs[f"guard:{key}:{leg}"] = g.function.serialize()
    if len(system.modes) != 2 ** len(LEGS):
        raise BindingError(f"--certify-region: the hopper needs one mode per contact set "
                           f"({2 ** len(LEGS)}), it has {len(system.modes)}")
    return HopperLoop(model.kinematics, tuple(sorted(funcs.items())),
                      tuple(float(v) for v in system.params))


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
    from symhop.models.registry import REGISTRY
    from symhop.models.spec import ModelError

    if set(origin) != {"model", "controller", "target", "options", "overrides"}:
        raise BindingError(f"the origin's fields {sorted(origin)} are not model, controller, "
                           "target, options, overrides")
    target = origin["target"]
    if not isinstance(target, str):
        raise BindingError(f"the origin's target must be a string, got {target!r}")
    if target not in set(REGISTRY.values()) and not trust_model:
        raise BindingError(f"its model {target!r} is code outside the model registry; "
                           "verification imports code a file names only when asked: "
                           "`symhop verify --trust-model` if you trust that file")
    try:
        spec = load_model(target, dict(origin["options"]),
                          {k: float(v) for k, v in dict(origin["overrides"]).items()})
    except ModelError as exc:
        raise BindingError(f"its model cannot be rebuilt: {exc}") from None
    if json.loads(origin_of(spec)) != dict(origin):
        raise BindingError(f"its origin rebuilds {origin_of(spec)}, not {json.dumps(origin)}")
    return spec
