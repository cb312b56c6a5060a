"""Exact counterexamples and witness points, found numerically and checked exactly.

:mod:`.falsify` searches a rational point where a claim fails (or an equilibrium that
refutes a ``leave`` claim); :mod:`.witnesses` a rational point of a claim's set (the
proof that a certified claim is not vacuous).  A numerical search only proposes; each
point is accepted by exact rational arithmetic.
"""

__all__: list[str] = []  # its modules are imported by name
