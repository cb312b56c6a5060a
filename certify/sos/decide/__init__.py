"""Deciding claims: one claim (refute, prove, or leave undecided), and many.

:func:`~.run.decide_conditions` (the entry point: given or searched functions, joint
programs), :func:`~.single.run_single` (one claim with given functions), where claims
run (:mod:`.dispatch`: this process, a pool of workers, or Dask) and the rules for
worker processes (:mod:`.workers`: fork only when safe, none outlives its parent).
"""

__all__: list[str] = []  # its modules are imported by name
