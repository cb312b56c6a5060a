"""One periodic orbit of any hybrid system: fixed point, checks of its Jacobian, certificate.

:func:`analyse_cycle` is the analysis ``symhop orbit`` reports for every model, and
each cell of a parameter sweep runs the same one: Newton on the return map
(:data:`~certify.orbit.fixedpoint.NEWTON`), the finite-difference cross-check of the
exact Jacobian, the accuracy check (the fixed point and ``A`` again with the step
halved, or at ``rtol / 100``) and, when the cycle is asymptotically stable, an exact
Lyapunov certificate of the computed Jacobian.

Resolution.  The accuracy check measures how far the multipliers are from those of the
exact flow: ``max(max |d lambda|, n max |dA|)`` is the run's error bound on them
(:attr:`FixedPoint.resolution`; an estimate from two runs, not a rigorous enclosure).
A multiplier below it is reported as ``< bound``, and the verdict is taken with it.  For
a planar smooth flow (two states, one mode, no event on the cycle) the one nontrivial
multiplier is ``exp(oint div f dt)`` (Liouville), integrated with the state by the
engine: far below what the Jacobian of the map resolves (the Van der Pol cycle at
``mu = 10`` has ``3.7e-136``), it is the multiplier reported there.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any, Callable

import casadi as ca
import numpy as np

from symhop.engine import DEFAULT, EngineConfig
from symhop.hybrid import HybridSystem, Mode
from symhop.simulate import simulate
from symhop.verdict import Verdict

from .fixedpoint import NEWTON, FixedPoint, classify, find_fixed_point
from .lyap import LyapunovCertificate, lyapunov_certificate
from .returnmap import ReturnMap


@dataclass(frozen=True)
class GaitAnalysis:
    """Everything ``symhop orbit`` reports about one cycle of a model."""

    controller: str
    full: FixedPoint
    #: ``(name, title, fixed point or None)`` of each invariant subsystem of the model
    #: (:class:`symhop.models.Subsystem`); None: its Newton failed
    subsystems: tuple[tuple[str, str, FixedPoint | None], ...]
    fd_error: float  # max |A - A_fd| / max(1, max |A|)
    step_error: float  # max |A(h) - A(h/2)|: discretisation error of the linearisation
    multiplier_step_error: float  # max |lambda_i(h) - lambda_i(h/2)| (sorted by modulus)
    certificate: LyapunovCertificate | None  # None: not attempted (the cycle is not stable)
    seconds: float
    model: str = ""
    #: ``(field, why)`` for each check that was not measured (its value is nan here, and
    #: ``null`` in :meth:`as_dict`): skipped (``--no-fd``) or its Newton did not converge
    unmeasured: tuple[tuple[str, str], ...] = ()

    @property
    def vertical(self) -> FixedPoint | None:
        """The fixed point of the first subsystem (the hopper's vertical one), if any."""
        return self.subsystems[0][2] if self.subsystems else None

    @property
    def jacobian_error(self) -> float:
        """An *estimate* (not a rigorous bound) of ``|A_true - A|_2`` from the measured
        errors (the accuracy-check difference, and the finite-difference gap scaled back),
        ``n * max-abs``; nan if neither was measured.  Rigorous enclosures of the map and
        its derivative are :mod:`certify.region`'s job."""
        a = self.full.jacobian
        parts = [e for e in (self.step_error, self.fd_error * max(1.0, float(np.max(np.abs(a)))))
                 if np.isfinite(e)]
        return float(a.shape[0] * max(parts)) if parts else float("nan")

    def certificate_word(self) -> str:
        """``holds`` only when the exact certificate of the computed ``A`` also survives the
        measured error of ``A``; otherwise says what it covers."""
        c = self.certificate
        if c is None:
            return "not attempted (not stable)"
        if not c.passed:
            return "not certified: " + c.message
        err = self.jacobian_error
        if np.isfinite(err) and c.robust_to > err:
            return (f"holds for the computed A (exact), and its float robustness margin "
                    f"norm2(dA) < {c.robust_to:.2g} exceeds the estimated error {err:.1e} of A "
                    "(an estimate, not a proof for the true A)")
        return (f"holds for the computed A only (survives norm2(dA) < {c.robust_to:.2g}; "
                f"measured error of A {err:.1e})")

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary: strict JSON (a number that was not measured is ``null``,
        and ``unmeasured`` says why, field by field)."""
        why = dict(self.unmeasured)
        if not np.isfinite(self.jacobian_error):
            why["jacobian_error_bound"] = ("no fixed point" if not self.full.converged else
                                           "neither the FD check nor the accuracy check ran")
        data = {"model": self.model, "controller": self.controller,
                "full": self.full.as_dict(),
                "subsystems": {name: None if fp is None else fp.as_dict()
                               for name, _, fp in self.subsystems},
                "fd_relative_error": self.fd_error, "step_halving_error": self.step_error,
                "multiplier_step_halving_error": self.multiplier_step_error,
                "lyapunov": None if self.certificate is None else self.certificate.as_dict(),
                "lyapunov_verdict": self.certificate_word(),
                "jacobian_error_bound": self.jacobian_error,
                "seconds": self.seconds}
        data = finite_or_null(data, "", why)
        data["unmeasured"] = why
        return data


def finite_or_null(value: Any, path: str, why: dict[str, str]) -> Any:
    """``value`` with every nan or infinite float replaced by ``None`` (JSON has neither);
    a replaced field with no reason in ``why`` gets one (``"not finite"``)."""
    if isinstance(value, dict):
        return {k: finite_or_null(v, f"{path}.{k}" if path else k, why)
                for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(v, f"{path}[{i}]", why) for i, v in enumerate(value)]
    if isinstance(value, float) and not np.isfinite(value):
        why.setdefault(path, f"not finite ({value})")
        return None
    return value


def liouville(system: HybridSystem, fp: FixedPoint, rmap: ReturnMap
              ) -> tuple[float, float] | None:
    """``(log lambda, its error)`` for the nontrivial multiplier of a planar smooth cycle:
    ``log lambda = oint div f dt`` over one period from the fixed point, integrated by
    the engine as a third state at the map's tolerances and at ``rtol / 100`` (the
    difference is the error).  ``None`` where it does not apply (not two states, an
    event on the cycle, a fixed step)."""
    if (system.nx != 2 or not fp.converged or fp.point is None or fp.point.passage.events
            or rmap.step is not None):
        return None
    m = system.mode_index(fp.modes[0])
    x, u, p = ca.SX.sym("x", 3), ca.SX.sym("u", 0), ca.SX.sym("p", system.npar)
    f = rmap.flow(m)(x[:2], p)
    div = ca.trace(ca.jacobian(f, x[:2]))
    flow = ca.Function("liouville", [x, u, p], [ca.vertcat(f, div)], ["x", "u", "p"], ["xdot"])
    aug = HybridSystem(f"{system.name}_liouville", (*system.state_names, "log_lambda"), (),
                       system.param_names, (Mode(system.modes[m].name, flow),), (),
                       rmap.p.copy())
    cfg = rmap.config.with_(fixed_step=None)
    finer = cfg.with_(rtol=max(cfg.rtol / 100, 1e-15), atol=cfg.atol / 100)
    out = []
    for c in (cfg, finer):
        traj = simulate(aug, [*fp.x, 0.0], fp.period, config=c)
        out.append(float(traj.final_state[2]))
    return out[1], abs(out[1] - out[0])


def resolve(full: FixedPoint, rmap: ReturnMap, lam_err: float, step_err: float,
            stability_tol: float = NEWTON.stability_tol) -> FixedPoint:
    """``full`` with its multipliers' resolution (module docstring) and the verdict
    taken with it; for a planar smooth cycle, Liouville's multiplier."""
    if not full.converged:
        return full
    parts = [e for e in (lam_err, full.jacobian.shape[0] * step_err) if e == e]
    bound = max(parts) if parts else float("nan")
    exact = liouville(rmap.system, full, rmap)
    if exact is not None:
        log_lam, err = exact
        lam = math.exp(log_lam)
        full = replace(full, multipliers=np.array([complex(lam)]), spectral_radius=lam,
                       multiplier_source="exp of the integral of div f (Liouville)")
        bound = lam * math.expm1(err) if err < 700 else float("inf")
    verdict = full.verdict
    if full.differentiable:
        verdict = classify(full.spectral_radius, stability_tol, bound)
    return replace(full, resolution=bound, verdict=verdict)


