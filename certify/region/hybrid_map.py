"""A rigorous return map of any hybrid system with a Poincare section (events as sections).

The problem is a :class:`HybridRegion`: a model (:class:`symhop.models.ModelSpec`, whose
:class:`~symhop.models.spec.ReturnSection` is ``x_j = value`` crossed in a direction,
counted in some modes), a centre ``y*`` and a basis ``L`` of the section's chart ``y``
(the states but ``x_j``).  Its coordinates are ``z`` with ``y = y* + L z``, so a box
of ``z`` is the parallelepiped ``{y : |T (y - y*)|_inf <= r}``, ``T = L^-1``, and the
infinity norm of ``z`` is the ``T``-norm: invariance and contraction of
:mod:`.certificate` proven in ``z`` are proven in that norm.

:func:`enclose_hybrid_box` encloses ``P`` over a box of ``z``: the box is lifted to the
section (``x_j = value`` exactly), the start mode is proven by the modes' domains (the
first mode whose domain holds every point, as :meth:`symhop.hybrid.HybridSystem.mode_of`),
and the set is carried event by event (:mod:`.events`: each guard a transversal section
of its own, the reset and its Jacobian applied, saltation from differentiating the
crossing time) until the Poincare section fires.  Every flow, guard, reset, domain and
the closed-loop law are the model's own CasADi functions replayed in ``arb`` balls with
the model's double parameters (the numbers CasADi computes with), nothing re-derived.

The map is C^1 on a box on which the sequence of events is proven constant (each box
of a tiling is decided on its own) and no window was needed; across a window
(:mod:`.cluster`) and over a union of boxes it is piecewise C^1 and continuous, and the
interval ``DP`` of a box contains Clarke's generalized Jacobian of ``P`` there.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from .crossing import CrossingError
from .events import lohner_start
from .jordan import region_chart
from .loop import HybridLoop, hybrid_loop
from .passage import chart_image, passage, start_set
from .spec import BoxImage, Settings
from .system_tapes import SECTION_EVENT, SystemTapes, start_mode, system_tapes

__all__ = ["DEFAULT_SETTINGS", "HybridLoop", "HybridRegion", "SystemTapes",
           "enclose_hybrid_box", "hybrid_loop", "system_tapes", "region_chart", "SECTION_EVENT"]

#: the enclosure settings of a problem unless given others
DEFAULT_SETTINGS = Settings(order=12, h0=0.05, tol=1e-14)
MAX_EVENTS = 1000  # events of one passage a certificate may ask for
#: the largest model the variational lift is the default for: the lift has n^2 states,
#: and its passage costs 5 times the model's at n = 3, 36 to 50 times at n = 7
LIFT_MAX_STATES = 6


@dataclass(frozen=True)
class HybridRegion:
    """A region problem for any model with a return section (module docstring).

    ``loop`` is what is proven (:func:`hybrid_loop`), ``origin`` where it came from
    (:func:`.binding.origin_of`, for verify to rebuild it).  ``centre`` (``y*``) and
    ``basis`` (``L``, row-major, ``k x k`` with ``k = nx - 1``) are exact doubles;
    ``max_events`` bounds the events of one passage.  ``events`` is the cycle's
    sequence (start mode, then each event fired up to the section): a C^1 enclosure of a
    box with another sequence is refused, so every box of a certified ``S`` has this one
    and ``P`` is one composition of section maps and windows on all of ``S``: C^1, or,
    with a window, continuous and piecewise C^1 with its interval ``DP`` containing
    Clarke's generalized Jacobian, which is what the mean-value inequality of the
    contraction claim needs on the convex ``S``.  Empty
    (:meth:`of` without it): the sequence of a tiny box around ``y*``."""

    loop: HybridLoop
    origin: str
    centre: tuple[float, ...]
    basis: tuple[tuple[float, ...], ...]
    settings: Settings = DEFAULT_SETTINGS
    max_events: int = 40
    events: tuple[str, ...] = ()
    kind: str = "hybrid"
    dp_method: str = "lohner"  # a DP_METHODS entry (certify.region.variational)

    def __post_init__(self) -> None:
        from .variational import DP_METHODS

        if self.dp_method not in DP_METHODS:
            raise ValueError(f"dp_method must be one of {', '.join(DP_METHODS)}, got "
                             f"{self.dp_method!r}")
        k = len(self.loop.state_names) - 1
        if len(self.centre) != k or len(self.basis) != k or any(
                len(r) != k for r in self.basis):
            raise ValueError(f"centre and basis must have the chart's {k} coordinates")
        vals = list(self.centre) + [v for r in self.basis for v in r]
        if not all(isinstance(v, float) and math.isfinite(v) for v in vals):
            raise ValueError("centre and basis must be finite floats")
        if abs(np.linalg.det(np.array(self.basis))) == 0.0:
            raise ValueError("the basis must be invertible")

    @classmethod
    def of(cls, model: Any, centre: Any, basis: Any, **kw: Any) -> "HybridRegion":
        """The problem of the model spec ``model`` around ``centre`` in ``basis``."""
        from .binding import origin_of

        b = np.asarray(basis, dtype=float)
        out = cls(hybrid_loop(model), origin_of(model), tuple(float(v) for v in centre),
                  tuple(tuple(float(v) for v in row) for row in b), **kw)
        if out.events:
            return out
        from flint import arb

        _, seq = _enclose_one(out, [arb(0, 1e-12)] * len(out.centre))
        return replace(out, events=seq)

    @classmethod
    def at_cycle(cls, model: Any, fixed_point: Any, backend: str = "compiled",
                 dp_method: str | None = None) -> "HybridRegion":
        """:meth:`of` around the float fixed point ``fixed_point`` (its ``y`` and
        ``jacobian``) in the real Jordan basis of its Jacobian, with the default settings
        and the Taylor steps' ``backend``.  ``dp_method`` ``None``: the variational lift
        where the cycle crosses no window and the model has at most
        :data:`LIFT_MAX_STATES` states, else the C^1 Lohner set; ``ValueError`` for the
        lift at a cycle with a window."""
        chart = region_chart(np.asarray(fixed_point.jacobian, dtype=float))
        settings = replace(DEFAULT_SETTINGS, backend=backend)
        out = cls.of(model, fixed_point.y, chart, settings=settings)
        window = next((e for e in out.events if e.startswith("window:")), None)
        if dp_method is None:
            small = len(out.loop.state_names) <= LIFT_MAX_STATES
            dp_method = "variational" if window is None and small else "lohner"
        elif dp_method == "variational" and window is not None:
            raise ValueError(f"--region-dp variational: the cycle crosses the events "
                             f"{window.removeprefix('window:')} together (a window), which "
                             "the variational lift cannot; use --region-dp lohner")
        return replace(out, dp_method=dp_method)

    @classmethod
    def from_dict(cls, d: dict[str, Any], model: Any, settings: Settings) -> "HybridRegion":
        """The problem a certificate's ``problem`` states, for the rebuilt ``model``
        (shapes and ranges checked; the caller compares the digest)."""
        k = model.system.nx - 1
        centre, basis, me = d.get("centre"), d.get("basis"), d.get("max_events")
        events, dpm = d.get("events"), d.get("dp_method")
        if not isinstance(dpm, str):
            raise ValueError("problem.dp_method must be a string")
        if not (isinstance(events, list) and 2 <= len(events) <= MAX_EVENTS + 2
                and all(isinstance(e, str) for e in events)):
            raise ValueError("problem.events must be a list of mode and event names")
        if not (isinstance(centre, list) and len(centre) == k and isinstance(basis, list)
                and len(basis) == k and all(isinstance(r, list) and len(r) == k
                                            for r in basis)):
            raise ValueError(f"problem.centre needs {k} and problem.basis {k} x {k} hex doubles")
        if isinstance(me, bool) or not isinstance(me, int) or not 1 <= me <= MAX_EVENTS:
            raise ValueError(f"problem.max_events must be an integer in [1, {MAX_EVENTS}], "
                             f"got {me!r}")
        return cls.of(model, [float.fromhex(v) for v in centre],
                      [[float.fromhex(v) for v in r] for r in basis], settings=settings,
                      max_events=me, events=tuple(events), dp_method=dpm)

    @property
    def digest(self) -> str:
        return self.loop.digest

    @property
    def chart(self) -> tuple[str, ...]:
        """The section's chart coordinates ``y`` (state names)."""
        j = self.loop.section[0]
        return tuple(n for i, n in enumerate(self.loop.state_names) if i != j)

    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(f"z{i + 1}" for i in range(len(self.centre)))

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "origin": json.loads(self.origin), "digest": self.digest,
                "chart": list(self.chart), "centre": [v.hex() for v in self.centre],
                "basis": [[v.hex() for v in r] for r in self.basis],
                **self.settings.as_dict(), "max_events": self.max_events,
                "events": list(self.events), "dp_method": self.dp_method}


