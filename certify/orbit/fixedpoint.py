"""Fixed points of the return map (periodic orbits) and their Floquet multipliers.

Newton's method on ``P(y) - y = 0`` in the section chart, with the exact Jacobian
``A`` of :mod:`certify.orbit.returnmap`: ``y <- y - (A - I)^+ (P(y) - y)`` (a least
squares step, so a continuum of cycles, where ``A - I`` is singular, is handled: the
step is the shortest one).

Multipliers.  The monodromy matrix ``M`` (``n x n``) of a periodic orbit has the
*trivial* multiplier 1 with eigenvector ``f(x*)``: a shift along the orbit returns
to itself.  The section removes it: the ``n - 1`` eigenvalues of ``A`` are the
nontrivial multipliers.  The trivial one is identified as the eigenvalue of ``M`` left
over once those of ``A`` are matched.  Its distance to 1 is a check of the numerics,
but a weak one when 1 is a double eigenvalue (a continuum of cycles makes ``M`` a
Jordan block, whose eigenvalues are only accurate to ``sqrt(eps)``); the sharper check
reported is ``|M f(x*) - f(x*)| / |f(x*)|``.

Verdict (:class:`symhop.verdict.Verdict`) on the claim "the computed linearisation is
asymptotically stable", with ``rho`` the largest ``|lambda|`` of the nontrivial
multipliers and a tolerance ``tol``: ``rho < 1 - tol`` holds (asymptotically, orbitally
stable); ``rho > 1 + tol`` fails (unstable); otherwise undecided (neutral: a multiplier
on the unit circle, linearisation decides nothing, e.g. a continuum of cycles); outside
when the map is not differentiable at the fixed point (a corner: one Jacobian per
piece); undecided when Newton found no fixed point.  :data:`STABILITY` holds the words
printed for each.

Settings.  :data:`NEWTON` (:class:`NewtonSettings`) is the one configuration of
Newton's tolerance, its step budget and the verdict's tolerance: ``symhop orbit``, both
sweeps and the region path all use it.

Convergence.  Newton has converged when ``|P(y) - y|_inf <= tol max(1, |y|_inf)`` *and*
the cycle is resolved: a residual that is not small against the cycle itself (more than
``stability_tol`` of the orbit's extent in the chart coordinates), or a period under the
engine's Zeno dwell, is an orbit collapsing toward a point (a Zeno accumulation: the
bouncing ball's apexes shrink by ``e^2`` each bounce, so every absolute tolerance is met
near rest), never a cycle.

Resolution.  A multiplier is a number only as far as the run resolves it:
:attr:`FixedPoint.resolution` is the run's error bound on the multipliers (set by
:func:`certify.orbit.cycle.analyse_cycle` from its accuracy checks), and a multiplier
whose modulus is below it is reported as ``< bound``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from symhop.hybrid import HybridSystemError
from symhop.verdict import Verdict, word

from .returnmap import MapPoint, ReturnMap, ReturnMapError


@dataclass(frozen=True)
class NewtonSettings:
    """Newton on the return map and the verdict (module docstring).

    tol : ``|P(y) - y|_inf <= tol max(1, |y|_inf)`` stops Newton.
    max_iter : Newton steps at most.
    stability_tol : the verdict's tolerance on ``|rho - 1|`` (:func:`classify`), and the
        largest residual, relative to the orbit's extent, of a resolved cycle.
    """

    tol: float = 1e-12
    max_iter: int = 30
    stability_tol: float = 1e-6


#: The one configuration of every fixed-point search (orbit, sweeps, regions).
NEWTON = NewtonSettings()

STABILITY: dict[Verdict, str] = {
    Verdict.HOLDS: "asymptotically stable", Verdict.FAILS: "unstable",
    Verdict.UNDECIDED: "neutral", Verdict.OUTSIDE: "not differentiable",
}


@dataclass(frozen=True)
class FixedPoint:
    """A periodic orbit through the section and its multipliers (results as data)."""

    converged: bool
    message: str
    x: np.ndarray  # full state on the section
    y: np.ndarray  # chart coordinates
    residual: float  # |P(y) - y|
    iterations: int
    period: float  # [s]
    modes: list[str]  # mode sequence of one cycle
    event_times: list[float]
    jacobian: np.ndarray  # A, (n-1) x (n-1)
    monodromy: np.ndarray  # M, n x n
    multipliers: np.ndarray  # nontrivial, sorted by decreasing modulus
    trivial: complex  # the eigenvalue of M left over (close to 1)
    flow_invariance: float  # |M f(x*) - f(x*)| / |f(x*)|: M must fix the flow direction
    spectral_radius: float
    verdict: Verdict
    tolerance: float
    differentiable: bool
    reasons: list[str] = field(default_factory=list)
    piece_radii: list[float] = field(default_factory=list)
    state_names: tuple[str, ...] = ()
    chart_names: tuple[str, ...] = ()
    point: MapPoint | None = None
    #: the run's error bound on the multipliers (nan: not measured); a multiplier whose
    #: modulus is below it is not resolved, only bounded
    resolution: float = float("nan")
    #: where the multipliers come from: ``eigenvalues of A`` or, for a planar smooth
    #: flow, ``exp of the integral of div f`` (Liouville: exact up to the quadrature)
    multiplier_source: str = "eigenvalues of A"

    def resolved(self, value: float) -> bool:
        """Whether a modulus ``value`` is above the run's error bound (``True`` when the
        bound was not measured: then :attr:`resolution` says so)."""
        return not (self.resolution == self.resolution) or abs(value) > self.resolution

    def modulus_text(self, value: float, fmt: str = ".6g") -> str:
        """``|lambda|`` as a number, or ``< bound`` below the run's resolution."""
        if self.resolved(value):
            return format(abs(value), fmt)
        return f"< {self.resolution:.1e}"

    @property
    def stability(self) -> str:
        """The verdict in words: ``asymptotically stable``, ``unstable``, ``neutral``, ``not
        differentiable``, or ``no fixed point found (<why>)``."""
        if not self.converged:
            return f"no fixed point found ({self.message})"
        return word(self.verdict, STABILITY)

    def as_dict(self) -> dict:
        """A JSON-ready summary."""
        def cplx(z: complex) -> list[float]:
            return [float(np.real(z)), float(np.imag(z))]

        ok = [self.resolved(float(abs(z))) for z in self.multipliers]
        below = None if self.resolution != self.resolution else float(self.resolution)
        return {
            "converged": self.converged, "message": self.message,
            "state": {n: float(v) for n, v in zip(self.state_names, self.x)},
            "residual": self.residual, "iterations": self.iterations, "period": self.period,
            "modes": self.modes, "event_times": self.event_times,
            "chart": list(self.chart_names),
            # a multiplier below the run's error bound is null here, and its entry of
            # multiplier_below holds the bound: |lambda| < bound is all the run says
            "multipliers": [cplx(z) if r else None for z, r in zip(self.multipliers, ok)],
            "multiplier_moduli": [float(abs(z)) if r else None
                                  for z, r in zip(self.multipliers, ok)],
            "multiplier_below": [None if r else below for r in ok],
            "multiplier_resolution": self.resolution,
            "multiplier_source": self.multiplier_source,
            "trivial_multiplier": cplx(self.trivial),
            "trivial_error": float(abs(self.trivial - 1.0)),
            "flow_invariance": self.flow_invariance,
            "spectral_radius": (self.spectral_radius if self.resolved(self.spectral_radius)
                                else None),
            "spectral_radius_below": (None if self.resolved(self.spectral_radius)
                                      else below),
            "verdict": self.verdict.value,
            "stability": self.stability,
            "tolerance": self.tolerance, "differentiable": self.differentiable,
            "reasons": self.reasons, "piece_spectral_radii": self.piece_radii,
            "jacobian": self.jacobian.tolist(),
        }


