"""Benchmark: build + solve time of certify.sos vs SumOfSquares.py (picos), same programs.

Programs (identical polynomials for both tools):

* ``sos(n, 2d)``: is ``p = sum_k q_k^2`` SOS, for ``n + 1`` random integer polynomials
  ``q_k`` of degree ``d`` in ``n`` variables (a dense Gram matrix of size C(n+d, d));
* ``lyap(deg)``: SOSTOOLS sosdemo2 (x3^2 + 1 times its rational field), search ``V`` of
  degree ``deg`` with ``V - |x|^2/100`` and ``-Vdot`` SOS.

Both are timed end to end from the polynomial data to a solver answer (ours: basis,
coefficient matching, cvxpy canonicalisation, solve; theirs: sympy expressions, picos
problem, solve).  picos has no Clarabel interface here, so both run CVXOPT (the same
solver); ours with its default Clarabel is reported too.  Sizes are the number of Gram
matrix variables (upper triangles) of our program.

``--part full``: the hopper's full certification (every mode, every claim, exact rounding,
witnesses, re-verification bound to the model) in this process with the distribution of
the per-claim times, then ``symhop certify --controller paper`` cold in a fresh process
(wall and CPU of all its processes; the load average is printed, the machine may be shared).
``--part cache`` (also in ``full``): the same command with one fresh claim cache, cold,
warm, with one parameter edited (``k``: only the stance modes' claims read it), and warm
again.  ``--part dask``: the claims on local processes against ``--scheduler local`` (a
Dask LocalCluster of ``--jobs`` processes).

``--part dense``: :mod:`sos_dense`, random globally stable cubic systems in n = 2, 4, 6
against a hand-written cvxpy Gram formulation with Clarabel, then (``--part attempts``, also
in ``all``) every speed attempt measured at n = 6 (``--n``).

Run: ``.venv/bin/python bench/bench_sos.py [--quick]
[--part compare|full|cache|dask|dense|attempts|all]``
"""

from __future__ import annotations

import argparse
import os
import time
from fractions import Fraction

# as `symhop certify` does: OpenBLAS without its pool, so that the full run's workers
# are forked from a single-threaded process (certify/sos/workers.py)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import sympy  # noqa: E402

from certify.sos.poly.affine import Affine, lie  # noqa: E402
from certify.sos.poly.basis import monomials  # noqa: E402
from certify.sos.poly.polynomial import Poly  # noqa: E402
from certify.sos.solve.program import SOSProgram  # noqa: E402
from certify.sos.solve.solvers import solve as solve_program  # noqa: E402


def random_sos(n: int, d: int, seed: int = 0) -> Poly:
    rng = np.random.default_rng(seed)
    basis = monomials(n, d)
    total = Poly.zero(n)
    for _ in range(n + 1):
        q = Poly(n, {m: Fraction(int(c)) for m, c in zip(basis, rng.integers(-3, 4, len(basis)))})
        total = total + q * q
    return total


def to_sympy(p: Poly, xs: list[sympy.Symbol]) -> sympy.Expr:
    return sympy.Add(*[sympy.Rational(c.numerator, c.denominator)
                       * sympy.Mul(*[x**e for x, e in zip(xs, m)]) for m, c in p.terms.items()])


def demo2_field() -> tuple[Poly, ...]:
    x1, x2, x3 = Poly.variables(3)
    d = x3 * x3 + 1
    return ((-x1 ** 3 - x1 * x3 * x3) * d, (-x2 - x1 * x1 * x2) * d,
            (-x3 + 3 * x1 * x1 * x3) * d - 3 * x3)


# -- ours ------------------------------------------------------------------------------------
def ours_sos(p: Poly, solver: str) -> tuple[float, str, int]:
    t0 = time.perf_counter()
    prog = SOSProgram(p.nvars, margin=0.0)
    prog.add_sos(Affine.from_poly(p), "p")
    sol = solve_program(prog, solver, fallback=False)
    return time.perf_counter() - t0, sol.status, prog.n_gram_variables


def ours_lyap(deg: int, solver: str) -> tuple[float, str, int]:
    t0 = time.perf_counter()
    prog = SOSProgram(3, margin=0.0)
    v = prog.free_poly_degree(deg, 2)
    norm = sum((x * x for x in Poly.variables(3)), Poly.zero(3))
    prog.add_sos(v - norm.scale(Fraction(1, 100)), "pos")
    prog.add_sos(-lie(v, demo2_field()), "dec")
    sol = solve_program(prog, solver, fallback=False)
    return time.perf_counter() - t0, sol.status, prog.n_gram_variables


