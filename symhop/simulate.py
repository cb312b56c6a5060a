"""The event-exact simulator: one function, :func:`simulate`, returning a :class:`Trajectory`.

The run is one call of the compiled engine (:mod:`symhop.engine`): adaptive DOP853 with
error control (``rtol``/``atol`` of :class:`~symhop.engine.EngineConfig`), guard
crossings located on the 7th-order dense output by bracketed Newton with the exact time
derivative of each guard, every guard at zero (to ``event_tol`` s of travel) and
falling taken in one *bag* by the supervisor's transition table (the DEVS
:class:`~symhop.devs.Supervisor` replays the same bags into its log), cascades at one
instant, and the Zeno rules.  No ``sign()`` is ever integrated.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from .devs import Transition
from .engine import DEFAULT, EngineConfig, Observer, RawRun, Status, compiled
from .engine.build import ROW_GUARD, Layout
from .hybrid import HybridSystem, HybridSystemError
from .io import open_atomic

__all__ = ["Event", "Observation", "Status", "Trajectory", "simulate"]


@dataclass(frozen=True)
class Event:
    """A bag of simultaneous guard crossings taken as one transition."""

    time: float
    source: str
    target: str
    guards: tuple[str, ...]
    labels: tuple[str, ...]
    values: tuple[float, ...]  # guard values at ``time`` (zero to the localisation error)


@dataclass(frozen=True)
class Observation:
    """A crossing of an observer: its name, time, mode and state."""

    name: str
    time: float
    mode: str
    x: np.ndarray


@dataclass(frozen=True)
class RunStats:
    """Work done by the engine in one run."""

    steps: int
    rejected: int
    evaluations: int  # flow evaluations
    sample_stride: int  # samples kept one in this many (1: every step)


@dataclass
class Trajectory:
    """A simulated run: samples, modes, events and the reason it stopped."""

    system: HybridSystem
    params: np.ndarray
    t: np.ndarray  # (N,)
    x: np.ndarray  # (N, nx)
    mode: np.ndarray  # (N,) mode index of each sample (after the transition at an event)
    events: list[Event]
    status: Status
    message: str
    config: EngineConfig = DEFAULT
    observations: list[Observation] = field(default_factory=list)
    stats: RunStats | None = None
    watched: tuple[str, ...] = ()  # the names of the observers the run watched

    @property
    def transitions(self) -> list[Transition]:
        """The supervisor's log: one DEVS transition per bag (events of this run)."""
        return [Transition(e.time, e.source, e.labels, e.target) for e in self.events]

    @property
    def step(self) -> float | None:
        """The fixed step [s], or ``None`` for adaptive steps."""
        return self.config.fixed_step

    @property
    def mode_names(self) -> list[str]:
        return [self.system.modes[i].name for i in self.mode]

    @property
    def modes_visited(self) -> list[str]:
        seen: list[str] = []
        for i in self.mode:
            name = self.system.modes[int(i)].name
            if name not in seen:
                seen.append(name)
        return seen

    def state(self, name: str) -> np.ndarray:
        """The samples of the state component ``name``."""
        return self.x[:, self.system.state_names.index(name)]

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1].copy()

    def columns(self) -> tuple[list[str], np.ndarray]:
        names = ["t", *self.system.state_names, "mode"]
        data = np.column_stack([self.t, self.x, self.mode])
        return names, data

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``.npz`` or ``.csv`` atomically (:func:`symhop.io.open_atomic`: a
        temporary sibling renamed into place; on an error ``path`` keeps what it held)."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".npz", ".csv"):
            raise ValueError(f"output file must end in .npz or .csv, got {path.name!r}")
        with open_atomic(path, "wb") as fh:
            if suffix == ".npz":
                np.savez(fh, t=self.t, x=self.x, mode=self.mode,
                         state_names=np.array(self.system.state_names),
                         mode_names=np.array([m.name for m in self.system.modes]),
                         event_times=np.array([e.time for e in self.events]),
                         status=np.array(self.status.value))
            else:
                names, data = self.columns()
                text = io.StringIO()
                writer = csv.writer(text)
                writer.writerow(names)
                writer.writerows(data.tolist())
                fh.write(text.getvalue().encode())
        return path


def _config(config: EngineConfig | None, step: float | None, overrides: dict) -> EngineConfig:
    cfg = DEFAULT if config is None else config
    if step is not None:
        overrides["fixed_step"] = step
    changes = {k: v for k, v in overrides.items() if v is not None}
    return cfg.with_(**changes) if changes else cfg