def classify(radius: float, tol: float, resolution: float = 0.0) -> Verdict:
    """The verdict for spectral radius ``radius`` with tolerance ``tol`` (module
    docstring); ``resolution``, the error bound of ``radius`` (nan: not measured, taken
    as 0), widens the undecided band."""
    err = resolution if resolution == resolution else 0.0
    if radius + err < 1.0 - tol:
        return Verdict.HOLDS
    if radius - err > 1.0 + tol:
        return Verdict.FAILS
    return Verdict.UNDECIDED


def collapse(rmap: ReturnMap, point: MapPoint, residual: float,
             stability_tol: float = 0.0) -> str:
    """Why the orbit through ``point`` collapses toward a point (module docstring:
    Convergence), or ``""`` if it does not: its period is under the engine's Zeno dwell,
    or ``residual`` exceeds ``stability_tol`` of its extent in the chart coordinates
    (the largest range of a chart coordinate over the samples of the passage)."""
    passage = point.passage
    dwell = rmap.config.zeno_dwell
    if passage.time <= dwell:
        return (f"the period {passage.time:.3g} s is under the Zeno dwell {dwell:g} s: the "
                "orbit accumulates (Zeno), no cycle")
    extent = passage.extent
    j = rmap.eliminate
    if extent is not None and j is not None:
        ext = float(np.max(np.delete(extent, j))) if extent.size > 1 else float(extent[0])
        if residual > stability_tol * ext:
            return (f"the orbit collapses toward a point: |P(y) - y| = {residual:.2e} is "
                    f"{residual / max(ext, 1e-300):.2g} of the orbit's extent {ext:.2e} "
                    f"after a period of {passage.time:.3g} s (a Zeno accumulation, no cycle)")
    return ""


