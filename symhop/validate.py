"""The one check of numeric settings (core layer: imports nothing of symhop).

A tolerance, gain or step size is accepted when it is a real number (``int``, ``float``
or a NumPy scalar; a ``bool`` is an ``int`` to Python and passes), finite, and above
its bound.  Every record that checks such fields (the engine's :class:`EngineConfig`,
the polynomial controller's gains, the experiments' tolerances) calls
:func:`require_finite`, so the rule and its message are written once.
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Iterable

__all__ = ["ATOL_RANGE", "RTOL_RANGE", "require_finite", "step_range"]

#: ``--rtol`` accepted: from what double precision resolves to a 10 % error per step
RTOL_RANGE = (1e-15, 0.1)
#: ``--atol`` accepted: up to 1 in the units of the state (a metre, a radian); above, a
#: step's error is not controlled at all (``--atol 1e300`` drifted 6.7 % in energy)
ATOL_RANGE = (1e-300, 1.0)


def step_range(t_end: float, max_steps: int) -> tuple[float, float]:
    """[s] The fixed steps accepted for a run to ``t_end`` with a budget of
    ``max_steps`` steps: at most ``t_end``, and long enough to get there within the
    budget (``--step 1e-300`` would otherwise run until ``max_steps``)."""
    return t_end / max_steps, t_end


def require_finite(values: Iterable[tuple[str, object]], *, low: float = 0.0,
                   strict: bool = False, error: type[Exception] = ValueError) -> None:
    """Raise ``error`` naming the first ``(name, value)`` that is not a finite real
    number ``> low`` (``strict``) or ``>= low``.

    Parameters
    ----------
    values : iterable of (str, object)
        The settings, by the name the user gives them.
    low : float
        The bound, in the settings' own unit.
    strict : bool
        ``True``: ``value > low``; ``False``: ``value >= low``.
    error : type of Exception
        What to raise (a ``ValueError`` subclass of the caller, e.g. ``ConfigError``).
    """
    sign = ">" if strict else ">="
    for name, value in values:
        ok = isinstance(value, Real) and math.isfinite(v := float(value)) and (
            v > low if strict else v >= low)
        if not ok:
            raise error(f"{name} must be a finite number {sign} {low:g}, got {value!r}")