def analyse_cycle(make_map: Callable[..., ReturnMap], guess: np.ndarray, *,
                  step: float | None, check_fd: bool = True, check_step: bool = True,
                  certify: bool = True, controller: str = "none",
                  model: str = "") -> GaitAnalysis:
    """Fixed point of ``make_map(step)`` from ``guess`` (Newton with
    :data:`~certify.orbit.fixedpoint.NEWTON`); the FD cross-check (the analytic Jacobian
    of the map against central differences of the same map); the accuracy check (the
    fixed point and ``A`` again with ``make_map(step / 2)`` for a fixed step, else
    ``make_map(None, config)`` at ``rtol / 100``), which gives the multipliers their
    resolution (module docstring); a Lyapunov certificate when the cycle is
    asymptotically stable.  ``subsystems`` is empty."""
    start = time.perf_counter()
    full_map = make_map(step)
    full = find_fixed_point(full_map, guess)
    fd = float("nan")
    skipped: list[tuple[str, str]] = []
    if not full.converged:
        skipped += [(k, "no fixed point") for k in (
            "fd_relative_error", "step_halving_error", "multiplier_step_halving_error")]
    elif not check_fd:
        skipped.append(("fd_relative_error", "skipped (check_fd=False; symhop orbit --no-fd)"))
    if full.converged and not check_step:
        skipped += [(k, "skipped (check_step=False; symhop orbit --no-fd)")
                    for k in ("step_halving_error", "multiplier_step_halving_error")]
    if check_fd and full.converged:
        a_fd = full_map.jacobian_fd(full.y)
        fd = float(np.max(np.abs(a_fd - full.jacobian)) / max(1.0, np.max(np.abs(full.jacobian))))
    step_err = lam_err = float("nan")
    if check_step and full.converged:
        finer = (make_map(step / 2) if step is not None else make_map(None, finer_config()))
        half = find_fixed_point(finer, full.x)
        if half.converged:
            step_err = float(np.max(np.abs(half.jacobian - full.jacobian)))
            lam_err = float(np.max(np.abs(half.multipliers - full.multipliers)))
        else:
            skipped += [(k, f"the accuracy check's Newton did not converge ({half.message})")
                        for k in ("step_halving_error", "multiplier_step_halving_error")]
    full = resolve(full, full_map, lam_err, step_err)
    cert = None
    if certify and full.converged and full.verdict in (Verdict.HOLDS, Verdict.OUTSIDE):
        if full.multiplier_source != "eigenvalues of A":  # Liouville: A is the multiplier
            mats = [np.array([[full.spectral_radius]])]
        else:
            mats = [full.jacobian] if full.differentiable else (
                full.point.jacobian_pieces() if full.point is not None else [full.jacobian])
        cert = lyapunov_certificate(mats)
    return GaitAnalysis(controller, full, (), fd, step_err, lam_err, cert,
                        time.perf_counter() - start, model, tuple(skipped))


def finer_config(config: EngineConfig | None = None) -> EngineConfig:
    """The accuracy check's engine settings: ``rtol`` and ``atol`` divided by 100."""
    cfg = config or DEFAULT
    return cfg.with_(rtol=max(cfg.rtol / 100, 1e-15), atol=cfg.atol / 100)
