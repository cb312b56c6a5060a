"""The dense case of ``bench_sos.py``: Lyapunov search on random globally stable cubic systems.

System (n states): ``f = (J - R) grad W - delta x`` with ``J`` skew, ``R`` PSD,
``delta > 0`` and ``W = x'Px/2 + sum_i (q_i' x)^4 / 4`` (``P`` PD): then
``Wdot = -grad W' R grad W - delta x' grad W < 0`` (``W`` is convex with its minimum at 0,
so ``x' grad W >= 0``), so a quartic Lyapunov function exists and the program below is
feasible.  Program: ``V`` with the monomials of degree 2..4,
``V - 0.01 |x|^2`` and ``-Vdot - 0.01 |x|^2`` SOS.

* **baseline**: what a user writes by hand in cvxpy (Gram matrices over all monomials of
  degree 1..2 and 1..3, one equality per monomial written as a cvxpy expression),
  solved by Clarabel in this process;
* **ours**: :class:`certify.sos.SOSProgram` (Newton-polytope bases, one sparse equality
  block, sign symmetries) solved as the library does (``certify.sos.single.solve``: SCS
  with an interior margin first when a PSD block has >= 40 rows,
  :mod:`certify.sos.scs_direct`, else or on a miss Clarabel called directly), then the
  exact rounding and the exact PSD proof: the timing includes the exact certificate.

The field is odd (``W`` is even), so the program is invariant under ``x -> -x``;
:mod:`certify.sos.symmetry` finds that from the program's data and the solver works on
the invariant subspace (``V`` without its cubic terms, each Gram matrix split into its
odd and even monomials).  A dense system without a sign symmetry gets none of this: its
cost is the column "no symmetry" of :func:`attempts`.

:func:`attempts` measures, at one size, every way tried to make the solve faster, each
against the same program: the symmetry, Clarabel settings, and the cone cascade
(DSOS, then SDSOS, then SOS: a DSOS or SDSOS certificate is an SOS certificate, so the
first cone that certifies exactly is reported).

All data exact rationals (small integers over 10), identical for both.  Wall and CPU
times are printed with the load average: the machine may be shared.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from certify.sos.decide.single import solve as single_solve
from certify.sos.exact.rounding import exact_solution
from certify.sos.poly.affine import lie
from certify.sos.poly.basis import monomials
from certify.sos.poly.polynomial import Poly
from certify.sos.solve import clarabel_direct
from certify.sos.solve.program import SOSProgram
from certify.sos.solve.symmetry import reduce

MARGIN = Fraction(1, 100)


def _rat_matrix(rng: np.random.Generator, n: int, m: int) -> list[list[Fraction]]:
    return [[Fraction(int(rng.integers(-5, 6)), 10) for _ in range(m)] for _ in range(n)]


def dense_system(n: int, seed: int = 0) -> tuple[Poly, ...]:
    """The vector field ``(J - R) grad W - delta x`` of the module docstring (exact)."""
    rng = np.random.default_rng(seed)
    xs = Poly.variables(n)
    a = _rat_matrix(rng, n, n)
    p = [[sum((a[k][i] * a[k][j] for k in range(n)), Fraction(0)) + (1 if i == j else 0)
          for j in range(n)] for i in range(n)]  # A'A + I: positive definite
    q = _rat_matrix(rng, n, n)
    w = sum((xs[i] * xs[j] * (p[i][j] / 2) for i in range(n) for j in range(n)), Poly.zero(n))
    for qi in q:
        lin = sum((x.scale(c) for x, c in zip(xs, qi)), Poly.zero(n))
        w = w + (lin ** 4).scale(Fraction(1, 4))
    grad = w.gradient()
    b = _rat_matrix(rng, n, n)
    r = [[sum((b[k][i] * b[k][j] for k in range(n)), Fraction(0)) / 4 for j in range(n)]
         for i in range(n)]  # B'B/4: PSD
    s = _rat_matrix(rng, n, n)
    jm = [[s[i][j] - s[j][i] for j in range(n)] for i in range(n)]  # skew
    delta = Fraction(1, 10)
    return tuple(sum((grad[j].scale(jm[i][j] - r[i][j]) for j in range(n)), Poly.zero(n))
                 - xs[i].scale(delta) for i in range(n))


def norm2(n: int) -> Poly:
    return sum((x * x for x in Poly.variables(n)), Poly.zero(n))


@dataclass(frozen=True)
class Timing:
    """One end-to-end run: wall and CPU [s], solver wall [s], rounding CPU [s], and more."""

    wall: float
    cpu: float
    solve: float
    rounding: float
    status: str
    cone: str  # the cone whose certificate was exact ("-": none)
    exact: bool


def lyapunov_program(f: tuple[Poly, ...], cone: str = "sos") -> SOSProgram:
    """The benchmark's program: a quartic ``V`` with ``V - MARGIN |x|^2`` and
    ``-grad V . f - MARGIN |x|^2`` in the cone ``cone`` (the tests' program too)."""
    n = len(f)
    prog = SOSProgram(n, cone=cone, margin=1e-7)
    v = prog.free_poly_degree(4, 2)
    prog.add_sos(v - norm2(n).scale(MARGIN), "pos")
    prog.add_sos(-lie(v, f) - norm2(n).scale(MARGIN), "dec")
    return prog


def ours(f: tuple[Poly, ...], symmetry: bool = True,
         settings: dict[str, object] | None = None, cones: tuple[str, ...] = ("sos",),
         first_order: bool = True) -> Timing:
    """Build, solve and round exactly, trying ``cones`` in turn until one is exact.

    The default arguments are exactly the library's path (``single.solve``: SCS first on
    a large program, :mod:`certify.sos.scs_direct`, then Clarabel); the others call the
    direct Clarabel path with the given ``symmetry`` and ``settings`` and time the
    rounding separately (``nan`` where it is part of the library call).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    solve = rounding = 0.0
    status = ""
    for cone in cones:
        prog = lyapunov_program(f, cone)
        if cone == "sos" and (settings or not symmetry or not first_order):
            sol = clarabel_direct.solve(prog, settings, symmetry=symmetry)
            c1 = time.process_time()
            ex = exact_solution(prog, sol.values) if sol.values is not None else None
            rounding += time.process_time() - c1
        else:
            sol, ex = single_solve(prog, "CLARABEL", slow=False)  # type: ignore[assignment]
            rounding = float("nan")
        solve += sol.solve_time
        status += ("/" if status else "") + f"{sol.solver} {sol.status}"
        if ex is not None and ex.ok:
            return Timing(time.perf_counter() - t0, time.process_time() - c0, solve, rounding,
                          status, cone, True)
    return Timing(time.perf_counter() - t0, time.process_time() - c0, solve, rounding,
                  status, "-", False)


def sizes_of(f: tuple[Poly, ...]) -> tuple[int, int]:
    """Gram variables of the full program, and those the solver keeps after the symmetry."""
    prog = lyapunov_program(f)
    red = reduce(prog)
    gram = sum(1 for b in prog.blocks for i in range(b.size) for j in range(i, b.size)
               if red.keep[b.index(i, j)])
    return prog.n_gram_variables, gram


def baseline(f: tuple[Poly, ...]) -> Timing:
    """A hand-written cvxpy Gram formulation with Clarabel (no exact rounding)."""
    import cvxpy as cp

    n = len(f)
    t0, c0 = time.perf_counter(), time.process_time()
    vmons = monomials(n, 4, 2)
    c = cp.Variable(len(vmons))
    z1, z2 = monomials(n, 2, 1), monomials(n, 3, 1)
    q1 = cp.Variable((len(z1), len(z1)), symmetric=True)
    q2 = cp.Variable((len(z2), len(z2)), symmetric=True)

    def add(a: tuple[int, ...], b: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(i + j for i, j in zip(a, b))

    # coefficient of each monomial in V, in Vdot (linear in c), and in the Gram products
    vdot: dict[tuple[int, ...], dict[int, float]] = {}
    for k, m in enumerate(vmons):
        for i in range(n):
            if m[i]:
                dm = tuple(e - (1 if j == i else 0) for j, e in enumerate(m))
                for fm, fc in f[i].terms.items():
                    key = add(dm, fm)
                    vdot.setdefault(key, {})[k] = vdot.get(key, {}).get(k, 0.0) + m[i] * float(fc)
    norm = {tuple(2 if j == i else 0 for j in range(n)): 0.01 for i in range(n)}
    cons = [q1 >> 0, q2 >> 0]
    for gram, basis, lhs in ((q1, z1, "pos"), (q2, z2, "dec")):
        pairs: dict[tuple[int, ...], list[tuple[int, int]]] = {}
        for i, a in enumerate(basis):
            for j, b in enumerate(basis):
                pairs.setdefault(add(a, b), []).append((i, j))
        keys = set(pairs) | (set(vmons) if lhs == "pos" else set(vdot))
        for m in keys:
            gsum = sum(gram[i, j] for i, j in pairs.get(m, [])) if m in pairs else 0
            if lhs == "pos":
                expr = (c[vmons.index(m)] if m in vmons else 0) - norm.get(m, 0.0)
            else:
                lin = vdot.get(m, {})
                expr = -sum(coef * c[k] for k, coef in lin.items()) - norm.get(m, 0.0) \
                    if lin else -norm.get(m, 0.0)
            cons.append(gsum == expr)
    prob = cp.Problem(cp.Minimize(0), cons)
    prob.solve(solver="CLARABEL")
    return Timing(time.perf_counter() - t0, time.process_time() - c0,
                  prob.solver_stats.solve_time or 0.0, 0.0, str(prob.status), "sos", False)


def _s(seconds: float) -> str:
    """Seconds, or '-' where the library call does not time it apart (nan)."""
    return "-" if seconds != seconds else f"{seconds:.2f}s"


def _load() -> str:
    return f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


def run(sizes: tuple[int, ...] = (2, 4, 6)) -> None:
    """The dense table: baseline against the library's path, end to end."""
    print(f"{'n':>3} {'gram vars':>9} {'solved':>7} {'baseline':>9} {'(solve)':>8} {'CPU':>7} "
          f"{'ours':>7} {'(solve)':>8} {'(round)':>8} {'CPU':>7} {'speed-up':>8} {'CPU':>6}"
          "  status baseline / ours, certified cone, load")
    for n in sizes:
        f = dense_system(n)
        full, kept = sizes_of(f)
        b = baseline(f)
        o = ours(f)
        print(f"{n:3d} {full:9d} {kept:7d} {b.wall:8.2f}s {b.solve:7.2f}s {b.cpu:6.2f}s "
              f"{o.wall:6.2f}s {o.solve:7.2f}s {_s(o.rounding):>8} {o.cpu:6.2f}s "
              f"{b.wall / o.wall:7.1f}x {b.cpu / o.cpu:5.1f}x  {b.status} / {o.status}, "
              f"{'exact ' + o.cone if o.exact else 'NOT exact'}, {_load()}", flush=True)


#: Clarabel settings tried on top of the symmetry (the ones that could matter here)
SETTINGS: dict[str, dict[str, object]] = {
    "faer, 1 thread": {"direct_solve_method": "faer", "max_threads": 1},
    "tolerances 1e-6": {"tol_feas": 1e-6, "tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6,
                        "tol_ktratio": 1e-4},
    "no equilibration": {"equilibrate_enable": False},
    "no presolve": {"presolve_enable": False},
    "max_step_fraction .995": {"max_step_fraction": 0.995},
}


def attempts(n: int = 6) -> None:
    """Every speed attempt at size ``n``, each end to end with the exact rounding."""
    f = dense_system(n)
    b = baseline(f)
    rows = [("baseline (cvxpy Gram + Clarabel)", b),
            ("ours, Clarabel, no symmetry", ours(f, symmetry=False)),
            ("ours, Clarabel + symmetry", ours(f, first_order=False)),
            ("ours, SCS first + symmetry (library)", ours(f))]
    rows += [(f"Clarabel + symmetry + {name}", ours(f, settings=st))
             for name, st in SETTINGS.items()]
    rows.append(("cascade dsos -> sdsos -> sos (library)", ours(f, cones=("dsos", "sdsos", "sos"))))
    print(f"attempts at n = {n} ({_load()} at the start)")
    print(f"{'attempt':>44} {'wall':>7} {'CPU':>7} {'solve':>7} {'round':>6} {'vs base':>7}"
          "  status, certified cone")
    for name, t in rows:
        print(f"{name:>44} {t.wall:6.2f}s {t.cpu:6.2f}s {t.solve:6.2f}s {_s(t.rounding):>6} "
              f"{b.cpu / t.cpu:6.1f}x  {t.status}, "
              f"{('exact ' + t.cone) if t.exact else ('-' if t is b else 'NOT exact')}",
              flush=True)
    print(f"(speed-up in CPU time; {_load()} at the end)")


if __name__ == "__main__":
    run()
