"""The norm of a contraction claim and its bounds (:mod:`.certificate`'s claim).

``T`` comes from the float Jacobian at the fixed point (its real Jordan basis), so that
``||T DP T^-1||_inf`` is near the spectral radius; every bound is rigorous whatever
``T`` is.  :func:`power_bounds` bounds ``D(P^k)`` through the hull of the boxes' DP
enclosures, for the claim on a power of ``P``.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["MAX_POWER", "norm_bound", "norm_matrix", "power_bounds"]

#: the highest power of P whose contraction the claim may rest on
MAX_POWER = 8


def norm_matrix(a: np.ndarray) -> np.ndarray:
    """``T`` with ``T A T^-1`` near block-diagonal (real Jordan basis of a float
    estimate ``A`` of DP): then ``||T A T^-1||_inf`` is near the spectral radius."""
    lam, vec = np.linalg.eig(a)
    cols, done = [], set()
    for i, z in enumerate(lam):
        if i in done:
            continue
        if abs(z.imag) < 1e-12:
            cols.append(vec[:, i].real)
        else:
            j = next(k for k in range(len(lam)) if k not in done and k != i
                     and abs(lam[k] - z.conjugate()) < 1e-9)
            done.add(j)
            cols += [vec[:, i].real, vec[:, i].imag]
        done.add(i)
    basis = np.array(cols).T
    return np.linalg.inv(basis)


def norm_bound(dp: Any, t: np.ndarray) -> Any:
    """An upper bound (arb) of ``||T M T^-1||_inf`` over the ball matrix ``M``; ``T``
    is the exact matrix of its doubles, ``T^-1`` enclosed."""
    return _inf_norm(_in_frame(dp, t))


def _in_frame(dp: Any, t: np.ndarray) -> Any:
    from flint import arb_mat

    tm = arb_mat([[float(v) for v in row] for row in t])
    return tm * dp * tm.inv()


def _inf_norm(m: Any) -> Any:
    from flint import arb

    best = arb(0)
    for i in range(m.nrows()):
        row = sum((arb(m[i, j].abs_upper()) for j in range(m.ncols())), arb(0))
        best = best.max(row)
    return best


def power_bounds(dps: Sequence[Any], t: np.ndarray) -> tuple[int, list[Any]]:
    """``(k, bounds)``: the least ``k <= MAX_POWER`` with every box's bound of
    ``||T H^{k-1} DP_i T^-1||_inf`` below 1 (module docstring), or ``0`` and the plain
    bounds (``k = 1``) when there is none."""
    from .saltation import hull_mat

    frames = [_in_frame(dp, t) for dp in dps]
    first = [_inf_norm(m) for m in frames]
    if all(q < 1 for q in first):
        return 1, first
    hull = hull_mat(frames)
    lead, bounds = hull, first
    for k in range(2, MAX_POWER + 1):
        bounds = [_inf_norm(lead * m) for m in frames]
        if all(q < 1 for q in bounds):
            return k, bounds
        lead = lead * hull
    return 0, first
