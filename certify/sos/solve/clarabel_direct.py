"""An SOS program handed to Clarabel directly, in the conic form it reads, without cvxpy.

Clarabel solves ``min 1/2 x'Px + q'x  s.t.  A x + s = b, s in K``.  Our programs are
feasibility problems whose unknowns ``w`` are already the upper triangles of the Gram
matrices (and free coefficients): the coefficient-matching rows ``A_eq w = b_eq`` are the
zero cone, and each Gram block ``Q`` gives ``s = svec(Q - margin I)`` in Clarabel's
PSD-triangle cone (column-major upper triangle, off-diagonal entries scaled by
``sqrt 2``), i.e. rows ``-scale * w_ij`` with right-hand side ``-scale * margin``.
Nothing else is built, so no canonicalisation runs (cvxpy's took 40 % of each solve of
the hopper's programs and its import 1.4 s of every start-up; ``bench/bench_sos.py``).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Mapping

import numpy as np
import scipy.sparse as sp

from .solution import Solution, failure_text, solver_failure

if TYPE_CHECKING:
    from .program import GramBlock, SOSProgram
    from .symmetry import Reduction

#: Clarabel status -> the cvxpy-style status words the rest of the code reads
STATUS: dict[str, str] = {
    "Solved": "optimal", "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible", "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded", "AlmostDualInfeasible": "unbounded_inaccurate",
}


def applies(prog: "SOSProgram") -> bool:
    """Only SOS (PSD) blocks are built here; DSOS / SDSOS go through cvxpy."""
    return all(b.cone == "sos" for b in prog.blocks)


#: a cone of the conic form: ("zero" | "nonneg", rows) or ("psd", matrix size)
ConeSpec = tuple[str, int]


def conic_rows(prog: "SOSProgram", red: "Reduction | None" = None,
               margin: float | None = None) -> tuple[sp.csc_matrix, np.ndarray, list[ConeSpec]]:
    """``(A, b, cones)`` of the program, ``A w + s = b``, ``s`` in the cones in order.

    Each PSD cone is the column-major upper triangle of ``Q - margin I`` (off-diagonal
    entries scaled by ``sqrt 2``); ``margin`` defaults to the program's.  With a
    sign-symmetry reduction ``red`` (:mod:`certify.sos.solve.symmetry`) only the invariant
    unknowns are columns (in their order), the rows of non-invariant monomials (which then
    read ``0 = 0``) are dropped and each Gram block is one cone per class.
    """
    margin = prog.margin if margin is None else margin
    keep = np.ones(prog.n, dtype=bool) if red is None else np.array(red.keep, dtype=bool)
    col = np.cumsum(keep) - 1  # full index -> reduced column
    a_eq, b_eq = prog.rows()
    if red is not None and a_eq.shape[0]:
        used = np.asarray(abs(a_eq[:, keep]).sum(axis=1)).ravel() > 0
        if np.any(b_eq[~used] != 0):  # cannot happen for an invariant program
            raise ValueError("sign-symmetry reduction dropped a row with a nonzero constant")
        a_eq, b_eq = a_eq[used][:, keep], b_eq[used]
    rows, cols, vals, rhs = [], [], [], []
    cones: list[ConeSpec] = [("zero", a_eq.shape[0])] if a_eq.shape[0] else []
    r2 = math.sqrt(2.0)
    groups: list[tuple[GramBlock, tuple[int, ...]]] = []  # (block, basis positions) per cone
    for blk in prog.blocks:
        parts = red.classes[blk.name] if red is not None else (tuple(range(blk.size)),)
        groups.extend((blk, p) for p in parts if p)
    singles = [blk.index(p[0], p[0]) for blk, p in groups if len(p) == 1]
    r = 0
    for v in singles:  # 1x1 blocks: w - margin >= 0, grouped in one nonnegative cone
        rows.append(r)
        cols.append(col[v])
        vals.append(-1.0)
        rhs.append(-margin)
        r += 1
    if singles:
        cones.append(("nonneg", len(singles)))
    for blk, part in groups:
        if len(part) < 2:
            continue
        for jj, j in enumerate(part):
            for i in part[:jj + 1]:
                scale = 1.0 if i == j else r2
                rows.append(r)
                cols.append(col[blk.index(i, j)])
                vals.append(-scale)
                rhs.append(-scale * margin if i == j else 0.0)
                r += 1
        cones.append(("psd", len(part)))
    a_cone = sp.csr_matrix((vals, (rows, cols)), shape=(r, int(keep.sum())))
    a = sp.vstack([a_eq, a_cone]).tocsc()
    b = np.concatenate([b_eq, np.array(rhs)])
    return a, b, cones


def conic_data(prog: "SOSProgram", red: "Reduction | None" = None
               ) -> tuple[sp.csc_matrix, np.ndarray, list[object]]:
    """:func:`conic_rows` with Clarabel's cone objects."""
    a, b, spec = conic_rows(prog, red)
    return a, b, clarabel_cones(spec)


