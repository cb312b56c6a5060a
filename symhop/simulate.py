"""The event-exact simulator: one function, :func:`simulate`, returning a :class:`Trajectory`.

Each mode's smooth closed-loop flow is integrated with fixed RK8 steps (see
:mod:`symhop.kernel`); no ``sign()`` is ever integrated.  When a guard of the current
mode changes sign inside a step, the crossing time is found by safeguarded Newton
iteration on the step length (the derivative of the guard along the flow is exact),
to ``|dt| < 1e-13 s``.  Every guard that is zero at that instant (to ``event_tol``
seconds of travel) and falling joins the same *bag* of simultaneous events, which
the DEVS :class:`~symhop.devs.Supervisor` takes in one transition.  Guards of the new
mode that are already past zero fire at once (a cascade at the same instant);
endless cascades and ever-shorter dwell times stop the run with status ``ZENO``.
"""

from __future__ import annotations

import csv
import enum
import io
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from .devs import Supervisor, Transition
from .hybrid import HybridSystem, HybridSystemError
from .kernel import Kernel, as_column, build_kernel, compiler_available


class Status(enum.Enum):
    """Why a run stopped."""

    COMPLETED = "completed"  # reached t_end
    ZENO = "zeno"  # chattering: ever shorter dwell times or an endless cascade
    CONSTRAINT = "constraint"  # a physical-validity constraint failed (see message)
    MAX_EVENTS = "max_events"
    NONFINITE = "nonfinite"  # the state became NaN or infinite


@dataclass(frozen=True)
class Event:
    """A bag of simultaneous guard crossings taken as one transition."""

    time: float
    source: str
    target: str
    guards: tuple[str, ...]
    labels: tuple[str, ...]
    values: tuple[float, ...]  # guard values at ``time`` (zero to the localisation error)


@dataclass
class Trajectory:
    """A simulated run: samples, modes, events and the reason it stopped."""

    system: HybridSystem
    params: np.ndarray
    t: np.ndarray  # (N,)
    x: np.ndarray  # (N, nx)
    mode: np.ndarray  # (N,) mode index of each sample (after the transition at an event)
    events: list[Event]
    transitions: list[Transition]
    status: Status
    message: str
    step: float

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
        """Write ``.npz`` or ``.csv`` atomically (a temporary file renamed into place)."""
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".npz", ".csv"):
            raise ValueError(f"output file must end in .npz or .csv, got {path.name!r}")
        names, data = self.columns()
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=suffix, prefix=".tmp-")
        try:
            with os.fdopen(fd, "wb") as fh:
                if suffix == ".npz":
                    np.savez(fh, t=self.t, x=self.x, mode=self.mode,
                             state_names=np.array(self.system.state_names),
                             mode_names=np.array([m.name for m in self.system.modes]),
                             event_times=np.array([e.time for e in self.events]),
                             status=np.array(self.status.value))
                else:
                    text = io.StringIO()
                    writer = csv.writer(text)
                    writer.writerow(names)
                    writer.writerows(data.tolist())
                    fh.write(text.getvalue().encode())
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        return path


_KERNELS: dict[tuple[int, str], tuple[HybridSystem, Kernel]] = {}


def kernel_for(system: HybridSystem, backend: str = "auto") -> Kernel:
    """The kernel of ``system`` for ``backend``, built once per process and system."""
    if backend == "auto":
        backend = "c" if compiler_available() else "vm"
    key = (id(system), backend)
    hit = _KERNELS.get(key)
    if hit is None or hit[0] is not system:
        hit = (system, build_kernel(system, backend=backend))
        _KERNELS[key] = hit
    return hit[1]


