"""The paper's three experiments (section 4, Figs 3-11), run for any controller, and the
measurements of the hopping targets.

Each test drops the hopper at rest from ``z = HEIGHT = 3.5 m`` (the desired apex
``z_m``, so the initial hopping energy is exactly ``V_LC* = g z_m``; the paper does not
give its initial height or velocity) with pitch ``theta0`` and roll ``phi0``, and
simulates ``T_END = 5 s`` (the paper shows about 4.5 s) with the simulator's default
step.  :func:`measure` checks the targets of the paper's experiments:

* the apex height of every hop from some hop on within ``APEX_TOL = 1 %`` of ``z_m``;
* ``|theta|, |phi| < ANGLE_TOL = 0.01 rad`` and ``|thetadot|, |phidot| < RATE_TOL =
  0.01 rad/s`` at every sample from some time on, up to the end of the run;

and reports when (time and number of hops) each target is reached, the actuator stroke
``max |u_i|`` and the largest leg compression ``max c_i`` used.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from .engine import DEFAULT
from .hopper import HopperParams, build_hopper, make_controller
from .hopper.analysis import apexes
from .hopper.model import LEGS
from .hopper.system import Hopper
from .simulate import Trajectory, simulate
from .validate import require_finite

#: The experiments are measured (peak compression, stroke) and drawn on a grid of
#: 1e-4 s, the paper's sample spacing (its x-axes: 4.5e4 samples over ~4.5 s); the
#: integration stays adaptive, the grid is the dense output.
SAMPLED = DEFAULT.with_(sample_dt=1e-4)

HEIGHT = 3.5  # m, initial height (dropped at rest)
T_END = 5.0  # s
APEX_TOL = 0.01  # relative
ANGLE_TOL = 0.01  # rad
RATE_TOL = 0.01  # rad/s


@dataclass(frozen=True)
class Experiment:
    """One of the paper's experiments: initial pitch and roll, and its figures."""

    name: str
    theta0: float
    phi0: float
    figures: str
    claim: str


TESTS: tuple[Experiment, ...] = (
    Experiment("test1", 0.0, 0.0, "Figs 3-5",
         "closed orbit in (zdot, z); modes 1 <-> 4 only; V_LC -> V_LC*, V_T = 0; angles stay 0"),
    Experiment("test2", 0.5, 0.0, "Figs 6-8",
         "apex 3.5 m after about 1.5 s; V_LC -> V_LC*, V_T -> 0; theta -> 0"),
    Experiment("test3", 1.0, 0.5, "Figs 9-11",
         "more mode variety; apex 3.5 m; both theta and phi -> 0"),
)


def experiment_named(name: str) -> Experiment:
    """The test called ``name`` (``test1``, ``test2`` or ``test3``)."""
    for t in TESTS:
        if t.name == name:
            return t
    raise ValueError(f"test must be one of {', '.join(t.name for t in TESTS)}, got {name!r}")


@dataclass(frozen=True)
class Measures:
    """What one run achieved (see the module docstring for the targets).

    ``apex_from`` / ``attitude_from`` are ``(time [s], hops)`` at which the apex /
    attitude target starts to hold for the rest of the run (``None`` if it does not
    hold at the end); ``hops`` counts stance phases begun (touchdowns from flight)
    up to that time.  ``converged`` is the later of the two.
    """

    status: str
    message: str
    t_final: float
    n_hops: int
    apex_heights: tuple[float, ...]
    apex_times: tuple[float, ...]
    apex_from: tuple[float, int] | None
    attitude_from: tuple[float, int] | None
    final_state: dict[str, float]
    max_stroke: float
    max_compression: float
    labels_visited: tuple[int, ...]

    @property
    def converged(self) -> tuple[float, int] | None:
        if self.apex_from is None or self.attitude_from is None:
            return None
        return max(self.apex_from, self.attitude_from)

    @property
    def targets_met(self) -> bool:
        """All targets hold at the end of a run that completed."""
        return self.status == "completed" and self.converged is not None

    @property
    def final_attitude(self) -> tuple[float, float]:
        """``(max(|theta|, |phi|) [rad], max(|thetadot|, |phidot|) [rad/s])`` at the end."""
        s = self.final_state
        return (max(abs(s["theta"]), abs(s["phi"])),
                max(abs(s["thetadot"]), abs(s["phidot"])))


@dataclass
class ExperimentRun:
    """A simulated experiment: the test, the hopper, the trajectory and its measures."""

    test: Experiment
    hopper: Hopper
    traj: Trajectory
    measures: Measures
    label: str = field(default="")


def touchdown_times(hopper: Hopper, traj: Trajectory) -> list[float]:
    """Times at which a stance phase begins (an event whose source mode is flight)."""
    flight = {m.name for i, m in enumerate(hopper.system.modes) if not hopper.contact(i)}
    return [e.time for e in traj.events if e.source in flight and e.target not in flight]