def enclose_hybrid_box(spec: HybridRegion, box: Sequence[Any], derivative: bool = True,
                       split: int = 4) -> BoxImage:
    """Enclose ``P`` over the box ``box`` of ``z`` (module docstring): the image in
    ``z``, ``DP`` in ``z`` (``L^-1 C DP_x L``) and the return time.

    Where a proof step fails on the box (two events in an undecided order, a crossing
    spread over more than one step) or, for a C^0 enclosure (``derivative=False``) from
    the C^1 Lohner set, the image is wider than 0.8 times the box, the box is halved
    along its widest side and each half is decided on its own, at most ``split`` times:
    the image and the time are hulls over the pieces.  (Through the variational lift the
    image is already the mean-value form with a second-order ``DP``: halving the
    compass gait's tiles of half-width 5e-4 four times narrowed their images by 3-13%
    for 10 times the time, so the lift's images are not split for width.)  ``DP`` is
    their hull only if every piece has the same sequence of events (then ``P`` is one
    composition of C^1 section maps on the whole box); otherwise the box is refused for
    a C^1 enclosure."""
    res, seqs = _enclose_split(spec, list(box), derivative, split)
    if derivative and spec.events and any(q != spec.events for q in seqs):
        other = next(q for q in seqs if q != spec.events)
        raise CrossingError(f"the box takes the events {' -> '.join(other)}, not the "
                            f"cycle's {' -> '.join(spec.events)}: P is only piecewise C^1 "
                            "across them")
    if derivative and len(set(seqs)) > 1:
        raise CrossingError(f"the box's pieces have {len(set(seqs))} different sequences of "
                            "events: P is only piecewise C^1 there (a smaller box)")
    return res


