"""Measurements on a trajectory of any model: the JSON summary of ``symhop simulate``."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..simulate import Trajectory
from .hopper import HopperSpec
from .spec import ModelSpec


def energy_drift(spec: ModelSpec, traj: Trajectory) -> float | None:
    """``max |E(t) - E(0)| / |E(0)|`` of the modes' energies, ``None`` if a visited mode
    has none (for a conservative model it measures the integration error; across
    dissipative impacts it is the energy lost)."""
    modes = spec.system.modes
    visited = np.unique(traj.mode)
    if any(modes[int(m)].energy is None for m in visited):
        return None
    e = np.empty(len(traj.t))
    for m in visited:
        idx = np.flatnonzero(traj.mode == m)
        fn = modes[int(m)].energy
        assert fn is not None
        e[idx] = np.asarray(fn.map(idx.size)(traj.x[idx].T, traj.params)).ravel()
    return float(np.max(np.abs(e - e[0])) / max(abs(float(e[0])), 1e-300))


def post_event_state(traj: Trajectory, index: int = -1) -> np.ndarray | None:
    """The state just after event ``index`` (the trajectory's last sample at its time:
    the simulator records the post-transition state there); ``None`` without events."""
    if not traj.events:
        return None
    at = np.flatnonzero(traj.t == traj.events[index].time)
    return None if not at.size else traj.x[int(at[-1])].copy()


def section_crossings(spec: ModelSpec, traj: Trajectory) -> dict[str, Any] | None:
    """The run's crossings of the model's section (its observer, located like an event),
    when the run watched it: their number and the time and state of the last; ``None``
    otherwise."""
    s = spec.section
    name = None if s is None else (s.name or "section")
    if name is None or name not in traj.watched:
        return None
    hits = [o for o in traj.observations if o.name == name]
    names = spec.system.state_names
    return {"name": s.title if s is not None else name, "crossings": len(hits),
            "last": None if not hits else {
                "time": hits[-1].time, "state": {n: float(v) for n, v in zip(names, hits[-1].x)}}}


def summarize(spec: ModelSpec, traj: Trajectory) -> dict[str, Any]:
    """The JSON summary of ``symhop simulate`` (the hopper's adds apexes and labels)."""
    if isinstance(spec, HopperSpec):
        from ..hopper.analysis import summarize as hopper_summary

        return {"model": spec.name, **hopper_summary(spec.the_hopper, traj)}
    names = spec.system.state_names
    last = post_event_state(traj)
    return {
        "model": spec.name,
        "status": traj.status.value,
        "message": traj.message,
        "t_final": float(traj.t[-1]),
        "n_events": len(traj.events),
        "modes_visited": traj.modes_visited,
        "final_state": {n: float(v) for n, v in zip(names, traj.final_state)},
        "energy_drift": energy_drift(spec, traj),
        "section": section_crossings(spec, traj),
        "last_event": None if last is None else {
            "time": float(traj.events[-1].time), "guards": list(traj.events[-1].guards),
            "state_after": {n: float(v) for n, v in zip(names, last)}},
        "controller": spec.controller,
        "options": dict(spec.options),
        "step": traj.step,
        "params": {n: float(v) for n, v in zip(spec.system.param_names, traj.params)},
    }
