"""Benchmark: how long the command line takes to start, against Python starting at all.

Each row is a fresh process (``subprocess.run``), timed from spawn to exit, best and
median of ``--repeat`` runs; the baseline row is ``python -c pass`` with the same
interpreter, the least any Python command can cost.  The targets are
``symhop --help`` under 0.3 s and ``symhop simulate --t-end 1 --json`` under 1 s, in
total, and ``symhop orbit --controller symhop --json`` under 0.5 s once the
engine's compile cache is warm.  The last column lists the heavy libraries each command
loads (they decide the time: ``numpy`` ~0.1 s, ``casadi`` ~0.2 s, ``sympy``/``cvxpy``
~0.5 s each on an idle machine), read from ``sys.modules`` at exit.

Timings on a machine shared with other work are noisy: the load average is printed, and
the median CPU time (user + system) of each command next to its wall time.

Run: ``.venv/bin/python bench/bench_startup.py [--repeat N]``
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HEAVY = ("numpy", "scipy", "casadi", "sympy", "cvxpy", "dask", "matplotlib")
# the installed console script, as a user runs it (next to this interpreter)
SYMHOP = str(Path(sys.executable).with_name("symhop"))
ROWS: tuple[tuple[str, list[str], float | None], ...] = (
    ("python -c pass (baseline)", [sys.executable, "-c", "pass"], None),
    ("symhop --help", [SYMHOP, "--help"], 0.3),
    ("symhop simulate --t-end 1 --json", [SYMHOP, "simulate", "--t-end", "1", "--json"], 1.0),
    # the symhop gait's fixed point, multipliers, FD and accuracy checks and
    # Lyapunov certificate, with the compile cache warm (the first, unmeasured run warms it)
    ("symhop orbit --controller symhop --json",
     [SYMHOP, "orbit", "--controller", "symhop", "--json"], 0.5),
)
_PROBE = ("import sys\n"
          "from symhop.cli import main\n"
          "try:\n    main({args!r})\nexcept SystemExit:\n    pass\n"
          "sys.stderr.write('LOADED ' + ' '.join(m for m in {heavy!r} if m in sys.modules))\n")


#: The children run as on a default Python install, which caches bytecode; a sandbox that
#: sets PYTHONDONTWRITEBYTECODE would recompile symhop's ~50 imported modules at every
#: start (about 0.05 s).
CHILD_ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def wall_times(command: list[str], repeat: int) -> tuple[list[float], list[float]]:
    """Seconds from spawn to exit of ``command``, and its CPU seconds (user + system, the
    figure a loaded machine inflates least), ``repeat`` times after one warm-up run."""
    subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=CHILD_ENV)
    times, cpus = [], []
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              env=CHILD_ENV)
        times.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(command)} exited with {done.returncode}")
    return times, cpus


def loaded(command: list[str]) -> str:
    """The heavy libraries a ``symhop`` command has imported when it is done."""
    if command[0] != SYMHOP:
        return "-"
    probe = _PROBE.format(heavy=HEAVY, args=command[1:])
    err = subprocess.run([sys.executable, "-c", probe], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True).stderr
    line = [s for s in err.splitlines() if s.startswith("LOADED")]
    return (line[-1][len("LOADED "):] or "none") if line else "?"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="runs per row (default 7)")
    args = parser.parse_args()
    if args.repeat < 1:
        parser.error("--repeat must be >= 1")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} "
          f"on {os.cpu_count()} cores; best / median of {args.repeat} runs"
          + ("; PYTHONDONTWRITEBYTECODE dropped for the children (a default install caches "
             "bytecode)" if "PYTHONDONTWRITEBYTECODE" in os.environ else ""))
    print(f"{'command':40s} {'best [s]':>9s} {'median [s]':>10s} {'cpu [s]':>8s} "
          f"{'target':>7s}  verdict   heavy libraries loaded")
    for name, argv, target in ROWS:
        times, cpus = wall_times(argv, args.repeat)
        best, median = min(times), statistics.median(times)
        verdict = "-" if target is None else ("ok" if median < target else "SLOWER")
        goal = "-" if target is None else f"{target:.1f}"
        print(f"{name:40s} {best:9.3f} {median:10.3f} {statistics.median(cpus):8.3f} "
              f"{goal:>7s}  {verdict:8s}  {loaded(argv)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
