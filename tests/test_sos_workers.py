"""Worker processes are forked only from a single-threaded process, and end with their parent
(certify/sos/decide/workers.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from fractions import Fraction as F
from pathlib import Path

import pytest

from certify.sos.claims.conditions import Condition
from certify.sos.decide.run import decide_conditions
from certify.sos.decide.workers import fork_is_safe, pool_context, threads
from certify.sos.hybrid.system import PolyMode, PolySystem
from certify.sos.poly.polynomial import Poly

ROOT = Path(__file__).resolve().parents[1]


def _fresh(code: str) -> str:
    env = {"OPENBLAS_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env=env, check=True)
    return out.stdout.strip()


def test_a_clarabel_solve_leaves_the_process_single_threaded() -> None:
    """Clarabel's default starts a thread pool a forked worker would inherit dead."""
    got = _fresh("import sys; sys.path.insert(0, 'tests')\n"
                 "from test_sos_first_order import _big_sos\n"
                 "from certify.sos.solve import clarabel_direct\n"
                 "from certify.sos.decide.workers import threads, fork_is_safe\n"
                 "assert clarabel_direct.solve(_big_sos()).status == 'optimal'\n"
                 "print(threads(), fork_is_safe())")
    assert got == "1 True"


def test_a_live_thread_means_no_fork() -> None:
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert threads() >= 2 and not fork_is_safe()
        assert pool_context().get_start_method() != "fork"
    finally:
        stop.set()
        t.join()


def test_claims_in_forkserver_workers_get_the_same_verdicts() -> None:
    x, y = Poly.variables(2)
    system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
    v = {"V": {"m": x * x * F(3, 2) + x * y + y * y}}
    conds = [Condition("decrease", "V", "m", rate=r, on_domain=False)
             for r in (F(55, 100), F(56, 100), F(1, 10))]
    serial = decide_conditions(system, conds, v, jobs=1)
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)  # makes fork unsafe: forkserver workers instead
    t.start()
    try:
        parallel = decide_conditions(system, conds, v, jobs=2)
    finally:
        stop.set()
        t.join()
    assert [r.status for r in serial.results] == ["certified", "refuted", "certified"]
    assert [r.status for r in parallel.results] == [r.status for r in serial.results]
    assert [dict(r.record) for r in parallel.results] == [dict(r.record) for r in serial.results]


def _children(pid: int) -> set[int]:
    """The living child processes of ``pid`` (Linux /proc)."""
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has ended; only its parent's reaping is left


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs Linux /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_workers_die_with_their_parent(tmp_path, sig) -> None:
    """`symhop certify --jobs 2` killed mid-run (SIGTERM, or SIGKILL that it cannot
    handle) leaves no worker process behind."""
    argv = [sys.executable, "-c", "import sys; from symhop.cli import main; sys.exit(main())",
            "certify", "--controller", "paper",
            "--jobs", "2", "--no-cache", "--out", str(tmp_path / "c.json")]
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ,
                                                            "OPENBLAS_NUM_THREADS": "1"})
    try:
        deadline = time.monotonic() + 120
        kids: set[int] = set()
        while not kids and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
            kids = _children(proc.pid)
        assert kids, "no worker was started"
        time.sleep(0.5)
        kids |= _children(proc.pid)
        proc.send_signal(sig)
        proc.wait(60)
        deadline = time.monotonic() + 20
        while any(_alive(k) for k in kids) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [k for k in kids if _alive(k)]
        assert not (tmp_path / "c.json").exists()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux's")
def test_a_busy_worker_is_killed_when_its_parent_is() -> None:
    """die_with_parent: a worker in a long computation ends with its parent's SIGKILL."""
    code = ("import os, sys, time\n"
            "from certify.sos.decide.workers import die_with_parent\n"
            "pid = os.fork()\n"
            "if pid == 0:\n"
            "    die_with_parent()\n"
            "    while True: pass\n"
            "print(pid, flush=True)\n"
            "time.sleep(600)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE,
                            text=True)
    child = 0
    try:
        child = int(proc.stdout.readline())
        time.sleep(0.3)
        assert _alive(child)
        proc.kill()
        proc.wait()
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child)
    finally:
        proc.kill()
        proc.wait()
        if child and _alive(child):  # the test failed: leave nothing running
            os.kill(child, signal.SIGKILL)