@dataclass
class _Run:
    kernel: Kernel
    p: np.ndarray
    event_tol: float
    ts: list[np.ndarray] = field(default_factory=list)
    xs: list[np.ndarray] = field(default_factory=list)
    ms: list[np.ndarray] = field(default_factory=list)

    def record(self, t: np.ndarray, x: np.ndarray, m: int) -> None:
        self.ts.append(np.atleast_1d(t))
        self.xs.append(np.atleast_2d(x))
        self.ms.append(np.full(np.size(t), m, dtype=int))

    def point(self, m: int, x: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x1, g, gd = self.kernel.point(m, x, self.p, tau)
        return as_column(x1), as_column(g), as_column(gd)

    def guards(self, m: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g, gd = self.kernel.guards(m, x, self.p)
        return as_column(g), as_column(gd)

    def localise(self, m: int, x: np.ndarray, rows: np.ndarray, g0: np.ndarray,
                 g1: np.ndarray, h: float) -> float:
        """Earliest ``tau`` in ``(0, h]`` where one of ``rows`` reaches zero."""
        best = h
        for r in rows:
            lo, hi = 0.0, h
            flo, fhi = g0[r], g1[r]
            if flo <= 0.0:
                # at zero and rising (a fresh bounce): the root is the return to zero,
                # bracket it from a short time in where the guard is positive
                lo = 0.5 * hi
                while lo > 1e-18:
                    flo = self.point(m, x, lo)[1][r]
                    if flo > 0.0:
                        break
                    lo *= 0.25
                else:
                    best = min(best, 0.0)
                    continue

            def along(tau: float, r: int = r) -> tuple[float, float]:
                _, g, gd = self.point(m, x, tau)
                return g[r], gd[r]

            tau = bracketed_newton(along, lo, hi, flo, fhi)
            best = min(best, tau)
        return best

    def bag(self, g: np.ndarray, gd: np.ndarray, nrow: int) -> np.ndarray:
        """Rows that fire now: at zero (to ``event_tol`` s of travel) and falling, or past
        zero by more than that band.  A guard inside the band but rising does not fire:
        it is a leg that has just touched (or left) a hair before its neighbour."""
        g, gd = g[:nrow], gd[:nrow]
        band = self.event_tol * np.abs(gd) + 1e-13
        near = np.abs(g) <= band
        return np.flatnonzero((g < -band) | (near & (gd < 0.0)))


def bracketed_newton(along: Callable[[float], tuple[float, float]], lo: float, hi: float,
                     flo: float, fhi: float, iterations: int = 60) -> float:
    """A root of ``phi`` in ``[lo, hi]`` given ``phi(lo) = flo > 0 >= fhi = phi(hi)``.

    ``along(tau)`` returns ``(phi(tau), phi'(tau))``.  Newton steps from the secant
    point, kept inside the shrinking bracket (bisection when a step leaves it), until
    the step or the bracket is below 1e-15.  The C locator of :mod:`symhop.kernel`
    runs the same iteration.
    """
    tau = lo + (hi - lo) * flo / (flo - fhi) if flo != fhi else 0.5 * (lo + hi)
    for _ in range(iterations):
        val, slope = along(tau)
        if val > 0.0:
            lo = tau
        else:
            hi = tau
        new = tau - val / slope if slope != 0.0 else 0.5 * (lo + hi)
        if not lo <= new <= hi:
            new = 0.5 * (lo + hi)
        done = abs(new - tau) < 1e-15 or hi - lo < 1e-15
        tau = new
        if done:
            break
    return tau


def simulate(
    system: HybridSystem,
    x0: np.ndarray | list[float],
    t_end: float,
    *,
    params: np.ndarray | Mapping[str, float] | None = None,
    mode: str | None = None,
    step: float = 5e-4,
    max_events: int = 100_000,
    event_tol: float = 1e-10,
    zeno_dwell: float = 1e-9,
    zeno_count: int = 10,
    backend: str = "auto",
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
    step : float
        Fixed RK8 step in seconds, in ``(0, t_end]``.
    max_events : int
        Stop with ``MAX_EVENTS`` after this many transitions.
    event_tol : float
        Guards that reach zero within this many seconds of the first are simultaneous.
    zeno_dwell, zeno_count : float, int
        ``zeno_count`` consecutive dwell times shorter than ``zeno_dwell`` s mean Zeno.
    backend : {"auto", "c", "vm"}
        See :mod:`symhop.kernel`.
    on_event : callable, optional
        Called with each :class:`Event` as it happens.
    """
    x = np.asarray(x0, dtype=float).reshape(-1)
    if x.size != system.nx:
        raise HybridSystemError(
            f"x0 has {x.size} entries, system {system.name!r} has {system.nx} states")
    if not np.all(np.isfinite(x)):
        raise HybridSystemError(f"x0 is not finite: {x.tolist()}")
    if not (math.isfinite(t_end) and t_end > 0):
        raise HybridSystemError(f"t_end must be a finite number > 0, got {t_end}")
    if not (math.isfinite(step) and 0 < step <= t_end):
        raise HybridSystemError(f"step must be in (0, t_end={t_end}], got {step}")
    if isinstance(params, Mapping):
        p = system.param_vector(params)
    elif params is None:
        p = system.params.copy()
    else:
        p = np.asarray(params, dtype=float).reshape(-1)
        if p.size != system.npar or not np.all(np.isfinite(p)):
            raise HybridSystemError(f"params must be {system.npar} finite numbers")
    mode = system.mode_of(x, p) if mode is None else mode
    m = system.mode_index(mode)
    kernel = kernel_for(system, backend)
    slots = kernel.guard_slots
    run = _Run(kernel, p, event_tol)
    supervisor = Supervisor(system, mode)
    events: list[Event] = []
    t, last_event, short = 0.0, -math.inf, 0
    status, message = Status.COMPLETED, f"reached t_end = {t_end} s"
    run.record(np.array(t), x, m)

    def transition(x: np.ndarray, g: np.ndarray,
                   rows: np.ndarray) -> tuple[np.ndarray, int, Status | None, str]:
        """Take the bag ``rows`` of mode ``m`` at state ``x``; returns the new
        ``(x, m, status, message)``, with ``status`` set when the run must stop."""
        nonlocal m, last_event, short
        for depth in range(4 * kernel.n_guard + 4):
            kinds = [slots[m][r] for r in rows]
            broken = [name for kind, name in kinds if kind == "constraint"]
            if broken:
                mode_ = system.modes[m]
                msgs = [c.message or c.name for c in mode_.constraints if c.name in broken]
                return x, m, Status.CONSTRAINT, "; ".join(msgs)
            guards = [next(gg for gg in system.guards if gg.name == name) for _, name in kinds]
            for guard in guards:
                if guard.reset is not None:
                    x = as_column(guard.reset(x, p))
            source = system.modes[m].name
            target = supervisor.receive(t, [gg.label for gg in guards])
            event = Event(t, source, target, tuple(gg.name for gg in guards),
                          tuple(gg.label for gg in guards), tuple(float(g[r]) for r in rows))
            events.append(event)
            if on_event is not None:
                on_event(event)
            m = system.mode_index(target)
            if depth == 0:
                short = short + 1 if t - last_event < zeno_dwell else 0
                last_event = t
            g, gd = run.guards(m, x)
            rows = run.bag(g, gd, len(slots[m]))
            if rows.size == 0:
                return x, m, None, ""
        recent = ", ".join(dict.fromkeys(lab for e in events[-8:] for lab in e.labels))
        return x, m, Status.ZENO, f"endless cascade of events at t = {t:.12g} s ({recent})"

    # guards already firing at the start
    g, gd = run.guards(m, x)
    rows = run.bag(g, gd, len(slots[m]))
    if rows.size:
        x, m, stop, why = transition(x, g, rows)
        if stop is not None:
            status, message, t_end = stop, why, t
    while t < t_end - 1e-12 * max(1.0, t_end):
        nrow = len(slots[m])
        n_full = int(math.floor((t_end - t) / step + 1e-9))
        if n_full == 0:
            h_last = t_end - t
            x1, g1, _ = run.point(m, x, h_last)
            X, G, h, n = x1[:, None], g1[:, None], h_last, 1
        else:
            X, G = kernel.advance(m, x, p, step, n_full, nrow)
            h, n = step, X.shape[1]
        Gr = G[:nrow, :n]
        hit = np.flatnonzero((Gr <= 0.0).any(axis=0)) if nrow else np.array([], dtype=int)
        bad = np.flatnonzero(~np.isfinite(X[:, :n]).all(axis=0))
        if bad.size and (not hit.size or bad[0] <= hit[0]):
            j = int(bad[0])
            run.record(t + h * np.arange(1, j + 1), X[:, :j].T, m)
            status, message = Status.NONFINITE, f"state not finite after t = {t + h * j:.6g} s"
            break
        if not hit.size:
            run.record(t + h * np.arange(1, n + 1), X[:, :n].T, m)
            x, t = X[:, n - 1].copy(), t + h * n
            continue
        j = int(hit[0])
        if j:
            run.record(t + h * np.arange(1, j + 1), X[:, :j].T, m)
            x, t = X[:, j - 1].copy(), t + h * j
        g0, _ = run.guards(m, x)
        if kernel.driver is not None:
            tau = kernel.driver.locate(m, x, p, h, nrow, g0, G[:, j])
        else:
            tau = run.localise(m, x, np.flatnonzero(Gr[:, j] <= 0.0), g0, G[:, j], h)
        if tau > 0.0:
            x, g, gd = run.point(m, x, tau)
        else:
            g, gd = run.guards(m, x)
        t += tau
        run.record(np.array(t), x, m)
        rows = run.bag(g, gd, nrow)
        if not rows.size:  # the root row itself, even if it sits a hair above zero
            rows = np.array([int(np.argmin(np.where(np.arange(g.size) < nrow, g, np.inf)))])
        x, m, stop, why = transition(x, g, rows)
        run.ms[-1][-1] = m
        run.xs[-1][-1] = x
        if stop is not None:
            status, message = stop, why
            break
        if short >= zeno_count:
            status = Status.ZENO
            message = (f"{short} consecutive dwell times under {zeno_dwell:g} s "
                       f"before t = {t:.12g} s")
            break
        if len(events) >= max_events:
            status, message = Status.MAX_EVENTS, f"stopped after {len(events)} events"
            break
    return Trajectory(
        system, p, np.concatenate(run.ts), np.vstack(run.xs), np.concatenate(run.ms),
        events, supervisor.log, status, message, step,
    )
