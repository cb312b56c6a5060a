"""The parts of a model spec that the analyses ask for: the Poincare section of its return
map (:class:`ReturnSection`), its invariant subsystems (:class:`Subsystem`) and its
families of starting states (:class:`StartFamily`).  Plain frozen data; the spec
(:class:`symhop.models.spec.ModelSpec`) checks them against its system."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ReturnSection:
    """The Poincare section of a model's return map: ``x[state] = value`` crossed in
    ``direction`` ("falling" or "rising") in ``modes`` (``None``: all), with ``guess``
    a state near the periodic orbit (Newton's start) and ``eliminate`` the state the
    chart recovers from the section equation (default: ``state``)."""

    state: str
    guess: tuple[float, ...]
    value: float = 0.0
    direction: str = "falling"
    modes: tuple[str, ...] | None = None
    eliminate: str | None = None
    t_max: float = 60.0
    #: what the section is called in output (the hopper's is its apex); default
    #: ``"<state> = <value> <direction>"``
    name: str = ""

    @property
    def title(self) -> str:
        return self.name or f"{self.state} = {self.value:g} {self.direction}"


@dataclass(frozen=True)
class Subsystem:
    """An invariant subsystem of a model: the states ``states`` and the modes ``modes``
    (``None``: all) are kept, every other state is held at 0 (its flow must vanish
    there: :func:`certify.orbit.subsystem.restrict` checks it).  Its cycle is analysed
    next to the full model's (the hopper's vertical hopping: ``z``, ``zdot``, in flight
    and with four legs down)."""

    name: str
    states: tuple[str, ...]
    modes: tuple[str, ...] | None = None
    description: str = ""


@dataclass(frozen=True)
class StartFamily:
    """A family of starting states: the initial-state builder's keys ``axes`` varied
    over ``[-extent, extent]`` each (the others at the builder's defaults, or at
    ``base``), a grid of which ``symhop sweep basin`` simulates, and a region proof can
    chain into its core (the hopper's tilted level drops: ``theta0``, ``phi0``).

    ``lost``: ``(state, fraction)``: a run whose last section crossing has ``state``
    below ``fraction`` of the fixed point's value lost the cycle (outcome ``low_hop``:
    the hopper barely leaving the ground); ``None``: no such rule."""

    name: str
    axes: tuple[str, ...]
    extent: float = 1.0
    base: tuple[tuple[str, float], ...] = ()
    lost: tuple[str, float] | None = None
    description: str = ""
