"""Worker processes that end with their parent (no orphans when verify is killed).

The region tasks (:func:`.certificate.box_task`, :func:`.chain.chain_task`,
:func:`.chain.recheck_task`) call :func:`die_with_parent` first: in a worker process
it asks Linux (``prctl(PR_SET_PDEATHSIG, SIGKILL)``) to kill the worker when its
parent dies, whatever signal killed the parent, and ends at once if the parent is
already gone.  In the parent itself (one worker: tasks run in-process) it does nothing.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal

__all__ = ["die_with_parent"]

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_armed = False


def die_with_parent() -> None:
    """Arm the parent-death signal of this worker process once (module docstring)."""
    global _armed
    parent = multiprocessing.parent_process()
    if _armed or parent is None:
        return
    _armed = True
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the pool's own cleanup remains
        return
    if os.getppid() != parent.pid:  # the parent died before the signal was armed
        os._exit(1)