# -- SumOfSquares.py ---------------------------------------------------------------------
def theirs_sos(p: Poly) -> tuple[float, str]:
    from SumOfSquares import SOSProblem

    t0 = time.perf_counter()
    xs = list(sympy.symbols(f"x0:{p.nvars}"))
    prob = SOSProblem()
    prob.add_sos_constraint(to_sympy(p, xs), xs)
    sol = prob.solve(solver="cvxopt")
    return time.perf_counter() - t0, str(sol.problemStatus)


def theirs_lyap(deg: int) -> tuple[float, str]:
    from SumOfSquares import SOSProblem, poly_variable

    t0 = time.perf_counter()
    xs = list(sympy.symbols("x0:3"))
    f = [to_sympy(c, xs) for c in demo2_field()]
    prob = SOSProblem()
    v = poly_variable("V", xs, deg)
    vdot = sum(sympy.diff(v, x) * fi for x, fi in zip(xs, f))
    prob.add_sos_constraint(v - sum(x**2 for x in xs) / 100, xs)
    prob.add_sos_constraint(-sympy.expand(vdot), xs)
    sol = prob.solve(solver="cvxopt")
    return time.perf_counter() - t0, str(sol.problemStatus)


def hopper_run(jobs: int) -> None:
    """The hopper's full certification in this process, and the claim-time distribution."""
    import os

    from certify.sos.files.verify import verify_data
    from certify.sos.models.claims import certify_claims as certify_hopper
    from symhop.hopper import HopperParams, build_hopper, make_controller

    t0, c0 = time.perf_counter(), time.process_time()
    hopper = build_hopper(HopperParams(), make_controller("paper", "sign"))
    res = certify_hopper(hopper, jobs=jobs)
    t1 = time.perf_counter()
    ver = verify_data(res.run.certificate())
    t2 = time.perf_counter()
    print(f"hopper, paper law, every mode and claim (cone sos, {jobs} worker(s)): "
          f"{t1 - t0:.1f} s certify (incl. {res.convert_time:.1f} s exact extraction, model "
          f"build; {time.process_time() - c0:.1f} s CPU in the parent), {t2 - t1:.1f} s exact "
          f"re-verification bound to the model; {res.run.counts()}; verified={ver.ok}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    kinds: dict[tuple[str, str], list[float]] = {}
    for r in res.run.results:
        kinds.setdefault((r.condition.kind, r.status), []).append(r.time)
    total = sum(sum(v) for v in kinds.values())
    print(f"{'claim kind, verdict':>24} {'n':>4} {'sum s':>7} {'share':>6} {'median':>7} "
          f"{'p90':>7} {'max':>7}")
    for (kind, status), times in sorted(kinds.items(), key=lambda kv: -sum(kv[1])):
        a = np.array(times)
        print(f"{kind + ', ' + status:>24} {a.size:4d} {a.sum():7.2f} "
              f"{100 * a.sum() / total:5.0f}% {np.median(a):7.3f} {np.percentile(a, 90):7.3f} "
              f"{a.max():7.3f}")


def cli_run(*argv: str) -> tuple[float, float, str]:
    """``symhop ARGV`` in a fresh process: wall time, CPU time of all its processes, stdout."""
    import resource
    import subprocess
    import sys
    from pathlib import Path

    exe = Path(sys.executable).with_name("symhop")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([str(exe), *argv], capture_output=True, text=True, check=True).stdout
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, out


def _load() -> str:
    return f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"


def cold_cli(jobs: int) -> None:
    """``symhop certify --controller paper`` in a fresh process, no cache: wall and CPU."""
    wall, cpu, out = cli_run("certify", "--controller", "paper", "--jobs", str(jobs),
                             "--no-cache")
    print(f"cold `symhop certify --controller paper --jobs {jobs} --no-cache`: {wall:.1f} s "
          f"wall, {cpu:.1f} s CPU (all processes); {_load()}; {out.splitlines()[0]}")


def cache_rows(jobs: int) -> None:
    """Cold, warm, one parameter edited, warm again: ``symhop certify --controller paper``
    with one fresh cache folder (certify/sos/cache.py), each in a fresh process."""
    import json
    import tempfile

    print(f"`symhop certify --controller paper --jobs {jobs} --cache-dir TMP` in a fresh "
          f"process each ({_load()}):")
    print(f"{'run':>32} {'wall s':>7} {'CPU s':>6} {'reused':>7} {'decided':>8}  verdicts")
    with tempfile.TemporaryDirectory() as tmp:
        base = ("certify", "--controller", "paper", "--jobs", str(jobs), "--cache-dir", tmp,
                "--json")
        for label, extra in (("cold (empty cache)", ()), ("warm cache", ()),
                             ("edited: --param k=1210", ("--param", "k=1210")),
                             ("k back to 1100 (warm)", ())):
            wall, cpu, out = cli_run(*base, *extra)
            summary = json.loads(out)
            cache = summary["cache"]
            print(f"{label:>32} {wall:7.1f} {cpu:6.1f} {cache['reused']:7d} "
                  f"{cache['decided']:8d}  {summary['counts']}", flush=True)


def dask_rows(jobs: int) -> None:
    """The claims on local processes against a Dask LocalCluster of as many processes
    (``--scheduler local``), no cache, each in a fresh process."""
    print(f"`symhop certify --controller paper --jobs {jobs} --no-cache` ({_load()}):")
    for label, extra in (("local processes", ()), ("--scheduler local (Dask)", ("--scheduler",
                                                                             "local"))):
        wall, cpu, out = cli_run("certify", "--controller", "paper", "--jobs", str(jobs),
                                 "--no-cache", *extra)
        print(f"{label:>32} {wall:7.1f} s wall {cpu:6.1f} s CPU  {out.splitlines()[0]}",
              flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--quick", action="store_true", help="small programs only")
    parser.add_argument("--part", choices=("compare", "full", "cache", "dask", "dense",
                                           "attempts", "all"),
                        default="all", help="SumOfSquares comparison, hopper full run, its "
                        "claim cache, its claims on Dask, dense Lyapunov case, speed attempts "
                        "on the dense case")
    parser.add_argument("--n", type=int, default=6, help="size of the dense attempts")
    parser.add_argument("--jobs", type=int, default=2, help="workers of the full run")
    args = parser.parse_args()
    if args.part in ("compare", "all"):
        compare(args.quick)
    if args.part in ("full", "all"):
        hopper_run(args.jobs)
        for jobs in dict.fromkeys((1, args.jobs)):
            cold_cli(jobs)
    if args.part in ("full", "cache", "all"):
        cache_rows(args.jobs)
    if args.part in ("dask", "all"):
        dask_rows(args.jobs)
    if args.part in ("dense", "all"):
        from sos_dense import run

        run((2, 4) if args.quick else (2, 4, 6))
    if args.part in ("attempts", "all"):
        from sos_dense import attempts

        attempts(4 if args.quick else args.n)


def compare(quick: bool) -> None:
    cases = [("sos", (3, 2)), ("sos", (4, 2)), ("lyap", 2), ("sos", (3, 3)), ("lyap", 4),
             ("sos", (4, 3)), ("sos", (6, 2)), ("sos", (5, 3))]
    if quick:
        cases = cases[:3]
    print(f"{'program':>12} {'gram vars':>9} {'ours clarabel':>14} {'ours cvxopt':>12} "
          f"{'SumOfSquares cvxopt':>20} {'speed-up same solver':>21} {'speed-up default':>17}"
          "  status ours clarabel/cvxopt, theirs")
    for kind, arg in cases:
        if kind == "sos":
            p = random_sos(*arg)  # type: ignore[misc]
            label = f"sos({arg[0]},{2 * arg[1]})"  # type: ignore[index]
            t_cl, st_cl, size = ours_sos(p, "CLARABEL")
            t_cv, st_cv, _ = ours_sos(p, "CVXOPT")
            t_th, st_th = theirs_sos(p)
        else:
            label = f"lyap({arg})"
            t_cl, st_cl, size = ours_lyap(arg, "CLARABEL")  # type: ignore[arg-type]
            t_cv, st_cv, _ = ours_lyap(arg, "CVXOPT")  # type: ignore[arg-type]
            t_th, st_th = theirs_lyap(arg)  # type: ignore[arg-type]
        print(f"{label:>12} {size:9d} {t_cl:13.3f}s {t_cv:11.3f}s {t_th:19.3f}s "
              f"{t_th / t_cv:20.1f}x {t_th / t_cl:16.1f}x  {st_cl}/{st_cv}, {st_th}", flush=True)


if __name__ == "__main__":
    main()
