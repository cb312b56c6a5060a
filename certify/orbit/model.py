"""The return map and orbit analysis of any model spec (:mod:`symhop.models`): one path.

Everything an analysis needs of a model comes through its spec: the section
(:class:`~symhop.models.spec.ReturnSection`, with the chart's eliminated state), the
Newton seed (:meth:`~symhop.models.spec.ModelSpec.seed`), its invariant subsystems and
its families of starting states.  ``symhop orbit`` (:func:`analyse_model`), each cell of
``symhop sweep param`` (:func:`orbit_cell`, the same analysis without the FD check and
the certificate) and the basin (:mod:`certify.orbit.basin`) run this code for every
model, the hopper (whose section is its apex) and a user's alike.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from symhop.engine import EngineConfig
from symhop.models.analysis import post_event_state
from symhop.models.spec import ModelError, ModelSpec, Subsystem
from symhop.simulate import simulate
from symhop.verdict import Verdict

from .cycle import GaitAnalysis, analyse_cycle, finer_config, resolve
from .fixedpoint import FixedPoint, find_fixed_point
from .returnmap import ReturnMap, ReturnMapError, state_section
from .subsystem import SubspaceError, restrict


def return_map(spec: ModelSpec, *, step: float | None = None,
               config: EngineConfig | None = None,
               subsystem: Subsystem | None = None) -> ReturnMap:
    """The return map of ``spec`` on its section: the spec's step (``None``: adaptive)
    unless ``step``, the engine's ``config`` (default :data:`symhop.engine.DEFAULT`);
    of the invariant ``subsystem`` (:func:`~certify.orbit.subsystem.restrict`) if given."""
    s = spec.the_section()
    system = spec.system
    modes = s.modes
    if subsystem is not None:
        system = restrict(system, subsystem.states, modes=subsystem.modes)
        names = {m.name for m in system.modes}
        modes = None if s.modes is None else tuple(m for m in s.modes if m in names)
    section = state_section(system, s.state, s.value, s.direction, modes)
    return ReturnMap(system, section, step=spec.step if step is None else step,
                     t_max=s.t_max, eliminate=s.eliminate or s.state, config=config)


def analyse_model(spec: ModelSpec, *, step: float | None = None,
                  seed: Mapping[str, float] | None = None, guess: np.ndarray | None = None,
                  check_fd: bool = True, check_step: bool = True,
                  certify: bool = True, subsystems: bool = True) -> GaitAnalysis:
    """:func:`certify.orbit.cycle.analyse_cycle` on the spec's return map, from
    ``guess``, or the spec's seed (:meth:`ModelSpec.seed` of ``seed``: the section's
    guess by default); then the cycle of each invariant subsystem of the spec, from the
    full fixed point restricted to it (``subsystems=False``: not)."""
    x0 = np.asarray(spec.seed(seed) if guess is None else guess, dtype=float)
    h = spec.step if step is None else step
    result = analyse_cycle(lambda hh, cfg=None: return_map(spec, step=hh, config=cfg), x0,
                           step=h, check_fd=check_fd, check_step=check_step,
                           certify=certify, controller=spec.controller, model=spec.name)
    if not subsystems or not spec.subsystems:
        return result
    start = time.perf_counter()
    found = []
    names = spec.system.state_names
    for sub in spec.subsystems:
        title = sub.description or f"{sub.name} subsystem ({', '.join(sub.states)})"
        x_sub = result.full.x if result.full.converged else x0
        try:
            sub_map = return_map(spec, step=h, subsystem=sub)
            fp: FixedPoint | None = find_fixed_point(
                sub_map, np.array([x_sub[names.index(n)] for n in sub.states]))
            if check_step and fp is not None and fp.converged:  # its resolution
                finer = return_map(spec, step=None if h is None else h / 2,
                                   config=None if h is not None else finer_config(),
                                   subsystem=sub)
                half = find_fixed_point(finer, fp.x)
                if half.converged:
                    fp = resolve(fp, sub_map,
                                 float(np.max(np.abs(half.multipliers - fp.multipliers))),
                                 float(np.max(np.abs(half.jacobian - fp.jacobian))))
        except (ReturnMapError, SubspaceError, ValueError):
            fp = None
        found.append((sub.name, title, fp))
    return replace(result, subsystems=tuple(found),
                   seconds=result.seconds + time.perf_counter() - start)


def section_title(spec: ModelSpec) -> str:
    """The title of the full model's verdict: the model and its section."""
    s = spec.the_section()
    dim = spec.system.nx - 1
    return f"{spec.name} ({s.title} section, {dim}-D chart)"


