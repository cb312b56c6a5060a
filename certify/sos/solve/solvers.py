"""How an :class:`~.program.SOSProgram` is solved: Clarabel directly, or cvxpy.

Clarabel through its own interface (:mod:`.clarabel_direct`) when it applies, else the
program goes to cvxpy as one sparse equality ``A w = b`` and one cone constraint per
Gram block (PSD, SDD as 2x2 blocks, DD as diagonal dominance), each with the program's
margin; on a solver error or an inaccurate solve, SCS (:data:`FALLBACKS`).  The result
is a :class:`~.solution.Solution`, a candidate for the exact rounding, never a proof.
"""

from __future__ import annotations

import time
import warnings
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .program import SOSProgram
from .solution import Solution, failure_text, solver_failure

if TYPE_CHECKING:  # cvxpy is imported only by the solves that need it (1.4 s)
    import cvxpy as cp

SOLVERS: tuple[str, ...] = ("CLARABEL", "SCS", "CVXOPT")
FALLBACKS: tuple[str, ...] = ("CLARABEL", "SCS")
SCS_MAX_ITERS = 5000  # the fallback must fail fast; an inaccurate answer is not a proof


def solve(prog: SOSProgram, solver: str = "CLARABEL", fallback: bool = True,
          verbose: bool = False) -> Solution:
    """Solve ``prog``'s feasibility problem; on a solver error or an inaccurate solve try
    SCS (``fallback``)."""
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    order = [solver] + ([s for s in FALLBACKS if s != solver] if fallback else [])
    last: Solution | None = None
    for name in order:
        sol = _solve_once(prog, name, verbose)
        if sol.status in ("optimal", "infeasible", "unbounded"):
            return sol  # a clean verdict: no fallback (an infeasible SDP stays infeasible)
        if last is None or (sol.ok and not last.ok):
            last = sol
    assert last is not None  # order is never empty
    return last


def _solve_once(prog: SOSProgram, solver: str, verbose: bool) -> Solution:
    t0 = time.perf_counter()
    if prog.n == 0:
        return Solution("optimal", np.zeros(0), solver, 0.0, 0.0)
    from . import clarabel_direct

    if solver == "CLARABEL" and clarabel_direct.applies(prog):
        return clarabel_direct.solve(prog, verbose=verbose)
    import cvxpy as cp

    w = cp.Variable(prog.n)
    a, b = prog.rows()
    cons = [a @ w == b] if a.shape[0] else []
    cons += _cone_constraints(prog, w)
    prob = cp.Problem(cp.Minimize(0), cons)
    t1 = time.perf_counter()
    try:
        with warnings.catch_warnings():  # an inaccurate status is reported, not warned
            warnings.simplefilter("ignore")
            opts = {"max_iters": SCS_MAX_ITERS} if solver == "SCS" else {}
            prob.solve(solver=solver, verbose=verbose, **opts)
    except BaseException as exc:  # noqa: B036 - Clarabel panics raise a BaseException
        if not solver_failure(exc):  # Ctrl-C, SIGTERM, exit: they end the run
            raise
        return Solution("solver_error", None, solver, t1 - t0, time.perf_counter() - t1,
                        failure_text(exc))
    t2 = time.perf_counter()
    vals = None if w.value is None else np.asarray(w.value, dtype=float)
    return Solution(str(prob.status), vals, solver, t1 - t0, t2 - t1)


def _cone_constraints(prog: SOSProgram, w: "cp.Variable") -> "list[cp.Constraint]":
    import cvxpy as cp

    cons: list[cp.Constraint] = []
    for b in prog.blocks:
        n = b.size
        if n == 0:
            continue
        rows, cols = [], []
        for i in range(n):
            for j in range(n):
                rows.append(j * n + i)  # column-major vec
                cols.append(b.index(i, j))
        sel = sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n * n, prog.n))
        vec = sel @ w
        eye = np.eye(n).reshape(-1, order="F") * prog.margin
        if b.cone == "sos":
            q = cp.reshape(vec - eye, (n, n), order="F")
            cons.append(cp.PSD(q) if n > 1 else q >= 0)
        elif b.cone == "dsos":
            q = cp.reshape(vec - eye, (n, n), order="F")
            cons.append(2 * cp.diag(q) - cp.sum(cp.abs(q), axis=1) >= 0)
        else:
            cons.extend(_sdd_constraints(vec - eye, n))
    return cons


def _sdd_constraints(vec: "cp.Expression", n: int) -> "list[cp.Constraint]":
    """``Q`` (given as its column-major vec) is a sum of PSD 2x2 blocks on pairs."""
    import cvxpy as cp

    if n == 1:
        return [vec >= 0]
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    m = len(pairs)
    a, bb, c = cp.Variable(m), cp.Variable(m), cp.Variable(m)
    ra, rb, rc = [], [], []
    for k, (i, j) in enumerate(pairs):
        ra.append((i * n + i, k))
        rc.append((j * n + j, k))
        rb.append((j * n + i, k))
        rb.append((i * n + j, k))

    def mat(entries: list[tuple[int, int]]) -> sp.csr_matrix:
        rr, cc = zip(*entries)
        return sp.csr_matrix((np.ones(len(rr)), (rr, cc)), shape=(n * n, m))

    return [vec == mat(ra) @ a + mat(rb) @ bb + mat(rc) @ c,
            cp.SOC(a + c, cp.vstack([2 * bb, a - c]), axis=0)]


__all__ = ["FALLBACKS", "SCS_MAX_ITERS", "SOLVERS", "solve"]
