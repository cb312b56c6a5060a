"""What a region proof needs of a hybrid system with named unilateral contacts (data).

A :class:`ContactPhysics` says which contacts the system has, the reference flow of
each contact set (the proof's contact physics: a mode's flow must be exactly this one),
how the flow jumps when one contact changes (built as one expression, so that interval
arithmetic does not subtract two enclosures of nearly the same forces), and how its
guards are named.  :mod:`certify.region.binding` reads a system against it; the hopper
supplies its legs (:mod:`symhop.models.hopper_region`).

A :class:`ContactRegionParts` is what the region proof of such a system's return map
(:mod:`certify.region.contact_map`) needs of its model beyond its system and return
section: the physics, the flight section it first crosses, the family of starting sets
a proof chains into its core, and the default enclosure settings.  A model spec offers
it by :meth:`symhop.models.spec.ModelSpec.contact_region`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence


@dataclass(frozen=True, eq=False)
class ContactPhysics:
    """The contacts of a model and their physics.

    ``x, u, p``: the CasADi symbols of the state, input and parameters; ``flow(contact)``:
    the reference flow ``f(x, u, p)`` of the contact set ``contact`` (a frozenset of
    ``contacts``); ``jump(before, after, law_before, law_after)``: ``f_after -
    f_before`` of the closed loop at a change of contact set, one expression in
    ``x, p``; ``events``: the guard names of breaking and making contact ``c``
    (``"liftoff:{}"``: ``str.format`` with ``c``); ``tag``: what a digest of its loop
    starts with (a new tag for every change of what the loop means); ``name``: what
    messages call the model; ``variant``: the model option its physics depends on."""

    name: str
    tag: str
    contacts: tuple[str, ...]
    x: Any
    u: Any
    p: Any
    flow: Callable[[frozenset], Any]
    jump: Callable[[frozenset, frozenset, Any, Any], Any]
    events: tuple[str, str] = ("liftoff:{}", "touchdown:{}")
    variant: str = ""
    model: Any = None  # the symbolic model the symbols are of (its named views)

    def event(self, contact: str, in_contact: bool) -> str:
        """The guard name of ``contact`` breaking (``in_contact``) or making contact."""
        return self.events[0 if in_contact else 1].format(contact)


@dataclass(frozen=True)
class ContactRegionParts:
    """What a contact system's region proof asks of its model (module docstring).

    Plain data and module-level functions, so a problem that holds it pickles to a
    worker, which rebuilds the physics there (``physics`` is cached per variant).

    ``physics(variant)``: the model's :class:`ContactPhysics` of the variant
    ``variant`` (its flows must be the system's, :func:`certify.region.binding.
    contact_loop` compares them); ``flight_section(physics, offset)``: an expression
    ``g(x, p)`` in the physics' symbols whose zero is a section in flight just before
    the first contact, crossed falling (the hopper's: ``z - z0 - offset``), or ``None``;
    ``drops(r, values)``: the ``(lower, upper)`` states of the family of starting sets
    with the initial-state builder's ``values`` and its axes in ``[-r, r]``, every
    state on the return section, a box in the state (the hopper's level drops:
    ``{height} x [-r, r]^2`` in ``theta, phi``, at rest), or ``None``; the rest are the
    enclosure's default settings (Taylor order, first step, remainder target, longest
    contact-window step [s], the flight section's offset, 0: none)."""

    physics: Callable[[str], ContactPhysics]
    variant: str
    flight_section: Callable[[ContactPhysics, float], Any] | None = None
    drops: Callable[[float, Mapping[str, float]], tuple[Sequence[float], ...]] | None = None
    order: int = 14
    h0: float = 0.02
    tol: float = 1e-15
    window_step: float = 1e-5
    touchdown_section: float = 0.0


__all__ = ["ContactPhysics", "ContactRegionParts"]
