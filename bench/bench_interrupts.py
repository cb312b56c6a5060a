"""Benchmark: Ctrl-C at random moments, and how fast a long engine run obeys it.

1. ``--n`` SIGINTs (default 50) at random moments of ``symhop codegen --out DIR`` over an
   earlier export, and of ``symhop simulate --controller symhop --t-end 10000 --out
   o.npz`` over an earlier file (``tests/signal_tries.py`` draws the moments and checks
   the outputs): how many end with exit 130, one line on stderr and the earlier output
   byte-identical.
2. The delay from a SIGINT sent 2 s into ``symhop simulate --controller symhop --t-end
   1e5`` (a ~20 s C run) to the process's exit: the engine polls Ctrl-C every
   ``SH_POLL_STEPS`` steps; before, the run went on to its end.
3. What that poll costs a command-line run: ``symhop simulate --controller symhop
   --t-end 1e4 --json`` (~450 000 steps, ~1 700 calls of the hook) run by
   :func:`symhop.cli.main` in this process, with the poll hook (what the command line
   sets), without it (the hook left null, as in a library call) and with it feeding a
   progress bar (stderr a terminal), interleaved ``--poll-repeats`` times: CPU and wall
   time of each, the overhead of the hook (median and quartiles of the paired runs),
   and the CPU of one call of the hook, times the number of calls.

The load average is printed: the machine may be shared.

Run: ``.venv/bin/python bench/bench_interrupts.py [--n 50] [--poll-only] [--poll-repeats 7]``
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from signal_tries import SYMHOP, foreground, tries  # noqa: E402

CASES = (
    ("codegen --out cg", ["codegen", "--out", "cg"], "cg"),
    ("simulate --controller symhop --t-end 10000 --out o.npz",
     ["simulate", "--controller", "symhop", "--t-end", "10000", "--out", "o.npz"], "o.npz"),
)


def reaction(seconds_in: float = 2.0) -> tuple[float, int, str]:
    """Seconds from a SIGINT to the exit of a long engine run, its exit code and stderr."""
    proc = subprocess.Popen([SYMHOP, "simulate", "--controller", "symhop", "--t-end", "1e5"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=foreground)
    time.sleep(seconds_in)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate()
    return time.monotonic() - sent, proc.returncode, err


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal (the progress bar draws into it)."""

    def isatty(self) -> bool:
        return True


def _cli_run(argv: list[str], hook: bool, terminal: bool) -> tuple[float, float]:
    """CPU and wall seconds of ``symhop argv`` in this process (stdout discarded)."""
    from symhop.cli import main as symhop
    from symhop.engine import run

    address = run._POLL_ADDRESS
    err = _Terminal() if terminal else io.StringIO()
    try:
        if not hook:
            run._POLL_ADDRESS = None  # the engine then finds sh_poll_hook null
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            cpu, wall = time.process_time(), time.perf_counter()
            code = symhop(argv)
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    finally:
        run._POLL_ADDRESS = address
    if code != 0:
        raise RuntimeError(f"symhop {' '.join(argv)} exited {code}")
    return cpu, wall


