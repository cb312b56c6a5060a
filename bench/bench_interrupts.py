"""Benchmark: Ctrl-C at random moments, and how fast a long engine run obeys it.

1. ``--n`` SIGINTs (default 50) at random moments of ``symhop codegen --out DIR`` over an
   earlier export, and of ``symhop simulate --controller symhop --t-end 10000 --out
   o.npz`` over an earlier file (``tests/signal_tries.py`` draws the moments and checks
   the outputs): how many end with exit 130, one line on stderr and the earlier output
   byte-identical.
2. The delay from a SIGINT sent 2 s into ``symhop simulate --controller symhop --t-end
   1e5`` (a ~20 s C run) to the process's exit: the engine polls Ctrl-C every
   ``SH_POLL_STEPS`` steps; before, the run went on to its end.

The load average is printed: the machine may be shared.

Run: ``.venv/bin/python bench/bench_interrupts.py [--n 50]``
"""

from __future__ import annotations

import argparse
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50)
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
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
    print(f"load average at end: {os.getloadavg()[0]:.2f}")
    return 1 if bad or code != 130 else 0


if __name__ == "__main__":
    raise SystemExit(main())
