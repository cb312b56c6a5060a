"""Ctrl-C and ``kill`` that always win: the signal is recorded first, then acted on.

A ``KeyboardInterrupt`` raised by a signal handler can be lost: CasADi's operator
dispatch catches exceptions raised while it runs Python code (so ``build_hopper`` may
swallow it and go on), and a compiled engine run does not return to Python until it
ends.  So the handler that :func:`handling` installs (the command line's) records the
signal before it raises, and the work consults that record where it matters:

* :func:`check` before every rename of an output (:mod:`symhop.io`): a command that was
  interrupted never replaces a file or a folder, even if its ``KeyboardInterrupt`` was
  swallowed on the way;
* :func:`poll`, called by the compiled engine every few hundred steps
  (:mod:`symhop.engine.run`): a long C run stops within milliseconds;
* on the way out (:func:`symhop.cli.main`): a command whose interrupt was swallowed
  still exits 130 (143 for SIGTERM).

Without :func:`handling` (symhop used as a library) nothing is recorded, :func:`check`
does nothing and Ctrl-C behaves as Python's default.  Core layer: imports nothing of
symhop.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Any, Callable, Iterator

__all__ = ["Terminated", "active", "check", "compiled_call", "handling", "poll", "quiet",
           "received", "sigterm_handler", "wrote", "written"]


class Terminated(BaseException):
    """SIGTERM, raised like Ctrl-C so that half-built outputs are cleaned up."""


_received: list[int] = []  # the signals recorded since handling() began
_written: list[Path] = []  # outputs renamed into place since handling() began
_quiet = False  # after the first report: record only, never raise again
_active = False  # handling() is on: the engine polls
_calls = 0  # depth of compiled calls of the main thread (record only, raise after them)


def _raise_for(signum: int) -> None:
    if signum == signal.SIGTERM:
        raise Terminated
    raise KeyboardInterrupt


def _handler(owner: int) -> Callable[[int, object], None]:
    """The handler of the process ``owner`` (a pid).  A process forked from it (a
    ``multiprocessing`` fork pool's worker) inherits it, and a pool ends its workers
    with SIGTERM when it closes: raising there printed the worker's traceback, so a
    child dies of SIGTERM quietly, as by default (and takes SIGINT as its parent does)."""

    def on_signal(signum: int, frame: object) -> None:
        if os.getpid() != owner and signum == signal.SIGTERM:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        _received.append(signum)
        if not _quiet and not _calls:
            _raise_for(signum)

    return on_signal


def sigterm_handler(owner: int) -> Callable[[int, object], None]:
    """The handler :func:`handling` installs for the process ``owner`` (a pid)."""
    return _handler(owner)


@contextlib.contextmanager
def handling() -> Iterator[None]:
    """Record and raise SIGINT and SIGTERM in this block (main thread only; elsewhere a
    no-op; an ignored signal stays ignored); the previous handlers are put back after."""
    global _quiet, _active
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handler = _handler(os.getpid())
    # a signal ignored from the start stays ignored (a background job of a script,
    # nohup): Python's own rule for SIGINT
    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)
                if signal.getsignal(s) != signal.SIG_IGN}
    unraisable = sys.unraisablehook
    _received.clear()
    _written.clear()
    _quiet, _active = False, True

    def hook(info: Any) -> None:
        # our KeyboardInterrupt raised where Python cannot propagate it (a weakref
        # callback of the import lock, a C callback): recorded, so not printed
        if not (_received and isinstance(info.exc_value, (KeyboardInterrupt, Terminated))):
            unraisable(info)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
        sys.unraisablehook = unraisable
        _received.clear()  # a library call after the block must not see them
        _written.clear()
        _quiet, _active = False, False


def active() -> bool:
    """Whether :func:`handling` is on (only then may compiled code poll :func:`poll`: a
    default handler raising inside a C callback would lose the ``KeyboardInterrupt``)."""
    return _active


@contextlib.contextmanager
def compiled_call() -> Iterator[None]:
    """A call into C that polls :func:`poll`: a signal meanwhile is recorded, not
    raised (an exception inside a C callback is printed and lost), and raised by
    :func:`check` once the call has returned."""
    global _calls
    main = threading.current_thread() is threading.main_thread()
    if main:
        _calls += 1
    try:
        yield
    finally:
        if main:
            _calls -= 1


def quiet() -> None:
    """From now on a signal is recorded but raises nothing (the command is reporting
    its end: a second Ctrl-C must not turn the one-line message into a traceback)."""
    global _quiet
    _quiet = True


def received() -> int | None:
    """The first signal recorded (``signal.SIGINT`` or ``SIGTERM``), or ``None``."""
    return _received[0] if _received else None


def check() -> None:
    """Raise ``KeyboardInterrupt`` (or :class:`Terminated`) if a signal was recorded."""
    if _received:
        _raise_for(_received[0])


def poll() -> int:
    """``1`` when the running work should stop (a signal was recorded), else ``0``.

    Called from C (the engine's interrupt hook) inside :func:`compiled_call`, where
    Python runs any pending handler first (which then records without raising).
    """
    return 1 if _received else 0


def wrote(path: str | os.PathLike[str]) -> None:
    """Note that ``path`` was renamed into place (an interrupt's message names it)."""
    _written.append(Path(path))


def written() -> list[Path]:
    """The outputs renamed into place since :func:`handling` began."""
    return list(_written)
