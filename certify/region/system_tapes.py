"""A hybrid loop's functions as ball-arithmetic tapes (or compiled interval C).

:func:`system_tapes` replays the CasADi functions of a
:class:`~certify.region.hybrid_map.HybridLoop` (each mode's closed-loop flow, its
guards with their resets and Jacobians, its domain, the Poincare section where the mode
counts it) as :class:`~certify.region.tape.Tape` s, and, with the compiled backend,
makes every mode's Taylor steps and evaluates every guard's ``g``, the section's and the
domains in outward-rounded interval C (:mod:`certify.region.compiled`).
:func:`start_mode` proves which mode a set starts in.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any, Sequence

import casadi as ca

from .crossing import CrossingError, section
from .events import EventTapes, ModeTapes
from .flow import vectorfield
from .tape import Tape

__all__ = ["SECTION_EVENT", "SystemTapes", "system_tapes", "start_mode"]

SECTION_EVENT = "<poincare section>"  # not a valid guard name of any model in the zoo


@dataclass(frozen=True)
class SystemTapes:
    """Ball-arithmetic tapes of a hybrid loop and its section."""

    modes: dict[str, ModeTapes]
    domains: tuple[tuple[str, tuple[Tape, ...]], ...]  # in the system's mode order
    state: int  # the section's state x_j
    value: float
    params: tuple[Any, ...]  # arb of the model's double parameters (exact)
    #: tapes built from these on demand (the windows' jumps), living as long as they do
    memo: dict[Any, Any] = field(default_factory=dict, compare=False, repr=False)


@lru_cache(maxsize=16)
def system_tapes(loop: Any, backend: str = "arb") -> SystemTapes:
    """The tapes of ``loop`` (a :class:`~certify.region.hybrid_map.HybridLoop`), built
    once per process; with ``backend="compiled"`` every mode's Taylor steps and event
    tapes run in compiled interval C (one library for the flows, one for the rest)."""
    from flint import arb

    nx, npar = len(loop.state_names), len(loop.params)
    j, value, direction, sec_modes = loop.section
    x, p = ca.SX.sym("x", nx), ca.SX.sym("p", npar)
    sign = 1.0 if direction == "falling" else -1.0
    sigma = sign * (x[j] - value)
    modes: dict[str, ModeTapes] = {}
    domains = []
    read = _read_states(loop, x, p, sigma)
    for m, ndom in zip(loop.modes, loop.domains):
        f = loop.function(f"flow:{m}")(x, p)
        tag = _c_name(m)
        events = []
        for name, source, target, label in loop.guards:
            if source != m:
                continue
            gtag = f"{tag}_{_c_name(name)}"
            sg = section(gtag, x, p, loop.function(f"guard:{name}")(x, p), f)
            reset = dreset = None
            unseen = False
            if any(k == f"reset:{name}" for k, _ in loop.functions):
                r = ca.densify(loop.function(f"reset:{name}")(x, p))
                reset = Tape(ca.Function(f"{gtag}_R", [x, p], [r]))
                dreset = Tape(ca.Function(f"{gtag}_DR", [x, p],
                                          [ca.vec(ca.densify(ca.jacobian(r, x)))]))
                unseen = all(ca.is_equal(r[i], x[i]) for i in read)
            events.append(EventTapes(name, sg, target, reset, dreset, label=label,
                                     reset_unseen=unseen))
        if sec_modes is None or m in sec_modes:
            events.append(EventTapes(SECTION_EVENT, section(f"{tag}_section", x, p, sigma, f),
                                     "", is_section=True, label=SECTION_EVENT))
        every = ca.vertcat(*[ev.sec.g.function(x, p) for ev in events])
        modes[m] = ModeTapes(m, vectorfield(tag, x, p, f), tuple(events),
                             Tape(ca.Function(f"{tag}_guards", [x, p], [ca.densify(every)]))
                             if events else None)
        domains.append((m, tuple(
            Tape(ca.Function(f"{tag}_dom{i}", [x, p], [loop.function(f"domain:{m}:{i}")(x, p)]))
            for i in range(ndom))))
    if backend == "compiled":
        from .compiled.flow import with_compiled

        fields = with_compiled([mt.field for mt in modes.values()])
        modes = {k: replace(mt, field=fc) for (k, mt), fc in zip(modes.items(), fields)}
        modes, domains = _compiled_events(modes, domains)
    return SystemTapes(modes, tuple(domains), j, float(value),
                       tuple(arb(float(v)) for v in loop.params))


def _compiled_events(modes: dict[str, ModeTapes], domains: list[Any]
                     ) -> tuple[dict[str, ModeTapes], list[Any]]:
    """The modes and domains with the tapes that the event tests replay on every step,
    each event's ``g``, each mode's tape of them all and each domain, evaluated in
    compiled interval C (:class:`~certify.region.compiled.function.CompiledTape`, the
    call of a ball tape; one library for all): about 7000 calls of a hopper passage's
    8200.  The Lie derivatives, gradients and resets, each holding a mode's whole flow
    and called a few hundred times a passage, stay ball tapes: compiled they took the
    hopper's library from 5.5 s of gcc to 20 s, for about 0.05 s a passage."""
    from .compiled.function import compile_tapes

    tapes: list[Tape] = [t for _, hs in domains for t in hs]
    tapes += [mt.guards for mt in modes.values() if mt.guards is not None]
    tapes += [ev.sec.g for mt in modes.values() for ev in mt.events]
    # a CompiledTape has the call of a Tape
    made: dict[int, Any] = dict(zip(map(id, tapes),
                                    compile_tapes([t.function for t in tapes], numbered=True)))

    def event(ev: EventTapes) -> EventTapes:
        return replace(ev, sec=replace(ev.sec, g=made[id(ev.sec.g)]))

    out = {k: replace(mt, events=tuple(map(event, mt.events)),
                      guards=None if mt.guards is None else made[id(mt.guards)])
           for k, mt in modes.items()}
    return out, [(m, tuple(made[id(t)] for t in hs)) for m, hs in domains]


def _read_states(loop: Any, x: ca.SX, p: ca.SX, sigma: ca.SX) -> list[int]:
    """The states that some guard, domain or the section of ``loop`` depends on."""
    exprs = [sigma] + [loop.function(f"guard:{g[0]}")(x, p) for g in loop.guards] + [
        loop.function(f"domain:{m}:{i}")(x, p)
        for m, nd in zip(loop.modes, loop.domains) for i in range(nd)]
    return [i for i in range(x.numel())
            if any(ca.depends_on(e, x[i]) for e in exprs)]


def _c_name(name: str) -> str:
    """``name`` as a valid CasADi function name (letters, digits, single underscores):
    guard names such as ``touchdown:l1`` become ``touchdown_l1``.  Two names may clash
    (``m0_m0`` with ``t`` and ``m0`` with ``m0:t``): the proof's memos key the tapes
    themselves, never their names, and the compiled library refuses two fields of one
    name."""
    out = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", name)).strip("_")
    return out if out[:1].isalpha() else f"m_{out}"


def start_mode(tp: SystemTapes, box: Sequence[Any]) -> str:
    """The first mode whose domain holds every point of ``box``, every earlier mode's
    domain proven to exclude every point (the float engine's ``mode_of``)."""
    for name, hs in tp.domains:
        vals = [h(list(box), tp.params)[0][0] for h in hs]
        if all(v > 0 for v in vals):
            return name
        if not any(v < 0 for v in vals):
            raise CrossingError(f"the set straddles the domain of mode {name!r}")
    raise CrossingError("the set lies in no mode's domain")
