"""The closed loop a region proof is about: a hybrid model's own functions, digested.

:func:`hybrid_loop` extracts from a model spec (:class:`symhop.models.ModelSpec`) each
mode's closed-loop flow and domain, each guard and reset and the return section, as
CasADi serialisations with the parameter doubles: a :class:`HybridLoop`, named exactly
by its :attr:`~HybridLoop.digest`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import casadi as ca

__all__ = ["HybridLoop", "hybrid_loop"]


@dataclass(frozen=True)
class HybridLoop:
    """The closed loop a region proof is about, extracted from the user's own model
    object: per mode its closed-loop flow ``F(x, p) = f(x, k(x, p), p)`` (every gain of
    the law is inside it) and domain functions, per guard its function and reset (each
    keyed by source and target mode), the section, all as CasADi serialisations; and
    the parameter doubles.  :attr:`digest` names it exactly."""

    functions: tuple[tuple[str, str], ...]  # (key, serialisation), in the system's order
    modes: tuple[str, ...]
    guards: tuple[tuple[str, str, str, str], ...]  # (name, source, target, label)
    domains: tuple[int, ...]  # domain functions per mode
    section: tuple[int, float, str, tuple[str, ...] | None]  # state, value, direction, modes
    params: tuple[float, ...]
    state_names: tuple[str, ...]

    TAG = "symhop.region.hybrid-loop/2"

    @property
    def digest(self) -> str:
        from .binding import digest

        state, value, direction, modes = self.section
        meta = json.dumps({"modes": self.modes, "guards": self.guards,
                           "domains": self.domains, "states": self.state_names,
                           "section": [state, float(value).hex(), direction,
                                       None if modes is None else list(modes)]})
        return digest(f"{self.TAG} {meta}", self.functions, self.params)

    def function(self, key: str) -> ca.Function:
        return ca.Function.deserialize(dict(self.functions)[key])


def hybrid_loop(model: Any) -> HybridLoop:
    """The :class:`HybridLoop` of the model spec ``model`` (its system's own functions);
    ``ValueError`` when it has no state section the proof can use."""
    system, sec = model.system, model.section
    if sec is None:
        raise ValueError(f"model {model.name!r} defines no return-map section")
    if sec.eliminate not in (None, sec.state):
        raise ValueError(f"model {model.name!r}: the chart must eliminate the section's "
                         f"state {sec.state!r}, not {sec.eliminate!r}")
    funcs: list[tuple[str, str]] = []
    for m in system.modes:
        funcs.append((f"flow:{m.name}", system.closed_loop_flow(m).serialize()))
        funcs += [(f"domain:{m.name}:{i}", h.serialize()) for i, h in enumerate(m.domain)]
    for g in system.guards:
        funcs.append((f"guard:{g.name}", g.function.serialize()))
        if g.reset is not None:
            funcs.append((f"reset:{g.name}", g.reset.serialize()))
    return HybridLoop(tuple(funcs), tuple(m.name for m in system.modes),
                      tuple((g.name, g.source, g.target, g.label) for g in system.guards),
                      tuple(len(m.domain) for m in system.modes),
                      (system.state_names.index(sec.state), float(sec.value), sec.direction,
                       None if sec.modes is None else tuple(sec.modes)),
                      tuple(float(v) for v in system.params), tuple(system.state_names))
