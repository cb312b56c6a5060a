"""Ctrl-C at random moments of a real ``symhop`` process (shared by the hostile-input
tests and ``bench/bench_interrupts.py``).

One try: start the command over an earlier output, send SIGINT to its process group (as
a terminal's Ctrl-C does: a C compiler it runs gets it too) at a moment drawn uniformly
in ``[ready, commit)``, and record the exit code, stderr and whether the earlier output
is byte-identical, with nothing left beside it.  ``ready`` is how long ``symhop
--version`` takes (a signal before the interpreter has started Python code is the
interpreter's: it dies of it, exit -2); ``commit`` is when the quicker of two
uninterrupted runs renamed its output into place (its ctime), after which the new
output is the answer.  A run
faster than the calibration may still finish before its signal: a try whose output was
replaced before the signal was sent (and whose command says it wrote it, or had
returned: exit 0, or -2 from a signal during the interpreter's exit) is not counted,
and a new moment is drawn.
"""

from __future__ import annotations

import hashlib
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

SYMHOP = str(Path(sys.executable).with_name("symhop"))


def foreground() -> None:
    """In the child: SIGINT as in a terminal's foreground job (a background job of a
    script, as under CI or ``&``, inherits it ignored, and Python keeps it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def digest(path: Path) -> str:
    """SHA-256 of a file, or of a folder's names, link targets and file bytes."""
    h = hashlib.sha256()
    if path.is_file() and not path.is_symlink():
        h.update(path.read_bytes())
        return h.hexdigest()
    for entry in sorted(path.rglob("*")):
        h.update(str(entry.relative_to(path)).encode() + b"\0")
        if entry.is_symlink():
            h.update(os.readlink(entry).encode())
        elif entry.is_file():
            h.update(entry.read_bytes())
    return h.hexdigest()


def _changed_at(path: Path) -> float:
    info = path.stat()
    return max(info.st_mtime, info.st_ctime)


def _identity(path: Path) -> tuple[int, str]:
    """The inode and content digest: a rewrite with equal bytes is still a change."""
    return path.stat().st_ino, digest(path)


@dataclass(frozen=True)
class Try:
    delay: float  # [s] from spawn to the signal
    code: int
    stderr: str
    intact: bool  # the earlier output byte-identical, no stray file beside it
    late: bool  # the output was replaced before the signal was sent: not a try
    early: bool = False  # killed before Python's handler existed, output intact: not a try
    replaced: bool = False  # (why not intact) the output's inode or bytes changed
    stray: tuple[str, ...] = ()  # (why not intact) names that appeared or vanished beside it

    @property
    def ok(self) -> bool:
        return self.code == 130 and self.intact and self.stderr.count("\n") == 1


@dataclass(frozen=True)
class Window:
    ready: float  # [s] a signal from here on reaches symhop's handler
    commit: float  # [s] the output is renamed into place about here


def calibrate(argv: Sequence[str], output: Path, cwd: Path) -> Window:
    """Time ``symhop --version`` and one uninterrupted run of ``argv`` (which rewrites
    ``output``); the run must succeed."""
    start = time.time()
    subprocess.run([SYMHOP, "--version"], cwd=cwd, capture_output=True, check=True)
    ready = time.time() - start
    commits = []
    for _ in range(2):  # the quicker of two runs: fewer moments after the commit
        start = time.time()
        done = subprocess.run([SYMHOP, *argv], cwd=cwd, capture_output=True, text=True)
        if done.returncode != 0:
            raise AssertionError(f"symhop {' '.join(argv)} failed: {done.stderr}")
        commits.append(_changed_at(output) - start)
    return Window(ready, max(min(commits), ready + 0.05))


def one_try(argv: Sequence[str], output: Path, cwd: Path, delay: float) -> Try:
    """``symhop argv`` interrupted ``delay`` s after it was spawned."""
    before = _identity(output)
    neighbours = sorted(os.listdir(output.parent))
    proc = subprocess.Popen([SYMHOP, *argv], cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=foreground)
    time.sleep(delay)
    sent = time.time()
    try:
        os.killpg(proc.pid, signal.SIGINT)
    except ProcessLookupError:
        pass
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
    replaced = _identity(output) != before
    now = sorted(os.listdir(output.parent))
    stray = tuple(sorted(set(now) ^ set(neighbours)))
    intact = not replaced and not stray
    # replaced, and by the time of the signal: the run had finished its work (it was
    # faster than the calibrated window); the command says so, or had already returned
    # (exit 0, or -2: the signal came during the interpreter's exit, after main())
    late = (not intact and _changed_at(output) <= sent
            and (proc.returncode in (0, -signal.SIGINT) and err == ""
                 or "it had written" in err))
    # the interpreter was still starting (slower than the calibrated `--version` under
    # load): the default action killed it before symhop's handler was installed, and
    # nothing had been written; no Python program can answer such a signal
    early = intact and proc.returncode == -signal.SIGINT and err == ""
    return Try(delay, proc.returncode, err, intact, late, early, replaced, stray)


def tries(argv: Sequence[str], output: Path, cwd: Path, n: int,
          seed: int = 0) -> tuple[Window, list[Try], int]:
    """``n`` tries at moments drawn uniformly in the calibrated window, and how many
    more were drawn and not counted because the signal came after the output was in
    place (:attr:`Try.late`) or before symhop's handler existed (:attr:`Try.early`)."""
    window = calibrate(argv, output, cwd)
    rng = random.Random(seed)
    done: list[Try] = []
    late = 0
    while len(done) < n and late < 3 * n:
        one = one_try(argv, output, cwd, rng.uniform(window.ready, window.commit))
        if one.late or one.early:
            late += 1
        else:
            done.append(one)
    return window, done, late
