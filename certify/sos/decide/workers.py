"""Worker processes: when one may be forked, and that none outlives the run.

A pool's workers end with their parent, however it ends: a worker asks the kernel for
SIGKILL when its parent dies (:func:`die_with_parent`, Linux), and a pool left by an
exception (Ctrl-C, SIGTERM, an error) kills its workers instead of waiting for the
claims they are solving (:func:`end_workers`).  No orphan keeps a core busy.

When a worker process may be forked: only from a process with a single thread.

``fork`` copies the calling thread only.  A lock or a thread pool that another thread
held or ran in the parent is then inherited in a state no thread of the child will ever
change, and the child blocks the first time it needs it (a forked ``--jobs`` worker was
seen to hang under a loaded test run; Clarabel's default thread pool, started by an
earlier solve, is one such pool, now switched off in ``clarabel_direct``).  So the pools
of :mod:`certify.sos.decide.run` and :mod:`certify.sos.hybrid.system` fork only when the process has
exactly one thread; otherwise the claims go to ``forkserver`` workers (a clean process
forked from a server started without our threads) and the extraction, whose CasADi
functions cannot be pickled, runs in this process.
"""

from __future__ import annotations

import os
import signal
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from multiprocessing.context import BaseContext

#: ``prctl`` option: the signal this process gets when its parent ends (linux/prctl.h)
PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent ends (Linux; elsewhere
    nothing).  A worker's initializer: a parent killed by any signal, even SIGKILL, leaves
    no worker behind.  A parent already gone (before the request) ends this one now."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):
        return
    if parent == 1 or os.getppid() != parent:
        os._exit(1)


def end_workers(pool: Any) -> None:
    """Kill the workers of a ``concurrent.futures.ProcessPoolExecutor`` now (on an
    exception: its ``shutdown`` would wait for the claims they are solving)."""
    pool.shutdown(wait=False, cancel_futures=True)
    stop = getattr(pool, "kill_workers", None)  # Python >= 3.14
    if stop is not None:
        stop()
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.kill()
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.join(5)


def threads() -> int:
    """Threads of this process (Linux: ``/proc/self/task``); 0 if unknown."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return 0


def fork_is_safe() -> bool:
    """``True`` when this process has exactly one thread and ``fork`` is available."""
    import multiprocessing as mp

    return "fork" in mp.get_all_start_methods() and threads() == 1


def pool_context() -> "BaseContext":
    """The multiprocessing context of the claim workers: fork when safe, else forkserver
    (else spawn, where neither exists)."""
    import multiprocessing as mp

    if fork_is_safe():
        return mp.get_context("fork")
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")
