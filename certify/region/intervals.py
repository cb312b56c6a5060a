"""Exact storage of balls as outward-rounded float intervals, and exact box checks.

A ball is written as ``[lo, hi]`` in ``float.hex`` with ``lo`` rounded down and ``hi``
rounded up, so the stored interval contains the ball; reading it back gives a ball
containing the interval.  Box tilings are checked with :class:`fractions.Fraction`
(every double is a rational), never in floating point.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any, Sequence

__all__ = ["dump_ball", "load_ball", "ball_of", "tiles", "contains", "strictly_inside",
           "within", "grid"]


def dump_ball(x: Any) -> list[str]:
    """``[lo, hi]`` (hex doubles) with ``[lo, hi]`` containing the ball ``x``."""
    from flint import arb

    if not x.is_finite():
        return ["-inf", "inf"]
    lo = float(x.lower())
    if arb(lo) > x.lower():
        lo = math.nextafter(lo, -math.inf)
    hi = float(x.upper())
    if arb(hi) < x.upper():
        hi = math.nextafter(hi, math.inf)
    return [lo.hex(), hi.hex()]


def load_ball(pair: Sequence[str]) -> Any:
    """A ball containing the stored interval ``[lo, hi]``."""
    return ball_of(float.fromhex(pair[0]), float.fromhex(pair[1]))


def ball_of(lo: float, hi: float) -> Any:
    """A ball containing ``[lo, hi]`` (``lo <= hi`` finite doubles)."""
    from flint import arb

    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"not an interval: [{lo!r}, {hi!r}]")
    return arb(lo).union(arb(hi))


def contains(outer: Sequence[str], inner: Any) -> bool:
    """The stored interval ``outer`` contains the ball ``inner`` (exact comparison)."""
    from flint import arb

    lo, hi = float.fromhex(outer[0]), float.fromhex(outer[1])
    return bool(inner.is_finite() and inner.lower() >= arb(lo) and inner.upper() <= arb(hi))


def within(inner: Sequence[str], outer: Sequence[str]) -> bool:
    """The stored interval ``inner`` lies in the stored interval ``outer`` (doubles
    compare exactly)."""
    return (float.fromhex(outer[0]) <= float.fromhex(inner[0])
            and float.fromhex(inner[1]) <= float.fromhex(outer[1]))


def strictly_inside(x: Any, lo: float, hi: float) -> bool:
    """The ball ``x`` lies in the open interval ``(lo, hi)``."""
    from flint import arb

    return bool(x.is_finite() and x > arb(lo) and x < arb(hi))


def tiles(boxes: Sequence[Sequence[tuple[float, float]]],
          region: Sequence[tuple[float, float]]) -> str | None:
    """``None`` if the boxes tile the region exactly (each inside it, interiors pairwise
    disjoint, volumes summing to its volume), else the reason."""
    reg = [(Fraction(a), Fraction(b)) for a, b in region]
    if any(b <= a for a, b in reg):
        return "the region has an empty side"
    total = Fraction(0)
    fb = []
    for k, box in enumerate(boxes):
        if len(box) != len(reg):
            return f"box {k} has {len(box)} sides, the region {len(reg)}"
        q = [(Fraction(a), Fraction(b)) for a, b in box]
        if any(b <= a for a, b in q):
            return f"box {k} is empty"
        if any(a < ra or b > rb for (a, b), (ra, rb) in zip(q, reg)):
            return f"box {k} leaves the region"
        vol = Fraction(1)
        for a, b in q:
            vol *= b - a
        total += vol
        fb.append(q)
    vreg = Fraction(1)
    for a, b in reg:
        vreg *= b - a
    if total != vreg:
        return f"the boxes' volumes sum to {float(total / vreg):.6g} of the region's"
    return _overlap([[(float(a), float(b)) for a, b in q] for q in fb])


def _overlap(boxes: list[list[tuple[float, float]]]) -> str | None:
    """``None`` if no two boxes' interiors meet.  A sweep along the first side: sorted
    by their lower ends, box ``i`` is compared with the boxes after it whose lower end
    is below its upper end only (comparisons of doubles are exact: no Fractions)."""
    import numpy as np

    if len(boxes) < 2:
        return None
    b = np.array(boxes, dtype=float)  # (m, n, 2)
    order = np.argsort(b[:, 0, 0], kind="stable")
    s = b[order]
    ends = np.searchsorted(s[:, 0, 0], s[:, 0, 1], side="left")
    for k in range(len(s)):
        near = s[k + 1:ends[k]]
        if not len(near):
            continue
        meet = np.all(np.maximum(near[:, :, 0], s[k, :, 0])
                      < np.minimum(near[:, :, 1], s[k, :, 1]), axis=1)
        if meet.any():
            i, j = sorted((int(order[k]), int(order[k + 1 + int(np.argmax(meet))])))
            return f"boxes {i} and {j} overlap"
    return None


def grid(lower: Sequence[float], upper: Sequence[float],
         counts: Sequence[int]) -> list[list[tuple[float, float]]]:
    """Sub-boxes of ``[lower, upper]``, ``counts[k]`` per side; neighbours share their
    (double) faces exactly, so they tile the box."""
    edges = []
    for lo, hi, n in zip(lower, upper, counts):
        e = [lo + (hi - lo) * j / n for j in range(n + 1)]
        e[0], e[-1] = lo, hi
        edges.append(e)
    out: list[list[tuple[float, float]]] = [[]]
    for e in edges:
        out = [b + [(e[j], e[j + 1])] for b in out for j in range(len(e) - 1)]
    return out
