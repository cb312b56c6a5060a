"""Rounding on the solver's face against more solver accuracy (completeness).

The program: a piecewise polynomial Lyapunov function ``V`` (degrees 2..d per mode) of
the switched linear system with ``A1`` on the sector ``|x1| >= |x2|`` and ``A2`` on
``|x2| >= |x1|`` (positivity, decrease and the two jumps across ``x1^2 = x2^2``, the
program that ``certify`` builds for ``tests/test_sos_known.py``'s sector case).  On the
same solver point, in this process:

* ``ordinary``: Peyrl-Parrilo rounding (:func:`certify.sos.rounding.exact_solution`);
* ``face``: the rounding on the solver's face (:func:`certify.sos.face_rounding.face_solution`);
* ``tight`` (sos only): a Clarabel re-solve at tolerances 1e-13, then the ordinary
  rounding;
* ``sdpa-gmp`` (sos only, if the optional package ``sdpa-multiprecision`` is importable
  as ``sdpap``): SDPA-GMP at ``epsilonStar = 1e-15`` with 200-bit floats, then the
  ordinary rounding.

Each cell: ``ok`` (every block proven in its cone exactly) or ``fail``, and the time [s]
of the solve or the rounding.  Usage: ``python bench/bench_sos_face.py [--degrees 4 6 8]``.
"""

from __future__ import annotations

import argparse
import time
from fractions import Fraction

import numpy as np

from certify.sos.claims.conditions import Condition
from certify.sos.decide.single import Builder, lookup
from certify.sos.exact.face_rounding import face_solution
from certify.sos.exact.rounding import exact_solution
from certify.sos.hybrid.system import PolyGuard, PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly
from certify.sos.solve.program import SOSProgram
from certify.sos.solve.solvers import solve as solve_program

A1 = [[-0.1, 1], [-10, -0.1]]
A2 = [[-0.1, 10], [-1, -0.1]]
TIGHT = {"tol_gap_abs": 1e-13, "tol_gap_rel": 1e-13, "tol_feas": 1e-13, "tol_ktratio": 1e-10,
         "max_iter": 500}


def sector_system() -> PolySystem:
    x1, x2 = Poly.variables(2)

    def lin(a: list[list[float]]) -> tuple[Poly, ...]:
        return tuple(x1.scale(Fraction(str(r[0]))) + x2.scale(Fraction(str(r[1]))) for r in a)

    s = x1 * x1 - x2 * x2
    return PolySystem("sector", ("x1", "x2"),
                      (PolyMode("A1", lin(A1), (s,)), PolyMode("A2", lin(A2), (-s,))),
                      (PolyGuard("A1->A2", "A1", "A2", s), PolyGuard("A2->A1", "A2", "A1", -s)))


def sector_program(degree: int, cone: str) -> SOSProgram:
    """The joint program of :func:`certify.sos.run.decide_conditions` for the sector case."""
    system = sector_system()
    eps = Fraction(1, 1000)
    conds = []
    for m in ("A1", "A2"):
        conds += [Condition("positivity", "V", m, eps=eps), Condition("decrease", "V", m, eps=eps)]
    conds += [Condition("jump", "V", "A1", guard="A1->A2"),
              Condition("jump", "V", "A2", guard="A2->A1")]
    prog = SOSProgram(system.nx, cone, margin=0.0)  # the attempt that reaches the face
    extra = {("V", m.name): prog.free_poly_degree(degree, 2) for m in system.modes}
    for i, c in enumerate(conds):
        Builder(prog, c, system, lookup({}, extra), f"{i}:{c.id}")
    return prog


def _timed(f, *args):  # type: ignore[no-untyped-def]
    t = time.perf_counter()
    out = f(*args)
    return out, time.perf_counter() - t


def _sdpa(prog: SOSProgram) -> np.ndarray | None:
    """SDPA-GMP's point of ``prog`` (free variables, then each Gram block in full)."""
    try:
        import scipy.sparse as sp
        import sdpap
    except ImportError:
        return None
    in_block = {v for b in prog.blocks for v in range(b.offset, b.offset + b.nvar)}
    free = [v for v in range(prog.n) if v not in in_block]
    cols: dict[int, list[tuple[int, float]]] = {v: [(k, 1.0)] for k, v in enumerate(free)}
    pos = len(free)
    for b in prog.blocks:
        for i in range(b.size):
            for j in range(i, b.size):
                cols[b.index(i, j)] = ([(pos + i * b.size + j, 1.0)] if i == j else
                                       [(pos + i * b.size + j, 0.5), (pos + j * b.size + i, 0.5)])
        pos += b.size * b.size
    a, rhs = prog.rows()
    a = a.tocoo()
    r, c, v = [], [], []
    for ri, ci, vi in zip(a.row, a.col, a.data):
        for cc, f in cols[int(ci)]:
            r.append(ri)
            c.append(cc)
            v.append(vi * f)
    big = sp.csc_matrix((v, (r, c)), shape=(a.shape[0], pos))
    k = sdpap.SymCone(f=len(free), s=tuple(b.size for b in prog.blocks))
    x, *_ = sdpap.solve(big, sp.csc_matrix(rhs.reshape(-1, 1)), sp.csc_matrix((pos, 1)), k,
                        sdpap.SymCone(f=a.shape[0]),
                        {"print": "no", "epsilonStar": 1e-15, "epsilonDash": 1e-15,
                         "mpfPrecision": 200, "numThreads": 1})
    x = np.asarray(x.todense() if sp.issparse(x) else x).ravel()
    return np.array([float(np.mean([x[cc] for cc, _ in cols[var]])) for var in range(prog.n)])


def row(degree: int, cone: str) -> str:
    from certify.sos.solve import clarabel_direct

    prog = sector_program(degree, cone)
    sol, t_solve = _timed(solve_program, prog, "CLARABEL", False)
    cells = [f"solve {t_solve:5.2f}"]
    ordinary, t = _timed(exact_solution, prog, sol.values)
    cells.append(f"ordinary {'ok' if ordinary.ok else 'fail'} {t:5.2f}")
    face, t = _timed(face_solution, prog, sol.values)
    cells.append(f"face {'ok' if face.ok else 'fail'} {t:5.2f}")
    if cone == "sos":
        tight, t = _timed(clarabel_direct.solve, prog, TIGHT)
        ex = exact_solution(prog, tight.values)
        cells.append(f"tight {'ok' if ex.ok else 'fail'} {t:5.2f}")
        w, t = _timed(_sdpa, prog)
        if w is not None:
            cells.append(f"sdpa-gmp {'ok' if exact_solution(prog, w).ok else 'fail'} {t:5.2f}")
    return f"degree {degree} {cone:5s} ({prog.n_gram_variables} Gram vars): " + " | ".join(cells)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--degrees", type=int, nargs="+", default=[4, 6, 8])
    args = parser.parse_args()
    from certify.sos.decide.run import single_threaded_blas

    with single_threaded_blas():
        for d in args.degrees:
            for cone in ("sos", "sdsos", "dsos"):
                print(row(d, cone), flush=True)


if __name__ == "__main__":
    main()