def _enclose_split(spec: HybridRegion, box: list[Any], derivative: bool, split: int
                   ) -> tuple[BoxImage, list[tuple[str, ...]]]:
    try:
        res, seq = _enclose_one(spec, box)
        wide = spec.dp_method == "lohner" and max(float(v.rad()) for v in res.image) > (
            0.8 * max(float(b.rad()) for b in box))
        if derivative or split <= 0 or not wide:
            return res, [seq]
    except CrossingError as exc:
        if split <= 0 or "split the set" not in str(exc):
            raise
    halves = [_enclose_split(spec, half, derivative, split - 1) for half in _halves(box)]
    (a, sa), (b, sb) = halves
    image = tuple(u.union(v) for u, v in zip(a.image, b.image))
    dp = None
    if derivative and a.dp is not None and b.dp is not None:
        from flint import arb_mat

        dp = arb_mat([[a.dp[r, col].union(b.dp[r, col]) for col in range(a.dp.ncols())]
                      for r in range(a.dp.nrows())])
    return BoxImage(image, dp, a.time.union(b.time)), sa + sb


def _halves(box: Sequence[Any]) -> list[list[Any]]:
    """``box`` halved along its widest side (the halves share the exact midpoint)."""
    from flint import arb

    w = max(range(len(box)), key=lambda i: float(box[i].rad()))
    lo, hi, mid = arb(box[w].lower()), arb(box[w].upper()), arb(box[w].mid())
    return [list(box[:w]) + [lo.union(mid)] + list(box[w + 1:]),
            list(box[:w]) + [mid.union(hi)] + list(box[w + 1:])]


def _enclose_one(spec: HybridRegion, box: Sequence[Any]) -> tuple[BoxImage, tuple[str, ...]]:
    from flint import arb_mat

    if spec.dp_method == "variational":
        from .variational import enclose_variational

        return enclose_variational(spec, box)
    tp = system_tapes(spec.loop, spec.settings.backend)
    k, j = len(spec.centre), tp.state
    if len(box) != k:
        raise ValueError(f"a box of {k} coordinates, got {len(box)}")
    xc, v0, dev, lm, ystar = start_set(spec.centre, spec.basis, tp, box)
    enc = lohner_start(xc, v0, dev)
    mode = start_mode(tp, enc.box)
    c, total, seq = passage(tp, enc, mode, spec.settings, spec.max_events)
    keep = [i for i in range(k + 1) if i != j]
    dpz = lm.inv() * arb_mat([[c.dp[i, col] for col in range(k)] for i in keep])
    return BoxImage(chart_image(c, dpz, dev, lm, ystar, j), dpz, total), (mode, *seq)
