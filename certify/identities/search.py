"""The counterexample search: float screening of sampled states, exact re-check of the
most plausible violators (rational arithmetic; 50-digit mpmath where trig occurs)."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import casadi as ca
import mpmath
import numpy as np

from symhop.models.identities import IdentityClaim, IdentitySetting

from ..symbolic import exact_evaluator, numpy_evaluator


@lru_cache(maxsize=4)
def _cached_samples(samples, values: tuple[float, ...]) -> np.ndarray:
    """The 30000 candidate states of ``samples`` for the parameter values ``values``
    (read-only: copy before changing)."""
    pts = samples(30000, values, 7)
    pts.setflags(write=False)
    return pts


_TINY = mpmath.mpf(10) ** -30  # far above the 50-digit rounding of mpmath branches


@dataclass(frozen=True)
class Search:
    """What the counterexample search found for one claim in one setting."""

    found: tuple[dict[str, float], float] | None  # (state, residual at it), exactly checked
    inside: int  # sampled states inside the mode's domain and branch (of the 30000)


def counterexample(setting: IdentitySetting, diff: ca.SX, claim: IdentityClaim,
                   params: tuple[float, ...], assume: bool = False) -> Search:
    """A rational state in the region where the claim fails, verified exactly.

    Candidates (the variables' ``samples`` at the parameter values ``params``) are
    screened in floats (numpy replay of the CasADi graph on 30000 states); the most
    plausible violating ones (the variables' ``cost``, lowest first) are rounded to 4
    decimals and re-evaluated in exact rational arithmetic
    (:func:`certify.symbolic.exact_evaluator`, parameters as decimal rationals): the
    point is returned only if it is inside the region and violates the claim exactly
    (50-digit mpmath where ``sin``/``cos`` occur)."""
    v = setting.variables
    xs = ca.vertcat(v.x, v.u)
    region = ca.vertcat(*setting.region)
    fixed = {v.state_names.index(n) for n in (claim.assume if assume else ()) + claim.at_rest}
    f = ca.Function("cex", [xs, v.p], [ca.vec(diff), region])
    pts = _cached_samples(v.samples, params).copy()
    for i in fixed:
        pts[i] = 0.0
    if not claim.open_loop:
        pts[len(v.state_names):] = 0.0
    with np.errstate(all="ignore"):
        d, r = numpy_evaluator(f)(pts, np.array(params, dtype=float))
    ok = np.all(r >= 1e-9, axis=0)
    score = np.max(d, axis=0) if claim.kind == "le0" else np.max(np.abs(d), axis=0)
    bad = ok & (score > 1e-9)
    if np.any(bad & (score > 1e-4)):  # a residual well above rounding, if there is one
        bad &= score > 1e-4
    cost = np.where(bad, v.cost(pts, params), np.inf)  # plausible states first
    order = np.argsort(cost)[:20]
    p_exact = [Fraction(repr(float(val))) for val in params]
    exact = exact_evaluator(f)
    for j in order:
        if not np.isfinite(cost[j]):
            break
        point = [Fraction(f"{pts[k, j]:.4f}") for k in range(pts.shape[0])]
        val, reg = exact(point, p_exact)
        if any(v < 0 or (not isinstance(v, Fraction) and v < _TINY) for v in reg):
            continue
        worst = max(val) if claim.kind == "le0" else max(val, key=abs)
        size = worst if claim.kind == "le0" else abs(worst)
        if size > 0 and (isinstance(size, Fraction) or size > _TINY):
            names = v.state_names + (v.input_names if claim.open_loop else ())
            return Search(({nm: float(x) for nm, x in zip(names, point)}, float(worst)),
                          int(ok.sum()))
    return Search(None, int(ok.sum()))