def _trivial(monodromy: np.ndarray, nontrivial: np.ndarray) -> complex:
    left = list(np.linalg.eigvals(monodromy))
    for z in nontrivial:
        k = int(np.argmin([abs(w - z) for w in left]))
        left.pop(k)
    return complex(left[0])


def _onto_domain(rmap: ReturnMap, y: np.ndarray, slack: float) -> np.ndarray:
    """``y``, or ``y`` moved onto the boundary of a mode's domain when the point it lifts
    to lies outside every domain by at most ``slack`` (a Gauss-Newton step ``x -= h
    grad h / |grad h|^2`` per violated domain function ``h``).

    A Newton iterate converging to a point on a domain boundary (the bouncing ball's
    rest state ``h = 0``, a section touching a guard) lands a rounding error outside;
    ``slack`` is Newton's own convergence scale, so only a move Newton could not see is
    made, and a point farther out is left as it is (the map is undefined there)."""
    system, p = rmap.system, rmap.p
    x = rmap.lift(y)
    for m in system.modes:
        if all(float(h(x, p)) >= 0.0 for h in m.domain):
            return y
    xs = ca.SX.sym("x", system.nx)
    for m in system.modes:
        z = x.copy()
        for h in m.domain:
            v = float(h(z, p))
            if v < 0.0:
                g = np.asarray(ca.Function("dh", [xs], [ca.jacobian(h(xs, p), xs)])(z),
                               dtype=float).reshape(-1)
                if np.any(g):
                    z = z - v * g / float(g @ g)
        if (float(np.max(np.abs(z - x))) <= slack
                and all(float(h(z, p)) >= 0.0 for h in m.domain)):
            return rmap.coords(z)
    return y


def _newton(rmap: ReturnMap, y: np.ndarray, point: MapPoint, mode: str | None, tol: float,
            max_iter: int) -> tuple[np.ndarray, MapPoint, bool, str, int]:
    """Damped least-squares Newton on ``P(y) - y`` from ``y`` (``point = P(y)``): the step
    is halved until the residual decreases (or the step is below 1e-3); a trial where the
    map is undefined (the flow stops before the section, or the point lies in no mode's
    domain: not the user's input, Newton's step) is halved too.  Returns the last ``y``,
    its map point, whether it converged, the message and the number of steps."""
    converged, message, it = False, "", 0
    refused = ""  # why the last full Newton step was refused (the map undefined there)
    for it in range(max_iter + 1):
        r = point.y1 - y
        res = float(np.max(np.abs(r)))
        scale = tol * max(1.0, float(np.max(np.abs(y))))
        if res <= scale:
            converged, message = True, f"|P(y) - y| = {res:.2e} after {it} Newton steps"
            break
        if it == max_iter:
            message = f"no convergence in {max_iter} Newton steps (|P(y) - y| = {res:.2e})"
            if refused:
                message += f"; the full Newton step lands where the map is undefined: {refused}"
            break
        assert point.jacobian is not None
        J = point.jacobian - np.eye(y.size)
        # directions with a singular value of DP - I below 1e-9 of the largest are a
        # neutral family (a multiplier within ~1e-9 of 1, far inside the verdict's
        # tolerance): the least-squares step leaves them, instead of amplifying the
        # noise in them (with rcond 1e-12 slip's energy family stalled Newton at
        # |P(y) - y| = 6e-11 under one OpenBLAS kernel and converged under another)
        dy = np.linalg.lstsq(J, -r, rcond=1e-9)[0]
        step, refused = 1.0, ""
        while True:
            target = _onto_domain(rmap, y + step * dy, scale)
            try:
                trial = rmap.evaluate(target, mode=mode)
                if np.max(np.abs(trial.y1 - target)) < res or step < 1e-3:
                    break
            except (ReturnMapError, HybridSystemError) as exc:
                if step < 1e-3:
                    raise ReturnMapError(str(exc)) from None
                if step == 1.0:
                    refused = str(exc)
            step *= 0.5
        y, point = target, trial
    return y, point, converged, message, it


