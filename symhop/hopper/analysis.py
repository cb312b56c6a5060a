"""Measurements on hopper trajectories: apex heights, energy drift, a summary."""

from __future__ import annotations

import numpy as np

from ..engine import Observer, state_observer
from ..simulate import Observation, Trajectory
from .system import Hopper
from .validity import validity_warnings


def apex_observer(hopper: Hopper) -> Observer:
    """The apex: ``zdot`` falling through 0 in the flight modes (recorded, not terminal).
    The C export watches the same row, so C and Python apexes agree by construction."""
    system = hopper.system
    flight = tuple(m.name for i, m in enumerate(system.modes) if not hopper.contact(i))
    return state_observer(system.state_names, "zdot", 0.0, modes=flight,
                          npar=system.npar, name="apex")


def apexes(hopper: Hopper, traj: Trajectory) -> list[tuple[float, float]]:
    """``(time, height)`` of each apex reached in flight, exactly: flight is free fall, so
    ``z + zdot^2 / (2 g)`` at the first rising sample of a flight phase, timed at
    ``t + zdot / g``, counted when that time is reached before the phase ends (the next
    sample, an event, or the end of the run).  Adaptive steps may leave a single sample
    in a flight phase: the formula needs only one."""
    g = float(traj.params[hopper.system.param_names.index("g")])
    flight = np.array([not hopper.contact(int(m)) for m in traj.mode])
    z, zd = traj.state("z"), traj.state("zdot")
    out: list[tuple[float, float]] = []
    i, n = 0, len(traj.t)
    while i < n:
        if not flight[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and flight[j + 1]:
            j += 1
        rising = np.flatnonzero(zd[i:j + 1] > 0)
        end = traj.t[j + 1] if j + 1 < n else traj.t[-1]
        if rising.size:
            k = i + int(rising[0])
            t_apex = float(traj.t[k] + zd[k] / g)
            if t_apex <= end or zd[j] <= 0:
                out.append((t_apex, float(z[k] + zd[k] ** 2 / (2 * g))))
        i = j + 1
    return out


def apex_heights(hopper: Hopper, traj: Trajectory) -> list[float]:
    """The apex heights of the run: the crossings of the apex observer when the run
    watched it (located on the dense output, every apex of any run however long);
    otherwise those of :func:`apexes`, read from the samples (a run longer than the
    sample budget keeps one sample in 2^k, and loses the apexes in between)."""
    observed = observed_apexes(traj)
    if observed is not None:
        return [float(o.x[0]) for o in observed]
    return [height for _, height in apexes(hopper, traj)]


def observed_apexes(traj: Trajectory) -> list[Observation] | None:
    """The run's crossings of the observer named ``apex`` (:func:`apex_observer`, the
    hopper's section), or ``None`` if the run did not watch it."""
    if "apex" not in traj.watched:
        return None
    return [o for o in traj.observations if o.name == "apex"]


def energy_drift(hopper: Hopper, traj: Trajectory) -> float:
    """``max |E(t) - E(0)| / |E(0)|`` of the mechanical energy (springs included)."""
    e = hopper.energy(traj.x, traj.mode, traj.params)
    return float(np.max(np.abs(e - e[0])) / abs(e[0]))


def summarize(hopper: Hopper, traj: Trajectory) -> dict:
    """The JSON summary of ``symhop simulate``.

    ``params`` holds every parameter of the run (defaults included); ``warnings`` the
    :func:`~symhop.hopper.validity.validity_warnings` (empty when the run stayed
    where its model is valid).
    """
    names = hopper.system.state_names
    return {
        "status": traj.status.value,
        "message": traj.message,
        "t_final": float(traj.t[-1]),
        "n_events": len(traj.events),
        "modes_visited": traj.modes_visited,
        "labels_visited": sorted({hopper.label(int(m)) for m in traj.mode}),
        "apex_heights": apex_heights(hopper, traj),
        "final_state": {n: float(v) for n, v in zip(names, traj.final_state)},
        "energy_drift": energy_drift(hopper, traj),
        "controller": hopper.controller.name,
        "kinematics": hopper.model.kinematics,
        "step": traj.step,
        "params": {n: float(v) for n, v in zip(hopper.system.param_names, traj.params)},
        "warnings": [w.as_dict() for w in validity_warnings(
            hopper, traj.t, traj.x, [(o.name, o.time) for o in traj.observations])],
    }
