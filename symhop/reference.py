"""A slow, independent reference simulator built on ``scipy.integrate.solve_ivp``.

It integrates the same closed-loop flows with an adaptive method and one terminal
event function per guard (falling direction), restarting at every transition.  It
exists to check :func:`symhop.simulate` and to benchmark it; it has no Zeno or
constraint handling.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from .hybrid import HybridSystem


def simulate_scipy(system: HybridSystem, x0: np.ndarray, t_end: float, *,
                   method: str = "DOP853", rtol: float = 1e-10, atol: float = 1e-12,
                   max_events: int = 10_000) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Returns ``(t, x, event_times)`` with ``x`` of shape ``(N, nx)``."""
    p = system.params
    mode = system.modes[system.mode_index(system.mode_of(x0, p))]
    t, x = 0.0, np.asarray(x0, dtype=float)
    ts, xs = [np.array([t])], [x[None, :]]
    events: list[float] = []
    while t < t_end and len(events) < max_events:
        flow = system.closed_loop_flow(mode)
        guards = system.guards_from(mode.name)

        def rhs(_t: float, y: np.ndarray, flow=flow) -> np.ndarray:
            return np.asarray(flow(y, p)).ravel()

        fns = []
        for g in guards:
            def ev(_t: float, y: np.ndarray, fn=g.function) -> float:
                return float(fn(y, p))
            ev.terminal, ev.direction = True, -1  # type: ignore[attr-defined]
            fns.append(ev)
        # a guard sitting at zero and rising must not stop the restart immediately
        sol = solve_ivp(rhs, (t, t_end), x, method=method, rtol=rtol, atol=atol, events=fns)
        ts.append(sol.t[1:])
        xs.append(sol.y[:, 1:].T)
        t, x = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status != 1:
            break
        fired = [i for i, te in enumerate(sol.t_events) if te.size]
        guard = guards[fired[0]]
        events.append(t)
        if guard.reset is not None:
            x = np.asarray(guard.reset(x, p)).ravel()
        mode = system.modes[system.mode_index(guard.target)]
    return np.concatenate(ts), np.vstack(xs), events
