"""The hopper's apex return map: its gait, the vertical subsystem, a certificate.

The section is the apex, ``zdot`` falling through 0 in the flight modes.  The
vertical subsystem is the invariant subspace ``theta = phi = thetadot = phidot = 0``
(:func:`certify.orbit.subsystem.restrict`, keeping the flight and four-leg modes),
whose 1-D apex map has the hopping multiplier alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from symhop.hopper.system import Hopper

from .fixedpoint import NOT_DIFFERENTIABLE, STABLE, FixedPoint, find_fixed_point
from .lyap import LyapunovCertificate, lyapunov_certificate
from .returnmap import ReturnMap, ReturnMapError, state_section
from .subsystem import restrict


def apex_map(hopper: Hopper, *, vertical: bool = False, step: float = 5e-4,
             t_max: float = 30.0) -> ReturnMap:
    """The apex return map of ``hopper`` (or of its vertical subsystem)."""
    system = hopper.system
    if vertical:
        keep = [m.name for m in system.modes
                if len(cast(frozenset, m.info["contact"])) in (0, 4)]
        system = restrict(system, ("z", "zdot"), modes=keep)
    flight = [m.name for m in system.modes if not m.info["contact"]]
    return ReturnMap(system, state_section(system, "zdot", modes=flight), step=step,
                     t_max=t_max, eliminate="zdot")


@dataclass(frozen=True)
class GaitAnalysis:
    """Everything ``symhop orbit`` reports about one hopper and controller."""

    controller: str
    full: FixedPoint
    vertical: FixedPoint | None
    fd_error: float  # max |A - A_fd| / max(1, max |A|)
    certificate: LyapunovCertificate | None  # None: not attempted (the cycle is not stable)
    seconds: float

    def as_dict(self) -> dict[str, Any]:
        return {"controller": self.controller, "full": self.full.as_dict(),
                "vertical": None if self.vertical is None else self.vertical.as_dict(),
                "fd_relative_error": self.fd_error,
                "lyapunov": None if self.certificate is None else self.certificate.as_dict(),
                "seconds": self.seconds}


def analyse_gait(hopper: Hopper, *, height: float = 3.5, step: float = 5e-4,
                 check_fd: bool = True, certify: bool = True) -> GaitAnalysis:
    """Fixed point at the apex from a level drop at ``height``; multipliers of the full
    model and of the vertical subsystem; the FD cross-check; a Lyapunov certificate
    when the cycle is asymptotically stable."""
    if not height > hopper.params.z0:
        raise ValueError(f"height must be above the leg rest length z0 = {hopper.params.z0} m,"
                         f" got {height}")
    start = time.perf_counter()
    full_map = apex_map(hopper, step=step)
    full = find_fixed_point(full_map, hopper.initial_state(height))
    vertical = None
    try:
        vmap = apex_map(hopper, vertical=True, step=step)
        vertical = find_fixed_point(vmap, np.array([full.x[0], 0.0]))
    except (ReturnMapError, ValueError):
        vertical = None
    fd = float("nan")
    if check_fd and full.converged:
        a_fd = full_map.jacobian_fd(full.y)
        fd = float(np.max(np.abs(a_fd - full.jacobian)) / max(1.0, np.max(np.abs(full.jacobian))))
    cert = None
    if certify and full.converged and full.verdict in (STABLE, NOT_DIFFERENTIABLE):
        mats = [full.jacobian] if full.differentiable else (
            full.point.jacobian_pieces() if full.point is not None else [full.jacobian])
        cert = lyapunov_certificate(mats)
    return GaitAnalysis(hopper.controller.name, full, vertical, fd, cert,
                        time.perf_counter() - start)


def format_fixed_point(fp: FixedPoint, title: str) -> list[str]:
    """Human-readable lines for ``symhop orbit``."""
    lines = [f"{title}: {fp.verdict}"]
    lines.append(f"  fixed point ({fp.message}): " + ", ".join(
        f"{n}={v:.10g}" for n, v in zip(fp.state_names, fp.x)))
    lines.append(f"  period {fp.period:.12g} s; modes: {' -> '.join(fp.modes)}")
    lines.append("  nontrivial multipliers (chart " + ", ".join(fp.chart_names) + "):")
    for z in fp.multipliers:
        lines.append(f"    {z.real:+.10e} {z.imag:+.3e}i   |lambda| = {abs(z):.10g}")
    lines.append(f"  spectral radius {fp.spectral_radius:.10g}; trivial multiplier "
                 f"{fp.trivial.real:.12g} (|M f - f|/|f| = {fp.flow_invariance:.1e})")
    if not fp.differentiable:
        lines.append("  NOT differentiable: " + "; ".join(fp.reasons))
    return lines