def find_fixed_point(rmap: ReturnMap, x_guess: np.ndarray, *, mode: str | None = None,
                     tol: float = NEWTON.tol, max_iter: int = NEWTON.max_iter,
                     stability_tol: float = NEWTON.stability_tol) -> FixedPoint:
    """Newton on the return map from ``x_guess`` (a point near the section).

    Parameters
    ----------
    rmap : ReturnMap
    x_guess : array, shape (nx,)
        Initial guess; it is put on the section by the chart.
    mode : str, optional
        Mode of the starting points (default: the system's ``mode_of``).
    tol : float
        Stop when ``|P(y) - y|_inf <= tol * max(1, |y|_inf)`` (default :data:`NEWTON`);
        a collapsing orbit (:func:`collapse`) is not converged.
    max_iter : int
    stability_tol : float
        Tolerance of the verdict (see :func:`classify`); it should exceed the
        accuracy of the multipliers (the FD cross-check and the trivial multiplier's
        distance to 1 measure it).
    """
    if max_iter < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")
    if not tol > 0:
        raise ValueError(f"tol must be > 0, got {tol}")
    y = rmap.coords(np.asarray(x_guess, dtype=float))
    try:
        point = rmap.evaluate(y, mode=mode)
    except ReturnMapError as exc:
        raise ReturnMapError(f"the return map is undefined at the initial guess "
                             f"{np.asarray(x_guess).tolist()}: {exc}") from None
    y, point, converged, message, it = _newton(rmap, y, point, mode, tol, max_iter)
    if converged:
        why = collapse(rmap, point, float(np.max(np.abs(point.y1 - y))), stability_tol)
        if why:
            converged, message = False, why
    A = point.jacobian
    M = point.passage.monodromy
    assert A is not None and M is not None
    lam = np.linalg.eigvals(A)
    lam = lam[np.argsort(-np.abs(lam), kind="stable")]
    radius = float(np.max(np.abs(lam))) if lam.size else 0.0
    differentiable = point.passage.differentiable
    radii: list[float] = []
    if differentiable:
        verdict = classify(radius, stability_tol)
    else:
        try:
            radii = sorted(float(np.max(np.abs(np.linalg.eigvals(P))))
                           for P in point.jacobian_pieces())
        except ReturnMapError:
            radii = []
        verdict = Verdict.OUTSIDE
    if not converged:
        verdict = Verdict.UNDECIDED
    x = rmap.lift(y)
    f0 = point.passage.flow0
    assert f0 is not None
    invariance = float(np.linalg.norm(M @ f0 - f0)) / max(float(np.linalg.norm(f0)), 1e-300)
    names = rmap.system.state_names
    j = rmap.eliminate
    return FixedPoint(
        converged, message, x, y, float(np.max(np.abs(point.y1 - y))), it,
        float(point.passage.time), point.passage.modes,
        [float(e.event.time) for e in point.passage.events],
        A, M, lam, _trivial(M, lam), invariance, radius, verdict, stability_tol, differentiable,
        point.passage.reasons, radii, names, tuple(n for i, n in enumerate(names) if i != j),
        point,
    )
