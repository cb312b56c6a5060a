"""A variational RK8 integrator: the state and its state-transition matrix, mode by mode.

For each mode the closed-loop flow ``F(x, p)`` is stepped with the same fixed-step
DOP853 scheme as :func:`symhop.simulate.simulate` (:func:`symhop.kernel.rk8_step`),
and the step's exact Jacobian ``J = d x_{k+1} / d x_k`` (CasADi ``jacobian`` of the
straight-line SX step) propagates the state-transition matrix ``Phi_{k+1} = J Phi_k``.
``Phi`` is therefore the exact derivative of the *numerical* flow map, so finite
differences of the computed return map agree with it to rounding error.

Each mode also carries a row vector of "watch" functions (its guards, constraints and
the Poincare section, see :mod:`certify.orbit.returnmap`) evaluated at every step and
differentiated along the flow for Newton localisation of crossings.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import casadi as ca
import numpy as np

from symhop.hybrid import HybridSystem
from symhop.kernel import rk8_step


@dataclass(frozen=True)
class ModeStepper:
    """Compiled functions of one mode (see the module docstring).

    ``chunk(x, Phi, p, h) -> (X [nx x n], Phis [nx x nx*n], G [nrow x n])``;
    ``point(x, Phi, p, tau) -> (x1, Phi1, w(x1), wdot(x1))``;
    ``watch(x, p) -> (w, wdot, dw/dx)``; ``flow(x, p) -> F``.
    """

    mode: int
    n_chunk: int
    nrow: int
    chunk: ca.Function
    point: ca.Function
    watch: ca.Function
    flow: ca.Function


def build_stepper(system: HybridSystem, mode: int, rows: Sequence[ca.Function],
                  n_chunk: int = 64) -> ModeStepper:
    """The :class:`ModeStepper` of ``system.modes[mode]`` watching ``rows`` (each ``(x, p)``)."""
    nx, npar = system.nx, system.npar
    x = ca.SX.sym("x", nx)
    p = ca.SX.sym("p", npar)
    h = ca.SX.sym("h")
    phi = ca.SX.sym("Phi", nx, nx)
    f = system.closed_loop_flow(system.modes[mode])
    fx = f(x, p)
    # rk8_step is plain arithmetic: it builds an SX step as well as an MX one
    step_of: Any = rk8_step
    x1: ca.SX = step_of(lambda xi: f(xi, p), x, h)
    jac = ca.jacobian(x1, x)
    step = ca.Function(f"var_step_{mode}", [x, phi, p, h], [x1, ca.mtimes(jac, phi)])
    w = ca.vertcat(*[r(x, p) for r in rows]) if rows else ca.SX.ones(1)
    wdot = ca.jtimes(w, x, fx)
    watch = ca.Function(f"watch_{mode}", [x, p], [w, wdot, ca.jacobian(w, x)])
    wonly = ca.Function(f"w_{mode}", [x, p], [w])

    X = ca.MX.sym("x", nx)
    PHI = ca.MX.sym("Phi", nx, nx)
    P = ca.MX.sym("p", npar)
    H = ca.MX.sym("h")
    Xs, Phis = step.mapaccum(f"var_steps_{mode}", n_chunk, 2)(X, PHI, P, H)
    G = wonly.map(n_chunk)(Xs, P)
    chunk = ca.Function(f"var_chunk_{mode}", [X, PHI, P, H], [Xs, Phis, G])
    xp, phip = step(X, PHI, P, H)
    wp, wdp, _ = watch(xp, P)
    point = ca.Function(f"var_point_{mode}", [X, PHI, P, H], [xp, phip, wp, wdp])
    flow = ca.Function(f"flow_{mode}", [x, p], [fx])
    return ModeStepper(mode, n_chunk, int(w.numel()), chunk, point, watch, flow)


def col(v: object) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(-1)
