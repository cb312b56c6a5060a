"""Worker processes: when one may be forked, and that none outlives the run.

A pool's workers end with their parent, however it ends: a worker asks the kernel for
SIGKILL when its parent dies (:func:`die_with_parent`, Linux), and a pool left by an
exception (Ctrl-C, SIGTERM, an error) kills its workers instead of waiting for the
claims they are solving (:func:`end_workers`).  No orphan keeps a core busy.

Every pool is a :func:`worker_pool`: left normally (all results in) it is shut down and
joined, its manager thread and its workers with it, so no thread of it outlives the block
(the next pool of the run may then fork, and the interpreter's exit waits for nothing);
left by an exception its workers are killed and everything it started is joined.  A
worker ignores SIGINT (:func:`worker_started`): Ctrl-C reaches the whole process group,
and it is the parent's to act on (one message, exit 130); a worker that raised it would
print its own traceback and could die inside a queue's lock.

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

import contextlib
import os
import signal
import sys
from typing import TYPE_CHECKING, Any, Callable, Iterator

if TYPE_CHECKING:
    from concurrent.futures import ProcessPoolExecutor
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


def worker_started() -> None:
    """The first call of every worker (its pool's initializer calls it): it dies with its
    parent (:func:`die_with_parent`) and ignores SIGINT, which its parent acts on."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def worker_pool(workers: int, context: "BaseContext",
                initializer: Callable[..., None] = worker_started, initargs: tuple[Any, ...] = ()
                ) -> Iterator["ProcessPoolExecutor"]:
    """A ``ProcessPoolExecutor`` of ``workers`` processes of ``context``, ended on leaving:
    joined after a normal end, its workers killed after an exception (module docstring).

    ``initializer`` must call :func:`worker_started` first.
    """
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=initializer,
                               initargs=initargs)
    try:
        yield pool
    except BaseException:  # Ctrl-C, SIGTERM, an error, or the consumer left early
        end_workers(pool)
        raise
    pool.shutdown(wait=True)


def end_workers(pool: Any, wait: float = 10.0) -> None:
    """Kill the workers of a ``concurrent.futures.ProcessPoolExecutor`` now (on an
    exception: its ``shutdown`` would wait for the claims they are solving), then join
    them and the pool's manager thread (at most ``wait`` seconds each).

    The workers and the manager thread are taken before ``shutdown``, which forgets them.
    A worker killed while writing its result leaves a partial message that the manager
    thread would wait for the rest of forever: the pool's own end of that pipe is the last
    writer left once the workers are dead, so it is closed, and that read ends there.
    """
    procs = list((getattr(pool, "_processes", None) or {}).values())
    manager = getattr(pool, "_executor_manager_thread", None)
    results = getattr(pool, "_result_queue", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:  # first, and at once: a second Ctrl-C may cut the joins short
        if proc.exitcode is None:
            proc.kill()
    writer = getattr(results, "_writer", None)  # unused here: only new workers get it
    if writer is not None:
        writer.close()
    for proc in procs:
        proc.join(wait)
    if manager is not None:
        manager.join(wait)


def threads() -> int:
    """Threads of this process (Linux: ``/proc/self/task``); 0 if unknown."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return 0


def fork_is_safe(settle: float = 0.2) -> bool:
    """``True`` when this process has exactly one thread and ``fork`` is available.

    A thread just joined (the manager thread of the pool before) is still listed by the
    kernel for a moment after Python's ``join`` returns: while Python knows of no thread
    but this one, the count is read again for up to ``settle`` seconds.
    """
    import multiprocessing as mp
    import threading
    import time

    if "fork" not in mp.get_all_start_methods():
        return False
    deadline = time.monotonic() + settle
    while threads() != 1:
        if threading.active_count() > 1 or time.monotonic() >= deadline:
            return False
        time.sleep(0.005)
    return True


def pool_context() -> "BaseContext":
    """The multiprocessing context of the claim workers: fork when safe, else forkserver
    (else spawn, where neither exists)."""
    import multiprocessing as mp

    if fork_is_safe():
        return mp.get_context("fork")
    methods = mp.get_all_start_methods()
    return mp.get_context("forkserver" if "forkserver" in methods else "spawn")
