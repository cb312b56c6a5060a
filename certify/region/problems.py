"""The return maps the region certifier knows, as picklable specs.

A spec is a frozen dataclass; :func:`enclose_box` builds (once per process) the
ball-arithmetic tapes of its system and encloses its return map over one box of
section coordinates.  Van der Pol is the known answer: ``x' = y``,
``y' = mu (1 - x^2) y - x``, section ``y = 0`` crossed downwards (``x > 0``), section
coordinate ``x``; for ``mu = 1`` the cycle crosses at ``x* = 2.00861986...``, period
``6.66328686...`` and its nontrivial multiplier is ``exp(int_0^T mu (1 - x^2) dt)
= 8.6e-4`` (the trace of the Jacobian integrated over the period).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Sequence

import casadi as ca

from .binding import VdpLoop, origin_of, vdp_loop
from .crossing import Section, cross, flow_to, section
from .flow import Vectorfield, start, vectorfield
from .spec import BoxImage, Settings

__all__ = ["VanDerPol", "BoxImage", "enclose_box", "enclose_image", "Settings",
           "vdp_crossing_guess"]


def _zoo_vdp() -> Any:
    from symhop.models import load_model

    return load_model("van_der_pol")


def _zoo_loop() -> VdpLoop:
    return vdp_loop(_zoo_vdp().system)


def _zoo_origin() -> str:
    return origin_of(_zoo_vdp())


@dataclass(frozen=True)
class VanDerPol:
    """Van der Pol: the extracted flow and parameter ``mu`` (:class:`.binding.VdpLoop`)
    of a model spec (:meth:`of`; default: the zoo's with ``mu = 1``); its section map
    starts looking for the return after ``t_min`` (any ``t_min`` below the period
    defines a valid map ``x -> phi(tau(x), x)``, ``tau`` the first downward crossing
    after ``t_min``)."""

    loop: VdpLoop = field(default_factory=_zoo_loop)
    origin: str = field(default_factory=_zoo_origin)
    t_min: float = 4.0
    settings: Settings = Settings()
    kind: str = "van_der_pol"

    @classmethod
    def of(cls, spec: Any, **settings: Any) -> "VanDerPol":
        """The problem of the model spec ``spec``, from its own flow and parameter."""
        return cls(vdp_loop(spec.system), origin_of(spec), **settings)

    @property
    def mu(self) -> float:
        return self.loop.params[0]

    @property
    def digest(self) -> str:
        return self.loop.digest

    @property
    def coordinates(self) -> tuple[str, ...]:
        return ("x",)

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "origin": json.loads(self.origin), "digest": self.digest,
                "t_min": self.t_min, **self.settings.as_dict()}


@lru_cache(maxsize=8)
def _vdp_tapes(loop: VdpLoop) -> tuple[Vectorfield, Section]:
    # the model's own CasADi flow, as extracted (not a second copy of the equations)
    flow = ca.Function.deserialize(loop.flow)
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 1)
    f = flow(x, ca.SX(0, 1), p)
    return vectorfield("vdp", x, p, f), section("vdp_y", x, p, x[1], f)


def _vdp_box(spec: VanDerPol, box: Sequence[Any]) -> BoxImage:
    from flint import arb, arb_mat

    field_, sec = _vdp_tapes(spec.loop)
    par = [arb(v) for v in spec.loop.params]
    s = spec.settings
    enc = start([box[0], arb(0)])
    enc, h = flow_to(field_, enc, par, spec.t_min, h=s.h0, order=s.order, tol=s.tol)
    c = cross(field_, sec, enc, par, h=h, order=s.order, tol=s.tol)
    return BoxImage((c.image[0],), arb_mat([[c.dp[0, 0]]]), c.time)


def vdp_crossing_guess(mu: float) -> float:
    """Float estimate of the cycle's crossing of ``y = 0`` downwards (it only centres a
    box; the proof does not use it)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    def f(t: float, s: np.ndarray) -> list[float]:
        return [s[1], mu * (1 - s[0] ** 2) * s[1] - s[0]]

    def ev(t: float, s: np.ndarray) -> float:
        return float(s[1])

    ev.direction = -1  # type: ignore[attr-defined]
    x = 2.0
    for _ in range(40):
        sol = solve_ivp(f, [0, 60], [x, 0.0], events=ev, rtol=1e-12, atol=1e-12,
                        first_step=1e-3)
        x = float(next(s[0] for t, s in zip(sol.t_events[0], sol.y_events[0]) if t > 1.0))
    return x


def enclose_box(spec: Any, box: Sequence[Any]) -> BoxImage:
    """Enclose the return map of ``spec`` over ``box`` (arb balls, section coordinates)."""
    if isinstance(spec, VanDerPol):
        return _vdp_box(spec, box)
    from .hybrid_map import HybridRegion, enclose_hybrid_box

    if isinstance(spec, HybridRegion):
        return enclose_hybrid_box(spec, box)
    from .contact_map import ContactRegion, enclose_contact_box

    if isinstance(spec, ContactRegion):
        return enclose_contact_box(spec, box)
    raise TypeError(f"unknown region problem {type(spec).__name__}")


def enclose_image(spec: Any, box: Sequence[Any]) -> tuple[Any, ...]:
    """A C^0 enclosure of ``P(box)`` (section coordinates): the same proof as
    :func:`enclose_box` without the derivative (a contact system's set is re-wrapped
    after each contact window, which is tighter; :func:`.contact_map.enclose_contact_box`)."""
    if isinstance(spec, VanDerPol):
        return _vdp_box(spec, box).image
    from .hybrid_map import HybridRegion, enclose_hybrid_box

    if isinstance(spec, HybridRegion):
        return enclose_hybrid_box(spec, box, derivative=False).image
    from .contact_map import ContactRegion, enclose_contact_box

    if isinstance(spec, ContactRegion):
        return enclose_contact_box(spec, box, derivative=False).image
    raise TypeError(f"unknown region problem {type(spec).__name__}")
