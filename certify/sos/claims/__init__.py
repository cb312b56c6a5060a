"""What is claimed, what proves it, and the exact check of a proof.

A :class:`~.conditions.Condition` and its kind (:mod:`.kinds`: positivity, decrease,
jump, leave, bound; each a small registered class with its claim, its identity and its
refutation); the exact check of a record's proof or counterexample (:mod:`.proofs`);
vacuity and the verdict texts (:mod:`.vacuity`); and the re-derivation of the weaker
verdicts, undecided and vacuous, that the verifier and the claim cache share
(:mod:`.rederive`).
"""

__all__: list[str] = []  # its modules are imported by name