def _params(system: HybridSystem, params: np.ndarray | Mapping[str, float] | None) -> np.ndarray:
    if isinstance(params, Mapping):
        return system.param_vector(params)
    if params is None:
        return system.params.copy()
    p = np.asarray(params, dtype=float).reshape(-1)
    if p.size != system.npar or not np.all(np.isfinite(p)):
        raise HybridSystemError(f"params must be {system.npar} finite numbers")
    return p


def simulate(
    system: HybridSystem,
    x0: np.ndarray | list[float],
    t_end: float,
    *,
    params: np.ndarray | Mapping[str, float] | None = None,
    mode: str | None = None,
    config: EngineConfig | None = None,
    step: float | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_events: int | None = None,
    event_tol: float | None = None,
    zeno_dwell: float | None = None,
    zeno_count: int | None = None,
    observers: Sequence[Observer] = (),
    on_event: Callable[[Event], None] | None = None,
) -> Trajectory:
    """Simulate ``system`` from ``x0`` on ``[0, t_end]``.

    Parameters
    ----------
    system : HybridSystem
    x0 : array_like, shape (nx,)
    t_end : float
        Final time in seconds, ``> 0``.
    params : array or mapping, optional
        Full parameter vector, or overrides of ``system.params`` by name.
    mode : str, optional
        Initial mode; by default the first mode whose domain contains ``x0``.
    config : EngineConfig, optional
        Tolerances and limits (:data:`symhop.engine.DEFAULT`); the keyword arguments
        below override single fields of it.
    step : float, optional
        A fixed step [s] (no error control), only when asked for; default adaptive.
    rtol, atol, max_events, event_tol, zeno_dwell, zeno_count :
        Overrides of the :class:`~symhop.engine.EngineConfig` fields of the same names.
    observers : sequence of Observer
        Rows watched along the run (their crossings land in ``Trajectory.observations``).
    on_event : callable, optional
        Called with each :class:`Event`, in order, once the run is over.
    """
    x = np.asarray(x0, dtype=float).reshape(-1)
    if x.size != system.nx:
        raise HybridSystemError(
            f"x0 has {x.size} entries, system {system.name!r} has {system.nx} states")
    if not np.all(np.isfinite(x)):
        raise HybridSystemError(f"x0 is not finite: {x.tolist()}")
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise HybridSystemError(f"t_end must be a finite number > 0, got {t_end}")
    if step is not None and not (isinstance(step, (int, float)) and math.isfinite(step)
                                 and step > 0):
        raise HybridSystemError(f"step must be a finite number > 0 [s] (or None: adaptive), "
                                f"got {step}")
    cfg = _config(config, step, dict(rtol=rtol, atol=atol, max_events=max_events,
                                     event_tol=event_tol, zeno_dwell=zeno_dwell,
                                     zeno_count=zeno_count))
    p = _params(system, params)
    model = compiled(system, observers)
    raw = model.run(x, p, -1 if mode is None else system.mode_index(mode), float(t_end), cfg)
    if raw.status is Status.FAILED and raw.detail == -2:
        raise HybridSystemError(f"state {x.tolist()} lies in no mode's domain")
    traj = trajectory(system, p, raw, model.layout, cfg, t_end)
    traj.watched = tuple(o.name for o in observers)
    if on_event is not None:
        for event in traj.events:
            on_event(event)
    return traj


_EVENT_NAMES: dict[int, tuple[Layout, dict[tuple[int, tuple[int, ...]],
                                            tuple[tuple[str, ...], tuple[str, ...]]]]] = {}


def events_of(system: HybridSystem, layout: Layout, raw: RawRun) -> list[Event]:
    """The :class:`Event` s of an engine run (guard names and labels from the layout)."""
    out = []
    ev = raw.events
    modes = [m.name for m in system.modes]
    cache = _EVENT_NAMES.get(id(layout))
    if cache is None or cache[0] is not layout:  # names of a bag, kept across runs of a model
        cache = _EVENT_NAMES[id(layout)] = (layout, {})
    names = cache[1]
    times, sources, targets = ev.t.tolist(), ev.source.tolist(), ev.target.tolist()
    for i, (t, src, dst) in enumerate(zip(times, sources, targets)):
        key = (src, tuple(ev.rows[i].tolist()))
        hit = names.get(key)
        if hit is None:
            rows = [layout.rows[src][r] for r in key[1]]
            hit = names[key] = (tuple(r.name for r in rows), tuple(
                system.guards[r.ref].label for r in rows if r.kind == ROW_GUARD))
        out.append(Event(t, modes[src], modes[dst], hit[0], hit[1], tuple(ev.values[i].tolist())))
    return out