def poll_overhead(t_end: float, repeats: int) -> None:
    """Part 3 of the module docstring: prints the table and the overhead."""
    import statistics

    from symhop.models.registry import load_model
    from symhop.simulate import simulate

    argv = ["simulate", "--controller", "symhop", "--t-end", f"{t_end:g}", "--json"]
    spec = load_model("hopper", {"controller": "symhop"})
    stats = simulate(spec.system, spec.initial_state({}), t_end,
                     observers=spec.observers()).stats  # the same run, as a library
    if stats is None:
        raise RuntimeError("the engine reported no step count")
    steps, calls = stats.steps, stats.steps // 256 + 1
    variants = {"poll hook": (True, False), "no hook": (False, False),
                "poll hook + bar": (True, True)}
    _cli_run(argv, True, False)  # warm: engine library loaded, caches filled
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in variants}
    for i in range(repeats):
        order = list(variants) if i % 2 == 0 else list(reversed(variants))
        for name in order:
            times[name].append(_cli_run(argv, *variants[name]))
    print(f"symhop simulate --controller symhop --t-end {t_end:g} --json in this process, "
          f"{steps:,} steps ({calls:,} calls of the poll hook), {repeats} runs each, "
          "interleaved:")
    med = {}
    for name, runs in times.items():
        cpu = [c for c, _ in runs]
        wall = [w for _, w in runs]
        med[name] = statistics.median(cpu)
        print(f"  {name:16s} CPU median {med[name]:.3f} s (min {min(cpu):.3f}, max "
              f"{max(cpu):.3f}); wall median {statistics.median(wall):.3f} s "
              f"(min {min(wall):.3f}, max {max(wall):.3f})")
    base = [c for c, _ in times["no hook"]]
    for name in ("poll hook", "poll hook + bar"):
        # paired: each repeat ran every variant back to back, so a slow spell of the
        # machine shifts both runs of a pair
        rel = sorted(c / b - 1 for (c, _), b in zip(times[name], base))
        mid = statistics.median(rel)
        q1, _, q3 = statistics.quantiles(rel, n=4)
        per_call = mid * med["no hook"] / calls * 1e6
        verdict = (f"not resolved: |overhead| < {100 * max(abs(q1), abs(q3)):.2f} %"
                   if q1 <= 0 <= q3 else "resolved")
        print(f"  overhead of the {name}: median of the paired runs {100 * mid:+.2f} % of "
              f"CPU ({per_call:+.1f} us a call), quartiles {100 * q1:+.2f} % and "
              f"{100 * q3:+.2f} % ({verdict})")
    _hook_call(calls, med["no hook"])


def _hook_call(calls: int, run_cpu: float, n: int = 200_000) -> None:
    """CPU of one call of the poll hook through its ctypes trampoline, called from Python
    (the engine calls it from C, which re-takes the GIL first: a little more)."""
    from symhop import interrupt
    from symhop.engine import run

    with interrupt.handling():  # as in a command: poll() reads the record
        start = time.process_time()
        for _ in range(n):
            run._POLL(1.0)
        each = (time.process_time() - start) / n
    print(f"  one call of the hook through its ctypes trampoline (from Python, {n:,} calls): "
          f"{each * 1e6:.2f} us CPU; x {calls:,} calls = {each * calls * 1e3:.2f} ms, "
          f"{100 * each * calls / run_cpu:.3f} % of the run")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50)
    ap.add_argument("--poll-only", action="store_true",
                    help="only part 3: the cost of the engine's poll hook")
    ap.add_argument("--poll-repeats", type=int, default=7)
    ap.add_argument("--poll-t-end", type=float, default=1e4)
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    if args.poll_only:
        poll_overhead(args.poll_t_end, args.poll_repeats)
        print(f"load average at end: {os.getloadavg()[0]:.2f}")
        return 0
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        for title, argv, out in CASES:
            subprocess.run([SYMHOP, *argv], cwd=cwd, capture_output=True, check=True)
            window, done, late = tries(argv, cwd / out, cwd, args.n, seed=1)
            ok = sum(t.ok for t in done)
            bad += len(done) - ok
            print(f"symhop {title}: {ok} of {len(done)} exit 130 with one line and the "
                  f"earlier output byte-identical (moments in [{window.ready:.2f}, "
                  f"{window.commit:.2f}) s; {late} drawn after the run had written it or "
                  "before its handler existed, not counted)")
            for t in done:
                if not t.ok:
                    print(f"  at {t.delay:.3f} s: exit {t.code}, intact {t.intact}, "
                          f"stderr {t.stderr!r}")
    delay, code, err = reaction()
    print(f"SIGINT 2 s into simulate --t-end 1e5 (a ~20 s C run): exit {code} "
          f"{delay:.3f} s after the signal; stderr {err.strip()!r}")
    poll_overhead(args.poll_t_end, args.poll_repeats)
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    return 1 if bad or code != 130 else 0


if __name__ == "__main__":
    raise SystemExit(main())
