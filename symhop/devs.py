"""The discrete-event supervisor of the paper's eq 1 / Figure 2 as a DEVS atomic model.

A DEVS atomic model (Zeigler 1976) is the tuple ``<S, I, O, delta_int, delta_ext,
lambda, ta>``:

* ``S``: the sequential states, here the modes of a :class:`~symhop.hybrid.HybridSystem`;
* ``I``: the input events, here guard event labels (``"touchdown:l1"``, ...);
* ``O``: the outputs, here the name of the model ``f_m`` the integrator must use;
* ``delta_ext(s, e, X)``: on a *bag* ``X`` of simultaneous events after elapsed time
  ``e``, follow each event's guard out of the current mode (parallel DEVS, so four legs
  touching at once are one transition);
* ``delta_int``: the identity (the supervisor has no internal events);
* ``lambda(s)``: the selected model, ``s`` itself;
* ``ta(s) = inf``: the supervisor only ever reacts to contact events.

It is usable on its own: feed it event bags with :meth:`Supervisor.receive` and read
:meth:`Supervisor.output` and :attr:`Supervisor.log`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable

from .hybrid import HybridSystem


class SupervisorError(ValueError):
    """An event that the current state cannot accept."""


@dataclass(frozen=True)
class Transition:
    """One logged external transition."""

    time: float
    source: str
    events: tuple[str, ...]
    target: str


@dataclass
class Supervisor:
    """DEVS atomic model holding the current mode of ``system``."""

    system: HybridSystem
    state: str
    time: float = 0.0
    log: list[Transition] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.system.mode_index(self.state)  # raises if unknown
        self._table = {(g.source, g.label): g for g in self.system.guards}

    # -- the DEVS tuple -------------------------------------------------------------
    @property
    def S(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.system.modes)

    @property
    def I(self) -> tuple[str, ...]:  # noqa: E743 - the DEVS name
        return tuple(sorted({g.label for g in self.system.guards}))

    @property
    def O(self) -> tuple[str, ...]:  # noqa: E743 - the DEVS name
        return self.S

    def delta_ext(self, state: str, elapsed: float, bag: Iterable[str]) -> str:
        """The state after the bag of simultaneous ``bag`` events, followed in turn.

        The result does not depend on the order when the events commute, as the legs of
        the hopper do.  A hopper switch that acts only while its leg is down does not
        commute with that leg's lift-off; ``build_hopper`` puts such switch rows before
        the contact rows, and the engine takes a bag in row order."""
        del elapsed  # the transition does not depend on the dwell time
        for label in bag:
            guard = self._table.get((state, label))
            if guard is None:
                raise SupervisorError(f"mode {state!r} has no guard for event {label!r}")
            state = guard.target
        return state

    def delta_int(self, state: str) -> str:
        return state

    def output_function(self, state: str) -> str:
        """``lambda``: the model to integrate in ``state``."""
        return state

    def ta(self, state: str) -> float:
        del state
        return math.inf

    # -- use ------------------------------------------------------------------------
    def receive(self, time: float, bag: Iterable[str]) -> str:
        """Apply ``delta_ext`` at ``time`` and log it; returns the new state."""
        events = tuple(bag)
        target = self.delta_ext(self.state, time - self.time, events)
        self.log.append(Transition(time, self.state, events, target))
        self.state, self.time = target, time
        return target

    def output(self) -> str:
        return self.output_function(self.state)

    def guard_for(self, label: str):
        """The guard that event ``label`` follows out of the current state."""
        return self._table[(self.state, label)]
