"""The numerical outcome of one SOS program, whichever solver path produced it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Solution:
    """A solver's answer: its status word, the decision vector (``None`` without one), the
    solver's name, the build and solve times [s], and its message."""

    status: str
    values: np.ndarray | None
    solver: str
    build_time: float
    solve_time: float
    message: str = ""

    @property
    def ok(self) -> bool:
        """A decision vector from an optimal (or optimal-inaccurate) solve: a candidate for
        the exact rounding, not a proof."""
        return self.values is not None and self.status in ("optimal", "optimal_inaccurate")


#: the status words of a solve that ran to its end and said something about the program
#: (a point, or infeasibility): anything else (``solver_error``, ``user_limit``) is an
#: exception, an iteration limit or a numerical breakdown, a fact about that run only
CLEAN = frozenset({"optimal", "optimal_inaccurate", "infeasible", "infeasible_inaccurate",
                   "unbounded", "unbounded_inaccurate"})


def solver_failure(exc: BaseException) -> bool:
    """Whether ``exc``, raised inside a solver call, is the solver's failure (reported as
    ``solver_error``, a miss) rather than a request to stop.

    Any ``Exception`` is (a ``MemoryError`` too), and a Rust panic of Clarabel: pyo3's
    ``pyo3_runtime.PanicException`` derives from ``BaseException``, and cannot be imported
    to be named.  ``KeyboardInterrupt``, ``SystemExit`` and ``symhop``'s SIGTERM
    (``symhop.cli._Terminated``) are ``BaseException``\\ s too, and must end the run.
    """
    if isinstance(exc, Exception):
        return True
    kind = type(exc)
    return kind.__name__ == "PanicException" and kind.__module__ == "pyo3_runtime"


def failure_text(exc: BaseException) -> str:
    """``"Type: first line"`` of a solver failure (its message)."""
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return f"{type(exc).__name__}: {text}"