def reset_outside(system: HybridSystem, raw: RawRun, events: list[Event],
                  p: np.ndarray | None = None, tol: float = 0.0) -> str:
    """Why an endless cascade is a reset that leaves the domain ("" if it is not): the
    first bag of the cascade resets the state to where a domain function of its target mode
    is below ``-tol`` (the next bag starts from that state), so the run can never flow
    on."""
    t = raw.t
    at = [i for i, e in enumerate(events) if e.time == t]
    if len(at) < 2 or at[1] >= raw.events.x_before.shape[0]:
        return ""
    params = system.params if p is None else p
    first, after = events[at[0]], np.asarray(raw.events.x_before[at[1]], dtype=float)
    if np.array_equal(after, np.asarray(raw.events.x_before[at[0]], dtype=float)):
        return ""  # no reset moved the state: a cascade of modes, not a reset outside
    mode = system.modes[system.mode_index(first.target)]
    names = system.state_names
    for k, h in enumerate(mode.domain):
        value = float(h(after, params))
        if value < -tol:
            state = ", ".join(f"{n}={v:.6g}" for n, v in zip(names, after))
            return (f"the reset of {', '.join(first.guards)} at t = {t:.12g} s leaves the "
                    f"domain of mode {mode.name!r} (its domain function {k} is {value:.3g} "
                    f"< 0 at {state}): the model's reset is outside the state space")
    return ""


def message_of(system: HybridSystem, layout: Layout, raw: RawRun, cfg: EngineConfig,
               events: list[Event], t_end: float, p: np.ndarray | None = None) -> str:
    """The human-readable reason a run stopped."""
    s, t = raw.status, raw.t
    if s is Status.COMPLETED:
        return f"reached t_end = {t_end} s"
    if s is Status.CONSTRAINT:
        row = layout.rows[raw.mode][raw.detail]
        c = system.modes[raw.mode].constraints[row.ref]
        return c.message or c.name
    if s is Status.ZENO:
        if raw.detail == -1:
            if t == 0.0:
                return (f"{cfg.zeno_count} events at t = 0 s: the start state is on a guard "
                        "that its reset does not leave")
            return (f"{cfg.zeno_count} consecutive dwell times under {cfg.zeno_dwell:g} s, "
                    f"the last ending at t = {t:.12g} s")
        outside = reset_outside(system, raw, events, p, cfg.guard_tol)
        if outside:
            return outside
        recent = ", ".join(dict.fromkeys(lab for e in events[-8:] for lab in e.labels))
        return f"endless cascade of events at t = {t:.12g} s ({recent})"
    if s is Status.MAX_EVENTS:
        return f"stopped after {raw.n_events} events"
    if s is Status.NONFINITE:
        return f"state not finite after t = {t:.6g} s"
    if s is Status.STEP_SIZE:
        return (f"the error target rtol = {cfg.rtol:g}, atol = {cfg.atol:g} cannot be met: "
                f"the step fell to {raw.value:.3g} s at t = {t:.12g} s")
    if s is Status.MAX_STEPS:
        return f"stopped after {raw.n_steps} steps (max_steps) at t = {t:.6g} s"
    if s is Status.OBSERVER:
        return f"observer {layout.rows[raw.mode][raw.detail].name!r} crossed at t = {t:.12g} s"
    return (f"model error at t = {t:.6g} s in mode {system.modes[raw.mode].name!r}: an "
            "evaluation failed or an event has no guard in this mode")


def trajectory(system: HybridSystem, p: np.ndarray, raw: RawRun, layout: Layout,
               cfg: EngineConfig, t_end: float) -> Trajectory:
    """The :class:`Trajectory` of an engine run."""
    events = events_of(system, layout, raw)
    obs = [Observation(layout.rows[int(m)][int(r)].name, float(t), system.modes[int(m)].name,
                       x.copy()) for t, r, m, x in zip(raw.obs_t, raw.obs_row, raw.obs_mode,
                                                       raw.obs_x)]
    stats = RunStats(raw.n_steps, raw.n_rejected, raw.n_evals, raw.stride)
    status = raw.status
    if status is Status.ZENO and raw.detail != -1 and reset_outside(system, raw, events, p,
                                                                      cfg.guard_tol):
        status = Status.FAILED  # a model error, not a Zeno accumulation
    return Trajectory(system, p, raw.samples_t, raw.samples_x, raw.samples_mode, events,
                      status, message_of(system, layout, raw, cfg, events, t_end, p),
                      cfg, obs, stats)
