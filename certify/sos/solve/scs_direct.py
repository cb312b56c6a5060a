"""A first-order solve (SCS) of large SOS programs, with an interior margin, tried first.

Clarabel's interior-point iterations factor a dense matrix of the size of each PSD
cone's triangle squared; on the dense n = 6 case (a 62 x 62 block after the symmetry)
that is ~5 s CPU.  SCS (O'Donoghue et al. 2016) projects onto the cones instead (an
eigendecomposition of each block per iteration) and solves the same program in ~1.4 s
to 1e-6.  Its points are less accurate, so the Gram blocks are asked to satisfy
``Q - MARGIN I`` in the PSD cone with ``MARGIN = 1e-4``, which keeps a rounded and
projected point inside the cone (the margin only shrinks the feasible set).  The exact
rounding (fine denominators only: the point is not a small-denominator one) decides;
if SCS does not solve, or its point does not round, the caller goes on with Clarabel as
before, so the only cost of a miss is this solve (bounded by ``MAX_ITERS``).

Only programs whose largest PSD cone has at least ``MIN_SIZE`` rows go here: below that
Clarabel takes well under a second (n = 4: 0.1-0.2 s, SCS about the same), and the
hopper's programs (blocks of at most 28) never do.  Measured by ``bench/bench_sos.py
--part attempts``.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .clarabel_direct import conic_rows
from .solution import Solution, failure_text

if TYPE_CHECKING:
    from .program import SOSProgram

MARGIN = 1e-4
MIN_SIZE = 40
MAX_ITERS = 5000
EPS = 1e-6
#: the roundings tried on an SCS point (rounding.DENOMINATORS without the coarse ones)
DENOMINATORS: tuple[int, ...] = (2**20, 2**36)


def applies(prog: "SOSProgram") -> bool:
    """SOS blocks only, and one large enough that the first-order solve pays."""
    from .symmetry import reduce

    if not prog.blocks or any(b.cone != "sos" for b in prog.blocks):
        return False
    red = reduce(prog)
    sizes = ([len(c) for v in red.classes.values() for c in v] if not red.trivial
             else [b.size for b in prog.blocks])
    return max(sizes) >= MIN_SIZE


def _lower_order(k: int) -> list[int]:
    """Positions, in our column-major upper triangle, of SCS's column-major lower one."""
    upper = {(i, j): n for n, (j, i) in enumerate((j, i) for j in range(k)
                                                  for i in range(j + 1))}
    return [upper[(j, i)] for j in range(k) for i in range(j, k)]


def solve(prog: "SOSProgram") -> Solution:
    """SCS on the symmetry-reduced program with :data:`MARGIN`; a point of the full one."""
    import scs

    from .symmetry import reduce

    t0 = time.perf_counter()
    found = reduce(prog)
    red = None if found.trivial else found
    a, b, spec = conic_rows(prog, red, margin=MARGIN)
    order: list[int] = []
    psd: list[int] = []
    cone: dict[str, object] = {"z": 0, "l": 0, "s": psd}
    start = 0
    for kind, size in spec:  # SCS reads zero, nonnegative, then PSD cones, as we write them
        rows = size * (size + 1) // 2 if kind == "psd" else size
        if kind == "psd":
            order.extend(start + p for p in _lower_order(size))
            psd.append(size)
        else:
            order.extend(range(start, start + rows))
            cone["z" if kind == "zero" else "l"] = rows
        start += rows
    a, b = sp.csc_matrix(a.tocsr()[order]), b[order]
    t1 = time.perf_counter()
    try:
        solver = scs.SCS({"A": a, "b": b, "c": np.zeros(a.shape[1])}, cone, eps_abs=EPS,
                         eps_rel=EPS, max_iters=MAX_ITERS, verbose=False)
        out = solver.solve()
    except Exception as exc:  # a solver failure is a miss; Ctrl-C or SIGTERM end the run
        return Solution("solver_error", None, "SCS", t1 - t0, time.perf_counter() - t1,
                        failure_text(exc))
    status = str(out["info"]["status"])
    values = None
    if status == "solved":
        values = np.zeros(prog.n)
        values[np.array(red.keep, dtype=bool) if red is not None else slice(None)] = out["x"]
    word = {"solved": "optimal", "infeasible": "infeasible"}.get(status, "solver_error")
    return Solution(word, values, "SCS", t1 - t0, time.perf_counter() - t1,
                    "" if word != "solver_error" else f"SCS: {status}")