def clarabel_cones(spec: list[ConeSpec]) -> list[object]:
    """Clarabel's cone objects of ``spec``."""
    import clarabel

    make = {"zero": clarabel.ZeroConeT, "nonneg": clarabel.NonnegativeConeT,
            "psd": clarabel.PSDTriangleConeT}
    return [make[kind](size) for kind, size in spec]


#: The largest dense factor a program may ask Clarabel for [bytes].  Clarabel allocates
#: ``8 t^2`` bytes for a PSD block of size ``n``, ``t = n (n + 1) / 2`` (measured: a
#: ``symhop-sat`` four-leg claim with ``n = 924`` aborted the whole process with "memory
#: allocation of 1461024180000 bytes failed"; a Rust allocation failure cannot be
#: caught).  8 GiB admits ``n <= 251`` (the hopper's largest so far: 210, 3.9 GB).
MAX_DENSE_BYTES = 8 * 2**30


def largest_psd(spec: list[ConeSpec]) -> int:
    """The size ``n`` of the largest PSD cone of ``spec`` (0 if none)."""
    return max([size for kind, size in spec if kind == "psd"] + [0])


def dense_bytes(spec: list[ConeSpec]) -> int:
    """``8 t^2`` bytes, ``t = n (n + 1) / 2``, for the largest PSD cone of ``spec``."""
    n = largest_psd(spec)
    return 8 * (n * (n + 1) // 2) ** 2


#: tried when the default settings end in a NumericalError: on the hopper's stance
#: decrease programs Clarabel then reports a clean "infeasible" in 0.2 s, where the SCS
#: fallback spent 2-3 s on an "optimal_inaccurate" point that never rounds
RETRY: dict[str, object] = {"static_regularization_constant": 1e-6}


def solve(prog: "SOSProgram", settings: Mapping[str, object] | None = None,
          verbose: bool = False, symmetry: bool = True) -> "Solution":
    """Solve ``prog`` (SOS blocks only) with Clarabel; see the module docstring.

    With ``symmetry`` the program's sign symmetries (:mod:`certify.sos.solve.symmetry`) shrink
    the program first; the returned point is always one of the full program.  A
    ``NumericalError`` under the given settings is retried once with :data:`RETRY`.
    """
    red = None
    if symmetry:
        from .symmetry import reduce

        red = reduce(prog)
        red = None if red.trivial else red
    sol = _solve(prog, red, settings, verbose)
    if sol.message == "Clarabel: NumericalError" and not settings:
        again = _solve(prog, red, RETRY, verbose)
        if again.status != "solver_error":
            return again
    return sol


def _solve(prog: "SOSProgram", red: "Reduction | None", settings: Mapping[str, object] | None,
           verbose: bool) -> "Solution":
    import clarabel

    t0 = time.perf_counter()
    a, b, spec = conic_rows(prog, red)
    need = dense_bytes(spec)
    if need > MAX_DENSE_BYTES:  # refuse: Clarabel would abort the process, not fail
        return Solution("solver_error", None, "CLARABEL", time.perf_counter() - t0, 0.0,
                        f"Clarabel not run: a PSD block of size {largest_psd(spec)} needs "
                        f"{need / 1e9:.3g} GB of dense factor (limit "
                        f"{MAX_DENSE_BYTES / 1e9:.3g} GB)")
    cones = clarabel_cones(spec)
    nx = a.shape[1]
    opts = clarabel.DefaultSettings()
    opts.verbose = verbose
    # no thread pool: our programs are small, and a pool started here would be inherited,
    # dead, by a process forked later (--jobs), which then blocks in its next solve
    opts.max_threads = 1
    for key, value in (settings or {}).items():
        setattr(opts, key, value)
    p = sp.csc_matrix((nx, nx))
    t1 = time.perf_counter()
    try:
        solver = clarabel.DefaultSolver(p, np.zeros(nx), a, b, cones, opts)
        sol = solver.solve()
    except BaseException as exc:  # noqa: B036 - a Rust panic surfaces as a BaseException
        if not solver_failure(exc):  # Ctrl-C, SIGTERM, exit: they end the run
            raise
        return Solution("solver_error", None, "CLARABEL", t1 - t0, time.perf_counter() - t1,
                        failure_text(exc))
    name = str(sol.status).split(".")[-1]
    status = STATUS.get(name, "solver_error")
    ok = status in ("optimal", "optimal_inaccurate") or name in ("MaxIterations",
                                                                 "InsufficientProgress")
    values = None
    if ok:
        values = np.zeros(prog.n)  # the dropped (non-invariant) unknowns are exactly zero
        values[np.array(red.keep, dtype=bool) if red is not None else slice(None)] = sol.x
    msg = "" if name in STATUS else f"Clarabel: {name}"
    return Solution(status, values, "CLARABEL", t1 - t0, time.perf_counter() - t1, msg)
