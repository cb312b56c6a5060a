"""Sampled basin of attraction of a model's cycle over a family of starting states.

The family is the model's (:class:`symhop.models.StartFamily`): two keys of its
initial-state builder varied over ``[-extent, extent]`` (the hopper's: drops from rest
with pitch ``theta0`` and roll ``phi0``).  Each cell simulates ``t_end`` seconds with
:func:`symhop.simulate.simulate`.  At every crossing of the model's section (its
observer, located on the engine's dense output like an event: the hopper's apexes) the
distance to the fixed point ``x*`` is

.. math:: d = \\max_i |y_i - y_i^*|

over the section's chart coordinates (every state but the eliminated one: for the
hopper metres, radians, rad/s).  A cell *converges* when ``d <= tol`` at the last
crossing of a completed run; the number of crossings to the first with ``d <= tol`` is
recorded.  Other outcomes are ``low_hop`` (the family's ``lost`` rule: a completed run
whose last crossing has the named state below a fraction of the fixed point's, the
hopper barely leaving the ground), the simulator's status (a violated constraint, Zeno,
non-finite) or ``not_converged``.  This is a sampled estimate of the region of
attraction, not a certificate: a cell between two converging samples is not proven to
converge.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from symhop.engine.observers import Observer
from symhop.models.spec import ModelSpec, StartFamily
from symhop.simulate import simulate

from .sweep import run_tasks

OUTCOMES: tuple[str, ...] = ("converged", "low_hop", "not_converged", "constraint", "zeno",
                             "nonfinite", "max_events")

@dataclass(frozen=True)
class BasinTask:
    """One cell of a basin map (picklable): the model spec itself (law, options,
    parameters), the start's values for its initial-state builder, the fixed point and
    the run settings."""

    model: ModelSpec
    start: tuple[tuple[str, float], ...]
    target: tuple[float, ...]  # x* (full state on the section)
    lost: tuple[str, float] | None = None  # the family's rule (StartFamily.lost)
    t_end: float = 12.0
    step: float | None = None
    tol: float = 1e-3
    segment: float = 3.0  # [s] simulated per piece (early stop between pieces)
    rtol: float | None = None  # engine tolerances (None: symhop.engine.DEFAULT)
    atol: float | None = None


def section_distances(spec: ModelSpec, states: list[np.ndarray],
                      target: np.ndarray) -> list[float]:
    """``d`` (module docstring) at each crossing of the section (its states)."""
    s = spec.the_section()
    j = spec.system.state_names.index(s.eliminate or s.state)
    cols = [i for i in range(spec.system.nx) if i != j]
    return [float(np.max(np.abs(x[cols] - target[cols]))) for x in states]


_OBSERVERS: dict[int, tuple[ModelSpec, tuple[Observer, ...]]] = {}


def _observers(spec: ModelSpec) -> tuple[Observer, ...]:
    """The section observer of ``spec``, made once per worker (not once per cell)."""
    hit = _OBSERVERS.get(id(spec))
    if hit is None or hit[0] is not spec:
        hit = _OBSERVERS[id(spec)] = (spec, (spec.section_observer(),))
    return hit[1]


def basin_cell(task: BasinTask) -> dict[str, Any]:
    """Simulate one cell; returns ``outcome``, ``hops`` (crossings to converge, or -1),
    ``distance``.

    The crossings are the section observer's (located on the engine's dense output).
    The run is simulated in pieces of ``task.segment`` s and stops early once the last
    crossing is within ``tol`` (the rest would only confirm it)."""
    spec = task.model
    system = spec.system
    x = spec.initial_state(dict(task.start))
    target = np.asarray(task.target)
    observers = _observers(spec)
    start = time.perf_counter()
    t0, mode, status, message = 0.0, None, "completed", ""
    crossings: list[np.ndarray] = []
    d: list[float] = []
    while t0 < task.t_end - 1e-9:
        span = min(task.segment, task.t_end - t0)
        traj = simulate(system, x, span, step=task.step, mode=mode, observers=observers,
                        rtol=task.rtol, atol=task.atol)
        crossings += [o.x for o in traj.observations]
        status, message = traj.status.value, traj.message
        t0 += span
        if status != "completed":
            break
        x, mode = traj.x[-1].copy(), system.modes[int(traj.mode[-1])].name
        d = section_distances(spec, crossings, target)
        if d and d[-1] <= task.tol:
            break
    d = section_distances(spec, crossings, target)
    lost = False
    if task.lost is not None and crossings:
        k = system.state_names.index(task.lost[0])
        lost = bool(crossings[-1][k] < task.lost[1] * target[k])
    if status != "completed":
        outcome = status
    elif d and d[-1] <= task.tol:
        outcome = "converged"
    elif lost:
        outcome = "low_hop"
    else:
        outcome = "not_converged"
    hops = next((i + 1 for i, v in enumerate(d) if v <= task.tol), -1)
    return {"outcome": outcome, "hops": hops if outcome == "converged" else -1,
            "distance": d[-1] if d else float("nan"), "apexes": len(d), "t_final": t0,
            "seconds": time.perf_counter() - start, "message": message}


@dataclass
class BasinMap:
    """A basin map: outcome of every cell of a start family and how long it took.

    ``axes = (a, b)`` are the family's keys; ``outcome[i, j]`` is the cell
    ``b = y[i]``, ``a = x[j]`` (rows the second key, columns the first)."""

    controller: str
    axes: tuple[str, str]
    x: np.ndarray  # (n_x,) values of axes[0]
    y: np.ndarray  # (n_y,) values of axes[1]
    outcome: np.ndarray  # (n_y, n_x) of str
    hops: np.ndarray  # (n_y, n_x) int, -1 unless converged
    distance: np.ndarray
    wall_time: float  # [s]
    engine: str
    settings: Mapping[str, Any] = field(default_factory=dict)
    model: str = ""
    family: str = ""

    @property
    def fraction_converged(self) -> float:
        return float(np.mean(self.outcome == "converged"))

    def counts(self) -> dict[str, int]:
        return {o: int(np.sum(self.outcome == o)) for o in OUTCOMES if np.any(self.outcome == o)}

    def radius_estimate(self) -> float | None:
        """Largest sampled ``r`` such that every cell with ``max(|a|, |b|) <= r``
        converged; ``None`` when the cell nearest to the centre did not (a sampled
        estimate, not a certificate)."""
        dist = self.tilt()
        best = None
        for ring in np.unique(dist):  # rings of equal tilt, from the centre out
            if not np.all(self.outcome[dist == ring] == "converged"):
                break
            best = float(ring)
        return best

    def tilt(self) -> np.ndarray:
        """``max(|a|, |b|)`` of every cell, indexed like :attr:`outcome`."""
        a, b = np.meshgrid(self.x, self.y)  # rows b, columns a
        return np.maximum(np.abs(a), np.abs(b))

    def summary(self) -> str:
        """One line: how many cells converged and the largest all-converged square."""
        n, ok = self.outcome.size, int(np.sum(self.outcome == "converged"))
        r = self.radius_estimate()
        head = f"{ok} of {n} cells converged ({100 * ok / n:.1f}%)"
        if r is None:
            return head + "; the cell nearest to the centre did not (sampled, not certified)"
        inside = int(np.sum(self.tilt() <= r))
        a, b = self.axes
        return (head + f"; every sampled start with max(|{a}|, |{b}|) <= {r:.3f} "
                f"converged ({inside} cell{'s' if inside != 1 else ''}; sampled, not certified)")

    def as_dict(self) -> dict:
        """JSON form.  ``outcome[i][j]`` (and ``hops``) is the cell ``axes[0] =
        values[axes[0]][i]``, ``axes[1] = values[axes[1]][j]``: rows the second key of
        the family, columns the first."""
        a, b = self.axes
        return {"model": self.model, "controller": self.controller, "family": self.family,
                "axes": [b, a], "values": {b: self.y.tolist(), a: self.x.tolist()},
                "outcome": self.outcome.tolist(),
                "hops": self.hops.tolist(), "wall_time": self.wall_time, "engine": self.engine,
                "counts": self.counts(), "fraction_converged": self.fraction_converged,
                "radius_estimate": self.radius_estimate(), "settings": dict(self.settings)}


#: the most cells a basin map takes (each is a simulation of t_end seconds)
MAX_BASIN_CELLS = 250_000


def basin_map(spec: ModelSpec, target: np.ndarray, *, family: StartFamily | None = None,
              n: int = 41, extent: float | None = None,
              start: Mapping[str, float] | None = None, t_end: float = 12.0,
              step: float | None = None, tol: float = 1e-3, rtol: float | None = None,
              atol: float | None = None, scheduler: Any = None, workers: int | None = None,
              progress: bool = True) -> BasinMap:
    """The basin map on an ``n x n`` grid of ``[-extent, extent]^2`` of the start family
    (default: the spec's first, :meth:`ModelSpec.start_family`; ``extent`` its own);
    ``start`` sets the builder's other keys (the hopper's ``height``)."""
    fam = family or spec.start_family()
    if len(fam.axes) != 2:
        raise ValueError(f"a basin map needs a family of two keys; {fam.name!r} has "
                         f"{len(fam.axes)}")
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if n * n > MAX_BASIN_CELLS:
        raise ValueError(f"n: at most {MAX_BASIN_CELLS} cells ({int(MAX_BASIN_CELLS ** 0.5)}"
                         f" per axis), got {n} x {n}")
    ext = fam.extent if extent is None else extent
    if not ext > 0:
        raise ValueError(f"extent must be > 0, got {ext}")
    spec.the_section()
    grid = np.linspace(-ext, ext, n) if n > 1 else np.zeros(1)
    base = {**dict(fam.base), **dict(start or {})}
    for k in base:
        if k in fam.axes:
            raise ValueError(f"start: {k!r} is an axis of the family {fam.name!r}")
    spec.initial_state(base)  # a bad key fails here, not in every worker
    tgt = tuple(float(v) for v in np.asarray(target, dtype=float))
    if workers != 1 and n > 1:
        spec.check_picklable()
    a, b = fam.axes
    h = spec.step if step is None else step
    tasks = [BasinTask(spec, tuple(sorted({**base, a: float(va), b: float(vb)}.items())), tgt,
                       fam.lost, t_end, h, tol, rtol=rtol, atol=atol)
             for vb in grid for va in grid]
    begin = time.perf_counter()
    results = run_tasks(basin_cell, tasks, scheduler=scheduler, workers=workers,
                        progress=progress, desc=f"basin {spec.name} {n}x{n}")
    wall = time.perf_counter() - begin
    shape = (n, n)
    engine = (f"dask ({scheduler})" if isinstance(scheduler, str) else "dask"
              ) if scheduler is not None else f"local processes ({workers or 'all cores'})"
    return BasinMap(spec.controller, (a, b), grid, grid,
                    np.array([r["outcome"] for r in results], dtype=object).reshape(shape),
                    np.array([r["hops"] for r in results]).reshape(shape),
                    np.array([r["distance"] for r in results]).reshape(shape), wall, engine,
                    {**base, "t_end": t_end, "step": h, "tol": tol, "rtol": rtol,
                     "atol": atol, "options": dict(spec.options),
                     "params": {p: float(v) for p, v in zip(spec.system.param_names,
                                                            spec.system.params)},
                     "cell_seconds_mean": float(np.mean([r["seconds"] for r in results]))},
                    spec.name, fam.name)
