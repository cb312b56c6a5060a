"""The weaker verdicts derived again: a vacuity re-proven, an undecided one re-searched.

``undecided`` and ``vacuous`` claim nothing, so a file (or a cache entry) could use them to
hide a refutation.  Neither is believed; both are derived again from the claim as it is,
by the one rule that both :mod:`.verify` (every record of a certificate) and
:mod:`.reuse` (every cached entry) apply:

* ``vacuous`` (:func:`vacuity_problem`): the stored proof holds exactly (a vacuous claim
  is a proven one), and its vacuity is derived again: a constant function (exact), or a
  claim set in which the witness search (:func:`certify.sos.search.witnesses.witness`) finds no
  point.  A set with a point makes the claim certified, not vacuous: rejected.  The
  reason text must be the one the data gives.
* ``undecided`` (:func:`undecided_problem`): the seeded, deterministic counterexample
  search that a cold run makes before it ends undecided
  (:func:`certify.sos.decide.single.cold_search`) is made again; a point found rejects the
  verdict (the claim is refuted, not undecided).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping

if TYPE_CHECKING:
    import numpy as np

    from ..decide.single import Settings
    from ..hybrid.system import PolySystem
    from ..poly.polynomial import Poly
    from .conditions import Condition

Functions = Mapping[str, Mapping[str, "Poly"]]


def vacuity_problem(rec: Mapping[str, Any], cond: Condition, system: PolySystem,
                    given: Functions, box: np.ndarray | None) -> tuple[str, bool]:
    """``("", searched)`` if ``rec``'s ``vacuous`` verdict is derived again, else
    ``(why not, searched)``; ``searched``: the witness search was run."""
    from ..search.witnesses import witness
    from .kinds import BadRecord
    from .proofs import check_proof, functions_of
    from .vacuity import constant_reason, witness_reason

    if not isinstance(rec.get("proof"), dict):
        return "its vacuous record has no proof (a vacuous claim is a proven one)", False
    try:
        check_proof(rec, cond, system, given)
        fn = functions_of(rec, cond, given, system.nx)
    except (BadRecord, ValueError, KeyError, TypeError, AttributeError,
            ZeroDivisionError) as exc:
        return f"its vacuous record failed the exact re-check ({exc})", False
    why, searched = constant_reason(cond, system, given), False
    if not why:
        point = witness(cond, system, fn, box, {})
        why, searched = witness_reason(cond, system, fn, point), True
        if not why:
            return ("its proof holds and its claim's set has a point: certified, not "
                    "vacuous", searched)
    if rec.get("reason") != why:
        return f"its vacuous reason is not what the data shows ({why[:60]!r})", searched
    return "", searched


def undecided_problem(cond: Condition, system: PolySystem, given: Functions, st: Settings
                      ) -> tuple[str, bool]:
    """``("", searched)`` if the counterexample search a cold run makes before ``cond``
    ends undecided finds nothing again, else ``(why, searched)``."""
    from ..decide.single import claim_base, cold_search, counterexample

    polish = cold_search(cond, st)
    if not polish:
        return "", False
    try:
        _, _, fn, base = claim_base(system, cond, given, st)
    except ValueError:  # a searched function without a solution: nothing to search with
        return "", False
    cex = counterexample(system, cond, base, fn, st.box, polish)
    if cex is None:
        return "", True
    point = ", ".join(str(v) for v in cex["point"])  # type: ignore[attr-defined]
    return (f"its undecided verdict hides a refutation: the counterexample search finds "
            f"the point ({point})", True)


__all__ = ["undecided_problem", "vacuity_problem"]
