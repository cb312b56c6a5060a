"""Numerical SOS programs: build them, and solve them with floating-point solvers.

:class:`~.program.SOSProgram` holds the unknowns, Gram blocks and coefficient-matching
rows; :mod:`.solvers` chooses how one is solved (Clarabel through its own interface,
:mod:`.clarabel_direct`; SCS's first-order method for large programs,
:mod:`.scs_direct`; cvxpy otherwise), with the symmetry reduction of :mod:`.symmetry`.
A :class:`~.solution.Solution` is a candidate only: nothing here proves anything.
"""

__all__: list[str] = []  # its modules are imported by name