def format_fixed_point(fp: FixedPoint, title: str) -> list[str]:
    """Human-readable lines for ``symhop orbit``: every multiplier with its resolution."""
    lines = [f"{title}: {fp.stability}"]
    lines.append(f"  fixed point ({fp.message}): " + ", ".join(
        f"{n}={v:.10g}" for n, v in zip(fp.state_names, fp.x)))
    lines.append(f"  period {fp.period:.12g} s; modes: {' -> '.join(fp.modes)}")
    res = fp.resolution
    bound = (f"error bound {res:.1e}" if res == res else
             "resolution not measured (the accuracy check did not run)")
    lines.append("  nontrivial multipliers (chart " + ", ".join(fp.chart_names)
                 + f"; {fp.multiplier_source}; {bound}):")
    for z in fp.multipliers:
        if fp.resolved(abs(z)):
            lines.append(f"    {z.real:+.10e} {z.imag:+.3e}i   |lambda| = {abs(z):.10g}")
        else:
            lines.append(f"    |lambda| < {res:.1e} (below what the run resolves)")
    lines.append(f"  spectral radius {fp.modulus_text(fp.spectral_radius, '.10g')}; trivial "
                 f"multiplier {fp.trivial.real:.12g} (|M f - f|/|f| = "
                 f"{fp.flow_invariance:.1e})")
    if not fp.differentiable:
        lines.append("  NOT differentiable: " + "; ".join(fp.reasons))
    return lines


def cycle_events(spec: ModelSpec, fp: FixedPoint, *, step: float | None = None) -> list[dict]:
    """The events of one period of the cycle through ``fp`` with the state just after
    each (a plain simulation of one period from the fixed point): where a walker's
    published fixed point lives, on the post-impact surface."""
    if not fp.converged:
        return []
    h = spec.step if step is None else step
    traj = simulate(spec.system, fp.x, fp.period, step=None if h is None else min(h, fp.period))
    names = spec.system.state_names
    out = []
    for k, ev in enumerate(traj.events):
        after = post_event_state(traj, k)
        out.append({"time": float(ev.time), "guards": list(ev.guards),
                    "state_after": None if after is None else
                    {n: float(v) for n, v in zip(names, after)}})
    return out


# -- parameter sweeps ---------------------------------------------------------------

@dataclass(frozen=True)
class OrbitTask:
    """One orbit analysis of a parameter sweep (picklable): the model with the swept
    value applied, the Newton start on its section and the step."""

    model: ModelSpec
    guess: tuple[float, ...]
    step: float | None = None


@dataclass(frozen=True)
class OrbitCell:
    """One cell of a parameter sweep: the cycle's verdict and its numbers (NaN if none)."""

    converged: bool
    verdict: Verdict  # see certify.orbit.fixedpoint; undecided when the map failed
    stability: str  # the verdict in words, or the error that left the cell without one
    spectral_radius: float
    moduli: tuple[float, ...]  # |lambda| of the nontrivial multipliers
    period: float  # [s]
    state: tuple[tuple[str, float], ...] = ()  # the fixed point on the section, by name
    resolution: float = float("nan")  # the error bound of the multipliers
    message: str = ""  # Newton's, or why there is no cycle

    def resolved(self, value: float) -> bool:
        return not (self.resolution == self.resolution) or abs(value) > self.resolution

    def as_dict(self) -> dict[str, Any]:
        ok = [self.resolved(m) for m in self.moduli]
        below = None if self.resolution != self.resolution else self.resolution
        rho_ok = self.resolved(self.spectral_radius)
        return {"converged": self.converged, "verdict": self.verdict.value,
                "stability": self.stability, "message": self.message,
                "spectral_radius": self.spectral_radius if rho_ok else None,
                "spectral_radius_below": None if rho_ok else below,
                "moduli": [m if r else None for m, r in zip(self.moduli, ok)],
                "moduli_below": [None if r else below for r in ok],
                "multiplier_resolution": self.resolution,
                "period": self.period, "state": dict(self.state)}


