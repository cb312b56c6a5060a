"""The chart of a region's core: a basis in which the float ``DP`` is near block-diagonal."""

from __future__ import annotations

import numpy as np

__all__ = ["region_chart"]


def region_chart(jacobian: np.ndarray) -> np.ndarray:
    """A basis ``L`` (columns) in which the float ``DP`` is near block-diagonal: the real
    Jordan basis (a real eigenvector, or the real and imaginary parts of a complex one,
    the pair scaled together so that its block stays a scaled rotation), each vector or
    pair of unit length; the identity when ``DP`` has no well-conditioned eigenbasis.
    ``|L^-1 DP L|_inf`` is then near the spectral radius."""
    a = np.asarray(jacobian, dtype=float)
    k = a.shape[0]
    try:
        lam, vec = np.linalg.eig(a)
    except np.linalg.LinAlgError:
        return np.eye(k)
    cols: list[np.ndarray] = []
    done: set[int] = set()
    for i, zl in enumerate(lam):
        if i in done:
            continue
        done.add(i)
        v = vec[:, i]
        if abs(zl.imag) <= 1e-12 * max(1.0, abs(zl)):
            re = v.real if np.linalg.norm(v.real) >= np.linalg.norm(v.imag) else v.imag
            cols.append(re / np.linalg.norm(re))
            continue
        mate = [q for q in range(k) if q not in done and abs(lam[q] - zl.conjugate()) < 1e-9]
        if not mate:
            return np.eye(k)
        done.add(mate[0])
        # v e^{i t}: the phase making re and im orthogonal keeps the block a rotation
        # scaled by |lambda| in a nearly orthonormal pair
        t = 0.5 * np.arctan2(-2 * np.dot(v.real, v.imag),
                             np.dot(v.real, v.real) - np.dot(v.imag, v.imag))
        w = v * np.exp(1j * t)
        scale = np.sqrt(0.5 * (np.dot(w.real, w.real) + np.dot(w.imag, w.imag)))
        cols += [w.real / scale, w.imag / scale]
    basis = np.array(cols).T
    if not np.all(np.isfinite(basis)) or np.linalg.cond(basis) > 1e8:
        return np.eye(k)
    return basis
