"""Re-evaluate every counterexample of an identity audit in floating point with CasADi.

The audit (:mod:`certify.identities`) decides a failure in exact arithmetic.  This is
the independent check: at each counterexample state the claim is rebuilt as a CasADi
function of ``(x, u, p)`` and evaluated in floats; the state must lie in the mode's
domain and branch (to 1e-9), and the claim must be violated by the reported residual
(relative 1e-6).  A span claim's reported row vector must be out of reach of the
matrix's columns (least squares, in floats).  The report runs it on every audit it
shows; the tests on the small-angle audit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .identities import Audit, Claim, ClaimResult


@dataclass
class Recheck:
    """How many counterexamples were re-evaluated, and what did not reproduce."""

    checked: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.problems


def _span_problem(claim: Claim, setting: Any, v: ClaimResult, params: np.ndarray
                  ) -> str | None:
    """The reported row vector must be out of reach of the span claim's columns."""
    import sympy

    assert claim.span is not None and v.counterexample is not None
    a_sym, names = claim.span(setting)
    pnames = setting.variables.param_names
    at = {sympy.Symbol(n): float(params[pnames.index(n)]) for n in names}
    rows = claim.span_rows
    a = np.array(a_sym.xreplace(at), dtype=float).reshape(len(rows), a_sym.cols)
    w = np.array([v.counterexample[k] for k in rows])
    sol = np.linalg.lstsq(a, w, rcond=None)[0] if a_sym.cols else np.zeros(0)
    if np.linalg.norm(a @ sol - w) > 1e-3:
        return None
    return "the reported vector is in the columns' span"


def recheck_failures(audit: Audit, params: Sequence[float] | None = None) -> Recheck:
    """Re-evaluate every counterexample of ``audit`` (see the module docstring) at the
    parameter values ``params`` (default: the problem's)."""
    problem = audit.problem
    var = problem.variables
    p = np.array(var.param_values if params is None else params, dtype=float)
    claims = {c.key: c for c in problem.claims}
    settings = {(s.mode_name, s.branch_name): s for s in problem.settings()}
    out = Recheck()
    for v in audit.verdicts:
        if v.counterexample is None:
            continue
        out.checked += 1
        where = f"{v.claim} in {v.mode} ({v.branch})"
        claim = claims[v.claim]
        s = settings[(v.mode, v.branch)]
        if claim.rank:
            problem_text = _span_problem(claim, s, v, p)
            if problem_text:
                out.problems.append(f"{where}: {problem_text}")
            continue
        lhs, rhs = claim.build(s)
        diff = lhs - rhs if claim.kind == "eq" else lhs
        f = ca.Function("f", [var.x, var.u, var.p], [ca.vec(diff), ca.vertcat(*s.region)])
        x = np.array([v.counterexample[n] for n in var.state_names])
        u = np.array([v.counterexample.get(n, 0.0) for n in var.input_names])
        d, r = (np.asarray(o).ravel() for o in f(x, u, p))
        worst = d.max() if claim.kind == "le0" else d[np.argmax(np.abs(d))]
        if r.size and r.min() < -1e-9:
            out.problems.append(f"{where}: the point is outside the mode/branch ({r.min():.3g})")
        elif (claim.kind == "le0" and not worst > 0) or (claim.kind == "eq"
                                                          and not abs(worst) > 1e-9):
            out.problems.append(f"{where}: CasADi finds no violation ({worst:.3g})")
        elif v.residual is None or not np.isclose(worst, v.residual, rtol=1e-6, atol=1e-9):
            out.problems.append(f"{where}: residual {worst:.6g} vs reported {v.residual}")
    return out
