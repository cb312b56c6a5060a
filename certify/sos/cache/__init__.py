"""The claim cache: verdicts kept across runs, and never trusted.

One file per claim, keyed by a digest of everything its verdict depends on
(:mod:`.store`); an entry is reused only as far as it is derived again (:mod:`.reuse`):
proofs re-checked exactly, weaker verdicts re-derived as ``symhop verify`` does.
"""

__all__: list[str] = []  # its modules are imported by name