def orbit_cell(task: OrbitTask) -> OrbitCell:
    """The cycle for one parameter setting: :func:`analyse_model` without the FD check
    and the certificate (so the same Newton, convergence test, resolution and verdict as
    ``symhop orbit``); errors become data."""
    spec = task.model
    nan = float("nan")
    try:
        result = analyse_model(spec, step=task.step, guess=np.asarray(task.guess),
                               check_fd=False, certify=False, subsystems=False)
    except (ReturnMapError, ModelError, ValueError) as exc:
        return OrbitCell(False, Verdict.UNDECIDED, f"error: {exc}", nan, (), nan, (), nan,
                         str(exc))
    fp = result.full
    if not fp.converged:
        return OrbitCell(False, Verdict.UNDECIDED, fp.stability, nan, (), nan,
                         tuple(zip(spec.system.state_names, (float(v) for v in fp.x))), nan,
                         fp.message)
    return OrbitCell(True, fp.verdict, fp.stability, fp.spectral_radius,
                     tuple(float(abs(z)) for z in fp.multipliers), fp.period,
                     tuple(zip(spec.system.state_names, (float(v) for v in fp.x))),
                     fp.resolution, fp.message)


@dataclass(frozen=True)
class ParamSweep:
    """Spectral radius of a model's cycle against one parameter."""

    controller: str
    name: str
    values: np.ndarray
    results: list[OrbitCell]
    wall_time: float
    engine: str
    model: str = ""
    section: str = ""  # what the map's section is called (the hopper's: apex)
    unit: str = ""  # the swept parameter's unit

    @property
    def spectral_radius(self) -> np.ndarray:
        return np.array([r.spectral_radius for r in self.results])

    def as_dict(self) -> dict[str, Any]:
        return {"model": self.model, "controller": self.controller, "parameter": self.name,
                "unit": self.unit, "section": self.section,
                "values": self.values.tolist(), "results": [r.as_dict() for r in self.results],
                "converged": sum(r.converged for r in self.results),
                "wall_time": self.wall_time, "engine": self.engine}


#: the most values a parameter sweep takes (each is a Newton solve and its check)
MAX_SWEEP_VALUES = 10_000


def param_sweep(spec: ModelSpec, name: str, values: Any, *,
                seed: Mapping[str, float] | None = None, step: float | None = None,
                scheduler: Any = None, workers: int | None = None,
                progress: bool = True) -> ParamSweep:
    """:func:`orbit_cell` for ``name = v`` over ``values``, from the spec's seed
    (:meth:`ModelSpec.seed` of ``seed``); ``step``: a fixed step (default the spec's)."""
    from .sweep import run_tasks

    if name not in spec.system.param_names:
        raise ValueError(f"parameter must be one of {', '.join(spec.system.param_names)}, "
                         f"got {name!r}")
    vals = np.asarray(values, dtype=float).reshape(-1)
    if not vals.size or not np.all(np.isfinite(vals)):
        raise ValueError("values must be a non-empty list of finite numbers")
    if vals.size > MAX_SWEEP_VALUES:
        raise ValueError(f"values: at most {MAX_SWEEP_VALUES} per sweep, got {vals.size}")
    section = spec.the_section()
    specs = [spec.with_params({name: float(v)}) for v in vals]
    guess = tuple(float(v) for v in spec.seed(seed))
    if workers != 1 and len(specs) > 1:
        spec.check_picklable()
    h = spec.step if step is None else step
    tasks = [OrbitTask(s, guess, h) for s in specs]
    start = time.perf_counter()
    results = run_tasks(orbit_cell, tasks, scheduler=scheduler, workers=workers,
                        progress=progress, desc=f"sweep {name}")
    engine = "dask" if scheduler is not None else f"local processes ({workers or 'all cores'})"
    unit = next((p.unit for p in spec.parameters if p.name == name), "")
    return ParamSweep(spec.controller, name, vals, results, time.perf_counter() - start, engine,
                      spec.name, section.title, unit)
