"""The return map of a hybrid system on a Poincare section, with its exact Jacobian.

A *section* is ``{x : s(x, p) = 0}`` crossed in a given direction, optionally only in
some modes (the apex of a hopper: ``zdot`` falls through 0 in flight).  From a point
``x0`` on the section the flow is followed, mode by mode, through every guard event,
until it crosses the section again at ``x1 = P(x0)`` after the return time ``T``.

The Jacobian is assembled from exact pieces (no finite differences):

* in each mode, the state-transition matrix ``Phi``, integrated with the state by the
  engine (:mod:`symhop.engine`, variational equations ``Phi' = DF Phi`` under the same
  error control);
* at each event with guard ``g``, reset ``R``, pre-event flow ``f-`` at ``x-`` and
  post-event flow ``f+`` at ``x+ = R(x-)``, the saltation matrix

  .. math:: S = DR + \\frac{(f^+ - DR\\, f^-)\\, Dg}{Dg\\, f^-};

* at the section, the projection ``Pi = I - f ds / (ds f)`` that accounts for the
  change of the return time.

The monodromy matrix is ``M = Phi_k S_k ... S_1 Phi_0`` and ``DP = Pi M`` (``n x n``,
with ``DP f(x0) = 0`` at a fixed point).  In the chart ``y`` = all states but one
(``x_j``, with ``ds/dx_j != 0``, is recovered from ``s = 0``) the map's Jacobian is
``A = C DP B``, ``C`` dropping row ``j`` and ``B = dx/dy`` on the section.

Simultaneous events (a bag of ``k`` guards crossing at one instant, as when the four
legs of a level hopper touch down together) are taken as ``k`` events in a row through
the intermediate modes; each of the ``k!`` orders gives a saltation product.  If they
all agree the map is differentiable there; if not it is only piecewise differentiable
and every distinct product is kept (:attr:`Passage.pieces`).  If a guard of the bag is
not at zero in an intermediate mode the perturbed flows change mode sequence for a
finite time, and the map is flagged not differentiable with the reason.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Mapping

import casadi as ca
import numpy as np

from symhop.engine import DEFAULT, EngineConfig, Observer, Status, compiled
from symhop.hybrid import HybridSystem
from symhop.simulate import events_of, message_of

from .saltation import EventRecord, SaltationError, Saltations, col
from .section import Section, state_section

__all__ = ["MapPoint", "Passage", "ReturnMap", "ReturnMapError", "Section", "state_section"]


class ReturnMapError(ValueError):
    """The return map is undefined at this point; the message says why."""


@dataclass
class Passage:
    """The flow from ``x0`` on the section to its next crossing ``x1``."""

    x0: np.ndarray
    x1: np.ndarray
    time: float
    modes: list[str]
    events: list[EventRecord]
    monodromy: np.ndarray | None  # M, the nominal product
    dP: np.ndarray | None  # Pi M
    factors: list[list[np.ndarray]] = field(default_factory=list)
    projection: np.ndarray | None = None
    flow0: np.ndarray | None = None  # f(x0) in the starting mode
    #: range (max - min) of each state over the passage's samples, its ends and the
    #: states at its events: the size of the orbit
    extent: np.ndarray | None = None

    @property
    def differentiable(self) -> bool:
        """Every bag smooth with one saltation product (``False`` for a passage computed
        without the Jacobian: its saltations were not chained)."""
        return all(e.smooth and len(e.saltations) == 1 for e in self.events)

    @property
    def reasons(self) -> list[str]:
        out = []
        for e in self.events:
            if not e.smooth:
                out.append(f"t = {e.event.time:.6g} s: {e.reason}")
            elif len(e.saltations) > 1:
                out.append(f"t = {e.event.time:.6g} s: {len(e.saltations)} distinct saltation "
                           f"products over the {e.orders} orders of {', '.join(e.event.guards)}")
        return out

    def pieces(self, limit: int = 4096) -> list[np.ndarray]:
        """Every distinct ``Pi M`` over the choices of saltation product (at most ``limit``)."""
        if self.projection is None:
            raise ReturnMapError("the passage was computed without the Jacobian")
        count = math.prod(len(c) for c in self.factors)
        if count > limit:
            raise ReturnMapError(f"{count} pieces exceed the limit {limit}")
        out: list[np.ndarray] = []
        for combo in itertools.product(*self.factors):
            m = np.eye(self.x0.size)
            for factor in combo:
                m = factor @ m
            d = self.projection @ m
            if not any(np.allclose(d, q, rtol=1e-9, atol=1e-12) for q in out):
                out.append(d)
        return out


@dataclass(frozen=True)
class MapPoint:
    """The return map at ``y`` in chart coordinates, with its Jacobian ``A``."""

    y0: np.ndarray
    y1: np.ndarray
    passage: Passage
    jacobian: np.ndarray | None  # A = C Pi M B
    chart_B: np.ndarray
    chart_C: np.ndarray

    def jacobian_pieces(self) -> list[np.ndarray]:
        return [self.chart_C @ d @ self.chart_B for d in self.passage.pieces()]


class ReturnMap:
    """The return map of ``system`` on ``section`` (see the module docstring).

    Parameters
    ----------
    system : HybridSystem
    section : Section
    params : mapping or array, optional
        Parameter overrides by name, or the full vector.
    config : EngineConfig, optional
        Engine tolerances (:data:`symhop.engine.DEFAULT`); ``step`` and ``event_tol``
        override its fields.
    step : float, optional
        A fixed step [s] instead of adaptive steps (only when asked for).
    t_max : float
        Give up when the section is not reached within ``t_max`` s.
    eliminate : str, optional
        The state recovered from ``s = 0`` in the chart; by default the one with the
        largest ``|ds/dx_j|`` at the first point evaluated.
    event_tol : float, optional
        Guards at zero within ``event_tol`` s of travel are simultaneous (as the simulator).
    max_events : int
        Give up after this many events in one passage.
    """

    def __init__(self, system: HybridSystem, section: Section, *,
                 params: Mapping[str, float] | np.ndarray | None = None,
                 config: EngineConfig | None = None, step: float | None = None,
                 t_max: float = 60.0, eliminate: str | None = None,
                 event_tol: float | None = None, max_events: int = 1000) -> None:
        if step is not None and not (math.isfinite(step) and step > 0):
            raise ValueError(f"step must be a finite number > 0 (or None: adaptive), got {step}")
        if not (math.isfinite(t_max) and t_max > 0):
            raise ValueError(f"t_max must be a finite number > 0, got {t_max}")
        if section.modes is not None:
            for name in section.modes:
                system.mode_index(name)
        changes: dict[str, object] = {"max_events": max_events}
        if step is not None:
            changes["fixed_step"] = step
        if event_tol is not None:
            changes["event_tol"] = event_tol
        self.config = (config or DEFAULT).with_(**changes)
        self.system, self.section, self.t_max = system, section, t_max
        if isinstance(params, Mapping) or params is None:
            self.p = system.param_vector(params)
        else:
            self.p = np.asarray(params, dtype=float).reshape(-1)
            if self.p.size != system.npar or not np.all(np.isfinite(self.p)):
                raise ValueError(f"params must be {system.npar} finite numbers")
        self._sigma = section.oriented(system)
        self._observer = Observer(section.name, self._sigma, section.modes, terminal=True)
        x = ca.SX.sym("x", system.nx)
        p = ca.SX.sym("p", system.npar)
        self._dsigma = ca.Function("dsigma", [x, p], [self._sigma(x, p),
                                                     ca.jacobian(self._sigma(x, p), x)])
        self.saltations = Saltations(system, self.p)
        self.eliminate: int | None = None
        self._m0 = 0
        if eliminate is not None:
            if eliminate not in system.state_names:
                raise ValueError(f"eliminate must be one of {', '.join(system.state_names)}, "
                                 f"got {eliminate!r}")
            self.eliminate = system.state_names.index(eliminate)

    @property
    def step(self) -> float | None:
        """The fixed step [s], or ``None`` (adaptive)."""
        return self.config.fixed_step

    def flow(self, m: int) -> ca.Function:
        """The closed-loop flow ``F(x, p)`` of mode ``m``."""
        return self.saltations.flow(m)

    # -- chart -----------------------------------------------------------------------
    def _choose_chart(self, x: np.ndarray) -> None:
        if self.eliminate is None:
            _, ds = self._dsigma(x, self.p)
            ds = col(ds)
            if not np.any(ds):
                raise ReturnMapError("the section function has zero gradient at x0")
            self.eliminate = int(np.argmax(np.abs(ds)))

    def coords(self, x: np.ndarray) -> np.ndarray:
        """Chart coordinates ``y`` of a point ``x`` on the section."""
        x = np.asarray(x, dtype=float).reshape(-1)
        self._choose_chart(x)
        assert self.eliminate is not None
        return np.delete(x, self.eliminate)

    def lift(self, y: np.ndarray, guess: float = 0.0) -> np.ndarray:
        """The point of the section with chart coordinates ``y`` (Newton on ``x_j``)."""
        y = np.asarray(y, dtype=float).reshape(-1)
        if self.eliminate is None:
            raise ReturnMapError("the chart is chosen at the first point: call coords(x) first")
        j = self.eliminate
        x = np.insert(y, j, guess)
        for _ in range(50):
            s, ds = self._dsigma(x, self.p)
            s, dsj = float(s), float(col(ds)[j])
            if dsj == 0.0:
                raise ReturnMapError(f"ds/d{self.system.state_names[j]} = 0: the chart fails")
            dx = s / dsj
            x[j] -= dx
            if abs(dx) <= 1e-15 * max(1.0, abs(x[j])):
                return x
        raise ReturnMapError("could not put the point on the section (Newton on x_j failed)")

    def chart(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(B, C)``: ``dx/dy`` on the section at ``x``, and the row selection ``y = C x``."""
        j, n = self.eliminate, self.system.nx
        if j is None:
            raise ReturnMapError("chart() needs the section coordinates: call coords() or "
                                 "lift() first")
        _, ds = self._dsigma(x, self.p)
        ds = col(ds)
        keep = [i for i in range(n) if i != j]
        B = np.zeros((n, n - 1))
        for c, i in enumerate(keep):
            B[i, c] = 1.0
            B[j, c] = -ds[i] / ds[j]
        return B, np.eye(n)[keep]

    # -- the map ---------------------------------------------------------------------
    def __call__(self, y: np.ndarray) -> np.ndarray:
        return self.evaluate(y, jacobian=False).y1

    def evaluate(self, y: np.ndarray, *, jacobian: bool = True, mode: str | None = None,
                 guess: float = 0.0) -> MapPoint:
        """``P(y)`` and, with ``jacobian``, its exact Jacobian ``A``."""
        x0 = self.lift(y, guess)
        passage = self.passage(x0, jacobian=jacobian, mode=mode)
        B, C = self.chart(x0)
        A = None if passage.dP is None else C @ passage.dP @ B
        return MapPoint(np.asarray(y, dtype=float).reshape(-1), self.coords(passage.x1), passage,
                        A, B, C)

    def jacobian_fd(self, y: np.ndarray, eps: float = 1e-6, mode: str | None = None) -> np.ndarray:
        """Central finite differences of the map (the cross-check of the exact Jacobian)."""
        y = np.asarray(y, dtype=float).reshape(-1)
        cols = []
        for i in range(y.size):
            e = np.zeros_like(y)
            e[i] = eps * max(1.0, abs(y[i]))
            plus = self.evaluate(y + e, jacobian=False, mode=mode).y1
            minus = self.evaluate(y - e, jacobian=False, mode=mode).y1
            cols.append((plus - minus) / (2 * e[i]))
        return np.column_stack(cols)

    def passage(self, x0: np.ndarray, *, jacobian: bool = True,
                mode: str | None = None) -> Passage:
        """Follow the flow from ``x0`` to its next crossing of the section (one engine run,
        with the state-transition matrix when ``jacobian``)."""
        system, p = self.system, self.p
        x = np.asarray(x0, dtype=float).reshape(-1).copy()
        if x.size != system.nx or not np.all(np.isfinite(x)):
            raise ReturnMapError(f"x0 must be {system.nx} finite numbers, got {x.tolist()}")
        self._choose_chart(x)
        m = system.mode_index(mode) if mode is not None else system.mode_index(
            system.mode_of(x, p))
        self._m0 = m
        model = compiled(system, (self._observer,), variational=jacobian)
        raw = model.run(x, p, m, self.t_max, self.config)
        if raw.status is Status.COMPLETED:
            raise ReturnMapError(f"no crossing of the section {self.section.name!r} "
                                 f"within t_max = {self.t_max} s")
        if raw.status is not Status.OBSERVER:
            why = message_of(system, model.layout, raw, self.config, events_of(
                system, model.layout, raw), self.t_max, p)
            raise ReturnMapError(f"the flow stopped before the section ({raw.status.value}): "
                                 f"{why}")
        n, nx = raw.n_events, system.nx
        if n > raw.events.t.size:
            raise ReturnMapError(f"more than {self.config.max_events} events before the section")
        x1, m1 = raw.z[:nx].copy(), raw.mode
        self._check_section_alone(m1, x1, raw.t)
        modes = [system.modes[m].name]
        events: list[EventRecord] = []
        factors: list[list[np.ndarray]] = []
        layout = model.layout
        for i, event in enumerate(events_of(system, layout, raw)):
            src = int(raw.events.source[i])
            if not jacobian:  # the engine's bag and target; no saltation products
                events.append(EventRecord(event, (), 0, True,
                                          "saltations not computed (jacobian=False)"))
                modes.append(event.target)
                continue
            guards = [system.guards[layout.rows[src][int(r)].ref] for r in raw.events.rows[i]]
            try:
                record, _, target = self.saltations.bag(src, raw.events.x_before[i], event,
                                                        guards)
            except SaltationError as exc:
                raise ReturnMapError(str(exc)) from None
            if target != int(raw.events.target[i]):
                raise ReturnMapError(f"the bag at t = {raw.events.t[i]:.6g} s ends in "
                                     f"{system.modes[target].name!r} here but in "
                                     f"{system.modes[int(raw.events.target[i])].name!r} in "
                                     "the engine")
            events.append(record)
            if jacobian and raw.events.phi is not None:
                factors.append([raw.events.phi[i]])
            factors.append(list(record.saltations))
            modes.append(system.modes[target].name)
        if jacobian:
            factors.append([raw.z[nx:].reshape(nx, nx, order="F")])
        passage = self._finish(x, x1, m1, raw.t, modes, events, factors, jacobian)
        pts = [x[None, :], x1[None, :]]
        if raw.samples_x.size:
            pts.append(np.asarray(raw.samples_x, dtype=float).reshape(len(raw.samples_t), -1)
                       [:, :nx])
        if n:
            pts.append(np.asarray(raw.events.x_before[:n], dtype=float).reshape(n, -1)[:, :nx])
        allpts = np.vstack(pts)
        passage.extent = np.max(allpts, axis=0) - np.min(allpts, axis=0)
        return passage

    def _check_section_alone(self, m: int, x: np.ndarray, t: float) -> None:
        """A section crossing that coincides with a guard event makes the map ambiguous."""
        f = None
        for g in self.system.guards_from(self.system.modes[m].name):
            value, grad = self.saltations.guard_jac(g)(x, self.p)
            f = col(self.flow(m)(x, self.p)) if f is None else f
            val, rate = float(value), float(col(grad) @ f)
            if abs(val) <= self.config.event_tol * abs(rate) + self.config.guard_tol:
                raise ReturnMapError(f"the section crossing at t = {t:.6g} s coincides "
                                     f"with the guard {g.name!r}: choose another section")

    def _finish(self, x0: np.ndarray, x1: np.ndarray, m: int, t: float, modes: list[str],
                events: list[EventRecord], factors: list[list[np.ndarray]],
                jacobian: bool) -> Passage:
        if not jacobian:
            return Passage(x0, x1, t, modes, events, None, None, factors)
        M = np.eye(x0.size)
        for f in factors:
            M = f[0] @ M
        f1 = col(self.flow(m)(x1, self.p))
        _, ds = self._dsigma(x1, self.p)
        ds = col(ds)
        rate = float(ds @ f1)
        if rate == 0.0:
            raise ReturnMapError("the flow is tangent to the section at the return point")
        Pi = np.eye(x0.size) - np.outer(f1, ds) / rate
        f0 = col(self.flow(self._m0)(x0, self.p))
        return Passage(x0, x1, t, modes, events, M, Pi @ M, factors, Pi, f0)
