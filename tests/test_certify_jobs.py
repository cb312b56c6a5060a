"""The shutdown of certify's --jobs pools (certify/sos/decide/workers.py:worker_pool): a
pool left at its end, by a worker's error, by a lost worker or by Ctrl-C leaves no
worker process and no thread behind, and the next pool of the run may fork again.

Each case runs in a fresh interpreter (a fork from pytest's process, which may hold
threads of other tests, is what the pools refuse to do); ``timeout`` there only turns a
hang into a failure, it measures nothing.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").exists(),
                                reason="counts threads and children in Linux /proc")

PRELUDE = textwrap.dedent("""\
    import multiprocessing as mp, os, signal, threading, time
    from pathlib import Path
    from certify.sos.decide.workers import fork_is_safe, worker_pool

    FORK = mp.get_context("fork")

    def children():
        out = set()
        for task in Path("/proc/self/task").glob("*"):
            try:  # a thread that ends between the listing and the read takes its folder
                out |= {int(c) for c in (task / "children").read_text().split()}
            except FileNotFoundError:
                pass
        return out

    def clean():
        # nothing of the pool is left: no child process, no thread but this one (the
        # kernel may list a joined thread a moment longer: fork_is_safe waits that out)
        return not children() and threading.active_count() == 1 and fork_is_safe(2.0)

    def square(n):
        return n * n

    def fail(n):
        if n == 3:
            raise ValueError("claim 3 is bad")
        return n

    def pid_then_sleep(n):
        if n < 2:
            time.sleep(60)  # a claim mid-solve when the pool is left
        return os.getpid()

    def suicide(n):
        if n == 1:
            os.kill(os.getpid(), signal.SIGKILL)  # a lost worker
        time.sleep(0.2 * (n > 1))
        return n
    """)


def _run(body: str) -> list[str]:
    code = PRELUDE + textwrap.dedent(body)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={"OPENBLAS_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_pools_on_trivial_tasks_end_clean_every_time() -> None:
    """Many pools one after another (the claims, then the bounds, ...): each ends joined,
    so the next one still finds a single thread and forks."""
    got = _run("""
        ok = 0
        for k in range(25):
            with worker_pool(2, FORK) as pool:
                assert list(pool.map(square, range(6), chunksize=2)) == [n * n for n in range(6)]
            ok += clean()
        print(ok)
        """)
    assert got == ["25"]


def test_a_worker_that_raises_ends_the_pool_clean() -> None:
    got = _run("""
        try:
            with worker_pool(2, FORK) as pool:
                list(pool.map(fail, range(6)))
        except ValueError as exc:
            print("raised", str(exc).replace(" ", "_"))
        print(clean())
        """)
    assert got == ["raised", "claim_3_is_bad", "True"]


def test_a_lost_worker_is_an_error_not_a_hang() -> None:
    got = _run("""
        from concurrent.futures.process import BrokenProcessPool
        try:
            with worker_pool(2, FORK) as pool:
                list(pool.map(suicide, range(4)))
        except BrokenProcessPool:
            print("broken")
        print(clean())
        """)
    assert got == ["broken", "True"]


def test_ctrl_c_kills_the_workers_mid_solve() -> None:
    """A KeyboardInterrupt while both workers are in a 60 s claim: the block is left with
    it, both workers are killed (not waited for) and joined, and so is the manager."""
    got = _run("""
        pids = set()
        try:
            with worker_pool(2, FORK) as pool:
                busy = [pool.submit(pid_then_sleep, n) for n in range(2)]
                procs = list(pool._processes.values())  # fork: both started at once
                pids = {p.pid for p in procs}
                time.sleep(0.3)  # both workers are in their 60 s claim now
                os.kill(os.getpid(), signal.SIGINT)
                busy[0].result()
        except KeyboardInterrupt:
            print("interrupted")
        print(len(pids), clean(), all(not Path(f"/proc/{p}").exists() for p in pids))
        print(*sorted(p.exitcode for p in procs))  # killed in their claim, not waited for
        """)
    assert got[:4] == ["interrupted", "2", "True", "True"]
    # each worker ended by a signal inside its claim: our SIGKILL, or, for the second,
    # the SIGTERM that the pool's manager thread sends the others once it sees the first
    # one dead (concurrent.futures' broken-pool handling) if it runs between the kills
    codes = got[4:]
    assert len(codes) == 2 and set(codes) <= {"-9", "-15"} and "-9" in codes, got


def test_workers_leave_ctrl_c_to_their_parent() -> None:
    """SIGINT reaches the whole process group: a worker ignores it (no traceback of its
    own, no worker dying inside a queue's lock); the parent's handler decides."""
    got = _run("""
        with worker_pool(1, FORK) as pool:
            pid = pool.submit(os.getpid).result()
            os.kill(pid, signal.SIGINT)
            print(pool.submit(square, 7).result() , pool.submit(os.getpid).result() == pid)
        print(clean())
        """)
    assert got == ["49", "True", "True"]


def test_claims_twice_in_one_run_fork_both_pools() -> None:
    """decide_conditions with jobs=2 twice (as certify does: claims, then bounds): the
    first pool is joined before the second is chosen, which therefore forks."""
    got = _run("""
        from fractions import Fraction as F
        from certify.sos.claims.conditions import Condition
        from certify.sos.decide.run import decide_conditions
        from certify.sos.decide.workers import fork_is_safe
        from certify.sos.hybrid.system import PolyMode, PolySystem
        from certify.sos.poly.polynomial import Poly

        x, y = Poly.variables(2)
        system = PolySystem("osc", ("x", "y"), (PolyMode("m", (y, -x - y)),))
        v = {"V": {"m": x * x * F(3, 2) + x * y + y * y}}
        conds = [Condition("decrease", "V", "m", rate=r, on_domain=False)
                 for r in (F(55, 100), F(56, 100), F(1, 10))]
        for k in range(2):
            print(fork_is_safe())
            res = decide_conditions(system, conds, v, jobs=2)
            print("/".join(r.status for r in res.results), clean())
        """)
    assert got == ["True", "certified/refuted/certified", "True"] * 2


def test_ctrl_c_at_the_terminal_stops_certify_jobs_2_in_one_line(tmp_path) -> None:
    """SIGINT to the whole process group (a terminal's Ctrl-C) while the workers run: exit
    130 with the one-line message, no worker's traceback, no worker left, no file."""
    import os
    import signal
    import time

    from test_sos_workers import _alive, _children

    out = tmp_path / "c.json"
    argv = [sys.executable, "-c", "import sys; from symhop.cli import main; sys.exit(main())",
            "certify", "--jobs", "2", "--no-cache", "--out", str(out)]
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    try:
        kids: set[int] = set()
        deadline = time.monotonic() + 120
        while not kids and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
            kids = _children(proc.pid)
        assert kids, "no worker was started"
        time.sleep(0.3)  # the workers are past their start
        kids |= _children(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)
        err = proc.communicate(timeout=60)[1]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130, err
    assert err.splitlines() == ["symhop certify: interrupted; files already in place are "
                                "unchanged"], err
    deadline = time.monotonic() + 20
    while any(_alive(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [k for k in kids if _alive(k)]
    assert not out.exists()