def _per_mode(hopper: Hopper, traj: Trajectory,
              fn_of_mode: Callable[[int], ca.Function]) -> np.ndarray:
    out = np.zeros((len(traj.t), len(LEGS)))
    for m in np.unique(traj.mode):
        idx = np.flatnonzero(traj.mode == m)
        f = fn_of_mode(int(m)).map(idx.size)
        out[idx] = np.asarray(f(traj.x[idx].T, traj.params)).T
    return out


def _feedback(hopper: Hopper, m: int) -> ca.Function:
    """The feedback ``u(x, p)`` of mode ``m`` (``u = 0`` when the mode has none)."""
    fb = hopper.system.modes[m].feedback
    if fb is None:
        x, p = hopper.model.x, hopper.model.p
        return ca.Function(f"u0_{m}", [x, p], [ca.SX.zeros(len(LEGS))])
    return fb


def actuator_history(hopper: Hopper, traj: Trajectory) -> np.ndarray:
    """``u_i(t)`` [m] of every sample, shape ``(N, 4)`` in the order of ``LEGS``."""
    return _per_mode(hopper, traj, lambda m: _feedback(hopper, m))


def compression_history(hopper: Hopper, traj: Trajectory) -> np.ndarray:
    """``c_i(t) = z0 + u_i - z_i`` [m] of the legs in contact (0 for legs in the air)."""
    model = hopper.model
    cache: dict[int, ca.Function] = {}

    def fn(m: int) -> ca.Function:
        if m not in cache:
            u = _feedback(hopper, m)(model.x, model.p)
            contact = hopper.contact(m)
            c = [model.compression(leg, u) if leg in contact else ca.SX(0) for leg in LEGS]
            cache[m] = ca.Function(f"c{m}", [model.x, model.p], [ca.vertcat(*c)])
        return cache[m]

    return _per_mode(hopper, traj, fn)


def energy_history(hopper: Hopper, traj: Trajectory) -> dict[str, np.ndarray]:
    """``V_LC``, ``V_T1``, ``V_T2`` [J/kg] of every sample (eqs 10-11)."""
    model = hopper.model
    names = ("V_LC", "V_T1", "V_T2")
    f = ca.Function("energies", [model.x, model.p], [model.energies()[n] for n in names])
    vals = f.map(len(traj.t))(traj.x.T, traj.params)
    return {n: np.asarray(v).ravel() for n, v in zip(names, vals)}


def _hops_before(touchdowns: list[float], t: float) -> int:
    return int(sum(td <= t + 1e-12 for td in touchdowns))


def measure(hopper: Hopper, traj: Trajectory, *, apex_tol: float = APEX_TOL,
            angle_tol: float = ANGLE_TOL, rate_tol: float = RATE_TOL) -> Measures:
    """Measure the targets of the module docstring on one trajectory."""
    require_finite((("apex_tol", apex_tol), ("angle_tol", angle_tol), ("rate_tol", rate_tol)),
                   strict=True)
    z_m = float(traj.params[hopper.system.param_names.index("z_m")])
    tds = touchdown_times(hopper, traj)
    apx = apexes(hopper, traj)
    apex_from = None
    if apx:
        ok = [abs(h - z_m) <= apex_tol * z_m for _, h in apx]
        if ok[-1]:
            k = len(ok) - 1
            while k > 0 and ok[k - 1]:
                k -= 1
            t_k = apx[k][0] if k > 0 else 0.0
            apex_from = (t_k, _hops_before(tds, t_k))
    ang = np.maximum(np.abs(traj.state("theta")), np.abs(traj.state("phi")))
    rate = np.maximum(np.abs(traj.state("thetadot")), np.abs(traj.state("phidot")))
    bad = np.flatnonzero((ang >= angle_tol) | (rate >= rate_tol))
    attitude_from = None
    if bad.size == 0:
        attitude_from = (0.0, 0)
    elif bad[-1] < len(traj.t) - 1:
        t_a = float(traj.t[bad[-1] + 1])
        attitude_from = (t_a, _hops_before(tds, t_a))
    u = actuator_history(hopper, traj)
    c = compression_history(hopper, traj)
    names = hopper.system.state_names
    return Measures(
        status=traj.status.value, message=traj.message, t_final=float(traj.t[-1]),
        n_hops=len(tds), apex_heights=tuple(h for _, h in apx),
        apex_times=tuple(t for t, _ in apx), apex_from=apex_from, attitude_from=attitude_from,
        final_state={n: float(v) for n, v in zip(names, traj.final_state)},
        max_stroke=float(np.max(np.abs(u))), max_compression=float(np.max(c)),
        labels_visited=tuple(sorted({hopper.label(int(m)) for m in np.unique(traj.mode)})),
    )


