"""Progress on stderr for work that may take more than a couple of seconds (core layer).

The one progress helper of symhop (its bars are :mod:`tqdm`'s):

* :func:`bar` -- a bar of ``total`` steps (a sweep's cells, a run's simulated seconds);
* :func:`working` -- an opaque call (a C compile, an audit): its description and the
  elapsed time, redrawn twice a second by a timer thread;
* :func:`engine_time` -- the simulated time of the compiled engine's runs, which the
  engine reports through its poll hook (:mod:`symhop.engine.run`).

Each shows only when stderr is a terminal and only once the work has lasted
:data:`DELAY` seconds, so a quick command and a redirected one print nothing; each
update also checks for a recorded Ctrl-C (:func:`symhop.interrupt.check`).  A bar
starts no thread (:func:`working` does: not for work that forks worker processes).
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from typing import Any, Iterator

from . import interrupt

__all__ = ["DELAY", "bar", "engine_time", "enabled", "engine_tick", "working"]

#: [s] work shorter than this shows no progress
DELAY = 2.0


def enabled() -> bool:
    """Whether progress is shown: stderr is a terminal."""
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced, or closed
        return False


class _Null:
    def update(self, n: float = 1) -> None:
        interrupt.check()

    def set_postfix_str(self, text: str) -> None:
        pass


@contextlib.contextmanager
def bar(total: float | None, desc: str, unit: str = "it") -> Iterator[Any]:
    """A bar of ``total`` steps (``None``: a counter); ``update(n)`` advances it."""
    if not enabled():
        yield _Null()
        return
    from tqdm import tqdm

    class _Bar(tqdm):  # type: ignore[misc, type-arg]
        # no monitor thread: a process with one thread may fork its worker pools
        # (certify's --jobs, certify/sos/decide/workers.py); a bar is redrawn by its updates
        monitor_interval = 0

        def update(self, n: float = 1) -> bool | None:
            interrupt.check()
            return super().update(n)

    with _Bar(total=total, desc=desc, unit=unit, delay=DELAY, leave=False,
              file=sys.stderr) as b:
        yield b


@contextlib.contextmanager
def working(desc: str) -> Iterator[None]:
    """``desc`` and the elapsed time while the block runs (after :data:`DELAY` s)."""
    if not enabled():
        yield
        return
    stop = threading.Event()
    start = time.monotonic()
    shown = [False]

    def draw() -> None:
        while not stop.wait(0.5):
            if time.monotonic() - start >= DELAY:
                sys.stderr.write(f"\r{desc} ... {time.monotonic() - start:.0f} s\033[K")
                sys.stderr.flush()
                shown[0] = True

    thread = threading.Thread(target=draw, name="symhop-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        if shown[0]:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()


_engine: list[Any] = []  # the bar engine_time() opened, fed by engine_tick()


@contextlib.contextmanager
def engine_time(t_end: float, desc: str) -> Iterator[None]:
    """A bar of simulated seconds for the engine runs inside the block."""
    with bar(t_end, desc, unit="s") as b:
        if not enabled():
            yield
            return
        b.bar_format = "{desc}: {percentage:3.0f}% |{bar}| t = {n:.4g} of {total:.4g} s " \
                       "[{elapsed}<{remaining}]"
        _engine.append([b, 0.0])
        try:
            yield
        finally:
            _engine.pop()


def engine_tick(t: float) -> None:
    """The engine reached time ``t`` [s] of its run (called from its poll hook)."""
    if not _engine:
        return
    slot = _engine[-1]
    b, last = slot
    if t <= last:
        return
    slot[1] = t
    b.n = min(t, b.total)  # not update(): it would check Ctrl-C inside the C call
    now = b._time()
    if now - b.start_t >= DELAY and now - b.last_print_t >= 0.5:
        b.refresh()
