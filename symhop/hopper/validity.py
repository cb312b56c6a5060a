"""Where a hopper run leaves the range in which its model means anything.

A run can complete (the simulator's status) and still be physically meaningless:

* **small-angle kinematics beyond** :data:`SMALL_ANGLE_LIMIT`.  The leg heights
  ``z + s_theta l theta + s_phi d phi`` linearise ``l sin(theta)`` and
  ``d cos(theta) sin(phi)``.  At ``|angle| = 0.5 rad`` the lever term ``l theta``
  is 4.3 % above ``l sin(theta)`` and ``cos(theta) = 0.88``; past it the error in a
  leg's height grows like ``l |theta|^3 / 6`` and the run no longer approximates the
  hopper.  The paper's test 3 (``theta0 = 1 rad``) is outside, test 2 (0.5 rad) on the
  edge.  The threshold is a choice, documented here and printed with every warning.
* **exact kinematics turned over**: the legs are vertical springs under the body,
  which describes nothing once the body's up axis ``(pitch, then roll)`` points
  sideways or down, i.e. when ``cos(theta) cos(phi) <= 0``.

:func:`validity_observers` are the limits as engine observers: watched along a run
like guards, their first crossing is located on the dense output like an event.
:func:`validity_warnings` returns one :class:`ValidityWarning` per kind: the time of the
first crossing (or ``t = 0`` when the start is already outside; the first sample past
the limit for a run made without the observers) and the extreme value over the samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import numpy as np

from ..engine.observers import Observer
from .system import Hopper

#: Largest ``|theta|``, ``|phi|`` [rad] a small-angle run is taken to be valid for.
SMALL_ANGLE_LIMIT = 0.5


@dataclass(frozen=True)
class ValidityWarning:
    """One way a run left its model's range.

    Attributes
    ----------
    kind : str
        ``"small_angle"`` or ``"turned_over"``.
    time : float
        When it first happens [s]: the located crossing of the limit.
    value : float
        The extreme value reached: ``max(|theta|, |phi|)`` [rad] for ``small_angle``,
        ``min cos(theta) cos(phi)`` for ``turned_over``.
    message : str
        One line for a person.
    """

    kind: str
    time: float
    value: float
    message: str

    def as_dict(self) -> dict[str, object]:
        return {"kind": self.kind, "time": self.time, "value": self.value,
                "message": self.message}


def validity_observers(hopper: Hopper) -> tuple[Observer, ...]:
    """The limits of the module docstring as observers (watched in every mode): for
    small-angle kinematics ``theta`` and ``phi`` leaving ``[-limit, limit]`` (rows named
    ``small_angle:...``), for exact kinematics ``cos(theta) cos(phi)`` falling through 0
    (``turned_over``)."""
    system = hopper.system
    names = system.state_names
    x = ca.SX.sym("x", system.nx)
    p = ca.SX.sym("p", system.npar)
    theta, phi = x[names.index("theta")], x[names.index("phi")]
    if hopper.model.kinematics == "small":
        rows = [(f"small_angle:{n}{sign}", SMALL_ANGLE_LIMIT - s * v)
                for n, v in (("theta", theta), ("phi", phi))
                for sign, s in (("+", 1.0), ("-", -1.0))]
    else:
        rows = [("turned_over", ca.cos(theta) * ca.cos(phi))]
    return tuple(Observer(name, ca.Function("validity", [x, p], [w])) for name, w in rows)


def validity_warnings(hopper: Hopper, t: np.ndarray, x: np.ndarray,
                      crossings: Sequence[tuple[str, float]] = ()
                      ) -> tuple[ValidityWarning, ...]:
    """The warnings of a run of ``hopper`` with samples ``t`` [s] and states ``x``.

    Parameters
    ----------
    hopper : Hopper
        Its ``model.kinematics`` selects the check (module docstring).
    t : ndarray, shape (n,)
    x : ndarray, shape (n, 6)
        States ``(z, theta, phi, zdot, thetadot, phidot)``.
    crossings : sequence of (name, time)
        The run's crossings of :func:`validity_observers` (its observations): where a
        limit is first crossed, located on the dense output.  Without them the time is
        that of the first sample past the limit.
    """
    names = hopper.system.state_names
    theta, phi = x[:, names.index("theta")], x[:, names.index("phi")]
    out = []

    def first(prefix: str, bad: np.ndarray) -> float:
        located = [tc for name, tc in crossings if name.startswith(prefix)]
        if bad.size and (bad[0] == 0 or not located):  # outside from the start
            return float(t[bad[0]])
        return min(located) if located else float("nan")

    if hopper.model.kinematics == "small":
        tilt = np.maximum(np.abs(theta), np.abs(phi))
        bad = np.flatnonzero(tilt > SMALL_ANGLE_LIMIT)
        if bad.size:
            worst = float(np.max(tilt))
            when = first("small_angle", bad)
            out.append(ValidityWarning(
                "small_angle", when, worst,
                f"outside the small-angle model from t = {when:.6g} s: "
                f"max(|theta|, |phi|) reaches {worst:.3g} rad > {SMALL_ANGLE_LIMIT} rad "
                f"(use --kinematics exact)"))
    else:
        up = np.cos(theta) * np.cos(phi)
        bad = np.flatnonzero(up <= 0.0)
        if bad.size:
            when = first("turned_over", bad)
            out.append(ValidityWarning(
                "turned_over", when, float(np.min(up)),
                f"the body turned over at t = {when:.6g} s (cos(theta) cos(phi) reaches "
                f"{float(np.min(up)):.3g} <= 0: legs no longer under the body)"))
    return tuple(out)
