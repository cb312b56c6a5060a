"""What a region proof needs of a hybrid system with named unilateral contacts (data).

A :class:`ContactPhysics` says which contacts the system has, the reference flow of
each contact set (the proof's contact physics: a mode's flow must be exactly this one),
how the flow jumps when one contact changes (built as one expression, so that interval
arithmetic does not subtract two enclosures of nearly the same forces), and how its
guards are named.  :mod:`certify.region.binding` reads a system against it; the hopper
supplies its legs (:mod:`symhop.models.hopper_region`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable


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


__all__ = ["ContactPhysics"]