def run_test(test: Experiment | str, controller: str = "symhop", psi: str = "sign",
             kinematics: str = "small", *, t_end: float = T_END, height: float = HEIGHT,
             params: HopperParams | Mapping[str, float] | None = None,
             hopper: Hopper | None = None) -> ExperimentRun:
    """Simulate ``test`` for ``controller`` (``psi`` for ``paper``) and measure it.

    ``params`` is a :class:`HopperParams` or overrides by name of the defaults; pass
    ``hopper`` to reuse an already built system (its controller and kinematics are then
    used, with ``params`` as the run's parameter vector).
    """
    test = experiment_named(test) if isinstance(test, str) else test
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be a finite number > 0 [s], got {t_end}")
    if not (np.isfinite(height) and height > 0):
        raise ValueError(f"height must be a finite number > 0 [m], got {height}")
    p = params if isinstance(params, HopperParams) else HopperParams().with_overrides(params or {})
    if hopper is None:
        hopper = build_hopper(p, make_controller(controller, psi), kinematics)
    x0 = hopper.initial_state(height, test.theta0, test.phi0)
    traj = simulate(hopper.system, x0, t_end, params=p.vector(), config=SAMPLED)
    label = hopper.controller.name
    if label == "paper":
        label += f" psi={getattr(hopper.controller, 'psi', psi)}"
    label += f", {hopper.model.kinematics}"
    return ExperimentRun(test, hopper, traj, measure(hopper, traj), label)


def first_touchdown(run: ExperimentRun) -> dict[str, float] | None:
    """At the first touchdown of ``run``: its time, and for each leg of the new contact
    set the compression ``c_i`` and its rate ``dc_i/dt`` [m/s] along the closed-loop flow
    of the new mode.  ``dc_i/dt < 0`` means the law pulls leg ``i`` out of the ground
    faster than the body presses it in: it lifts off at the same instant (Zeno)."""
    hopper, traj = run.hopper, run.traj
    flight = {m.name for i, m in enumerate(hopper.system.modes) if not hopper.contact(i)}
    event = next((e for e in traj.events if e.source in flight and e.target not in flight), None)
    if event is None:
        return None
    m = hopper.system.mode_index(event.target)
    mode = hopper.system.modes[m]
    model = hopper.model
    x, p = model.x, model.p
    u = _feedback(hopper, m)(x, p)
    xdot = hopper.system.closed_loop_flow(mode)(x, p)
    k = int(np.searchsorted(traj.t, event.time))
    x0 = traj.x[min(k, len(traj.t) - 1)]
    out: dict[str, float] = {"time": float(event.time)}
    for leg in sorted(hopper.contact(m)):
        c = model.compression(leg, u)
        rate = ca.jtimes(c, x, xdot)
        f = ca.Function("cr", [x, p], [c, rate])
        cv, rv = f(x0, traj.params)
        out[f"c_{leg}"] = float(cv)
        out[f"dc_{leg}"] = float(rv)
    return out


def continue_past_touchdown(run: ExperimentRun, dt: float = 1e-6) -> ExperimentRun | None:
    """Restart ``run`` ``dt`` seconds after its first touchdown, in the new contact mode.

    The state at the touchdown event is advanced by ``dt`` of exact free flight
    (``z += zdot dt - g dt^2/2``, ``zdot -= g dt``, angles move with their rates), so the
    touching legs are ``~|zdot| dt`` into the ground, and simulated to the run's
    ``t_end``.  This separates what the *law* does after touchdown from an event
    cascade at the touchdown instant itself (see :func:`first_touchdown`).  Returns
    ``None`` if the run has no touchdown.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite number > 0 [s], got {dt}")
    hopper, traj = run.hopper, run.traj
    flight = {m.name for i, m in enumerate(hopper.system.modes) if not hopper.contact(i)}
    event = next((e for e in traj.events if e.source in flight and e.target not in flight), None)
    if event is None:
        return None
    g = float(traj.params[hopper.system.param_names.index("g")])
    k = int(np.searchsorted(traj.t, event.time))
    x = traj.x[min(k, len(traj.t) - 1)].copy()
    x[0] += x[3] * dt - 0.5 * g * dt**2
    x[1] += x[4] * dt
    x[2] += x[5] * dt
    x[3] -= g * dt
    t0 = event.time + dt
    t_end = float(traj.t[-1]) if traj.status.value == "completed" else T_END
    t_end = max(t_end, t0 + dt)
    rest = simulate(hopper.system, x, t_end - t0, mode=event.target, params=traj.params,
                    config=SAMPLED)
    rest.t = rest.t + t0
    rest.events = [replace(e, time=e.time + t0) for e in rest.events]
    return ExperimentRun(run.test, hopper, rest, measure(hopper, rest), run.label + " (continued)")
