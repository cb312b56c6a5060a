"""Bind a certificate to its model: rebuild what the file claims to be about, and compare.

The ``origin`` of a certificate names the model and everything that selects its
variant (the model's own naming: a loader target and options, or the hopper's
controller, psi and kinematics; every parameter; the run's modes, cone, sublevel and
templates).  :func:`regenerate` rebuilds from that alone the
polynomial system, the Lyapunov functions and the list of claims, with the code that
wrote the certificate; :func:`compare` lists every difference, one message each.
Order does not matter (modes, guards, named sets and claims are compared by name);
content does, down to each exact coefficient.
"""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Any, Callable, Mapping, Sequence

from ..claims.conditions import Condition
from ..hybrid.system import PolyGuard, PolyMode, PolySystem
from ..poly.polynomial import Poly

#: what :func:`regenerate` rebuilds: the system, its functions, its claims, and where
#: the certifier searched counterexamples (``None``: the default boxes)
Regenerated = tuple[PolySystem, dict[str, dict[str, Poly]], list[Condition], Any]


def regenerate(origin: Mapping[str, Any], trust_model: bool = False) -> Regenerated:
    """What ``origin`` names, built again (:func:`certify.sos.models.claims.regenerate`;
    cached: models are pure)."""
    return _cached(json.dumps(origin, sort_keys=True), trust_model)


@lru_cache(maxsize=8)
def _cached(origin_json: str, trust_model: bool) -> Regenerated:
    # frozen results (PolySystem, Poly, Condition), so sharing them is safe; the lists
    # and dicts are copied by the callers that keep them
    from ..models.claims import regenerate as rebuild

    return rebuild(json.loads(origin_json), trust_model)


def _named(names: tuple[str, ...], polys: tuple[Poly, ...]) -> dict[str, Poly]:
    return dict(zip(names, polys))


def _compare_named(what: str, mode: str, got: dict[str, Poly], ref: dict[str, Poly]
                   ) -> list[str]:
    out = [f"mode {mode!r}: the model's {what} {n!r} is missing" for n in ref if n not in got]
    out += [f"mode {mode!r}: {what} {n!r} is not in the model" for n in got if n not in ref]
    out += [f"mode {mode!r}: {what} {n!r} differs from the model's" for n in got
            if n in ref and got[n] != ref[n]]
    return out


def _compare_mode(got: PolyMode, ref: PolyMode) -> list[str]:
    out = [f"mode {got.name!r}: flow component {k} differs from the model's"
           for k, (a, b) in enumerate(zip(got.flow, ref.flow)) if a != b]
    out += _compare_named("domain set", got.name, _named(got.domain_names, got.domain),
                          _named(ref.domain_names, ref.domain))
    out += _compare_named("constraint", got.name,
                          _named(got.constraint_names, got.constraints),
                          _named(ref.constraint_names, ref.constraints))
    return out


def _compare_guard(got: PolyGuard, ref: PolyGuard) -> list[str]:
    out = []
    for what in ("source", "target", "function", "reset"):
        if getattr(got, what) != getattr(ref, what):
            out.append(f"guard {got.name!r}: {what} differs from the model's")
    return out


def compare_systems(got: PolySystem, ref: PolySystem) -> list[str]:
    out = []
    if got.name != ref.name:
        out.append(f"system name {got.name!r} is not the model's {ref.name!r}")
    if got.state_names != ref.state_names:
        out.append(f"state names {list(got.state_names)} are not the model's "
                   f"{list(ref.state_names)} (their order is the meaning of every exponent)")
        return out
    out += _compare_parts("mode", got.modes, ref.modes, _compare_mode)
    out += _compare_parts("guard", got.guards, ref.guards, _compare_guard)
    return out


def _compare_parts(what: str, got: Sequence[Any], ref: Sequence[Any],
                   differ: Callable[[Any, Any], list[str]]) -> list[str]:
    """Missing and extra ``what``s by name, then ``differ`` on each shared name."""
    mine, theirs = {x.name: x for x in got}, {x.name: x for x in ref}
    out = [f"the model's {what} {n!r} is missing" for n in theirs if n not in mine]
    out += [f"{what} {n!r} is not a {what} of the model" for n in mine if n not in theirs]
    for n in mine:
        if n in theirs:
            out += differ(mine[n], theirs[n])
    return out


def compare(system: PolySystem, functions: Mapping[str, Mapping[str, Poly]],
            conds: Mapping[str, Condition], ref_system: PolySystem,
            ref_functions: Mapping[str, Mapping[str, Poly]], ref_conds: list[Condition]
            ) -> list[str]:
    """Every difference between a certificate's data and its model's, one message each."""
    out = compare_systems(system, ref_system)
    for f in sorted(set(functions) | set(ref_functions)):
        got, ref = functions.get(f, {}), ref_functions.get(f, {})
        if f not in functions or f not in ref_functions:
            out.append(f"function {f!r} is " + ("missing" if f not in functions else
                                                  "not one of the model's"))
            continue
        for m in sorted(set(got) | set(ref)):
            if got.get(m) != ref.get(m):
                out.append(f"function {f!r} in mode {m!r} differs from the model's")
    ref_by_id = {c.id: c for c in ref_conds}
    out += [f"claim {cid!r} of the model is missing from the certificate"
            for cid in ref_by_id if cid not in conds]
    out += [f"claim {cid!r} is not one of the model's claims" for cid in conds
            if cid not in ref_by_id]
    out += [f"claim {cid!r} differs from the model's (kind, margins, sets or polynomial)"
            for cid, c in conds.items() if cid in ref_by_id and c != ref_by_id[cid]]
    return out
