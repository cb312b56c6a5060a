"""Whether a cached verdict may be reused: never believed, each one re-derived.

A cache entry (:mod:`.cache`) is data anyone can edit.  It is reused only as far as it can
be derived again from the claim as it is now, more cheaply than solving:

* ``certified`` / ``refuted``: its proof (Gram matrices, multipliers, witness) or its
  counterexample passes the exact check of ``symhop verify``
  (:func:`certify.sos.claims.proofs.recheck_record`);
* ``vacuous`` / ``undecided``: derived again by the rule ``symhop verify`` applies too
  (:mod:`.rederive`): a vacuous entry's proof checked exactly and its vacuity derived
  again (an entry whose set has a point is certified, not vacuous, and is solved
  again); an undecided entry's counterexample search repeated (a point found rejects
  it: the claim is solved again, and refuted).  An undecided entry that
  records a solve which did not end cleanly (an exception, a limit) is rejected too: such
  verdicts are never stored (:attr:`ConditionResult.transient`), so it is forged or old.

So a cached entry can never make a claim certified or refuted that a cold run would
not: what it brings is checked exactly, and what it hides is searched for again.  What
was done is the result's ``cache`` word: ``"hit"`` (re-checked exactly), ``"hit:
re-searched"`` (a search repeated: undecided, or vacuous for want of a witness).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import TYPE_CHECKING, Any, Mapping

from ..files.schema import RECORD, STATUSES, Context
from ..poly.polynomial import Poly
from ..solve.solution import CLEAN

if TYPE_CHECKING:
    from ..claims.conditions import Condition
    from ..decide.single import ConditionResult, Settings
    from ..hybrid.system import PolySystem
    from .store import Lookup

Functions = Mapping[str, Mapping[str, Poly]]
#: the cache word of a hit whose reuse repeated a numerical search
RESEARCHED = "hit: re-searched"
#: solver words of an undecided verdict that may be stored (besides CLEAN statuses)
STORABLE_WORDS = frozenset({"", "not attempted", "exact"})


def revive(entry: Mapping[str, Any], cond: Condition, system: PolySystem, given: Functions,
           st: Settings) -> tuple[ConditionResult | None, str]:
    """The cached verdict of ``cond`` if it is derived again (module docstring), else
    ``(None, why)``."""
    from ..decide.single import ConditionResult

    t0 = time.perf_counter()
    rec, status = entry.get("record"), entry.get("status")
    if not isinstance(rec, dict) or status not in STATUSES or rec.get("status") != status:
        return None, "its record is malformed"
    ctx = Context(nvars=system.nx)
    RECORD(rec, "record", ctx)
    if ctx.errors:
        return None, f"its record breaks the certificate schema ({ctx.errors[0]})"
    if (rec["condition"] != cond.to_json() or rec["id"] != cond.id
            or rec["claim"] != cond.claim() or rec["cone"] != st.cone):
        return None, "its record is about another claim"
    words = [entry.get("solver", ""), entry.get("solver_status", "")]
    if not all(isinstance(w, str) for w in words):
        return None, "its solver words are malformed"
    checks = {"certified": _exact, "refuted": _exact, "vacuous": _vacuous,
              "undecided": _undecided}
    why, rec, word = checks[str(status)](rec, cond, system, given, st, words[1])
    if why:
        return None, why
    n_gram = entry.get("n_gram", 0)
    res = ConditionResult(cond, str(status), str(rec["reason"]), st.cone, words[0], words[1],
                          time.perf_counter() - t0,
                          n_gram if type(n_gram) is int else 0, rec, cache=word)
    return res, ""


#: a check of one status: (why it fails or "", the record to reuse, the cache word)
Checked = tuple[str, dict[str, Any], str]


def _exact(rec: dict[str, Any], cond: Condition, system: PolySystem, given: Functions,
           st: Settings, solver_status: str) -> Checked:
    from ..claims.proofs import recheck_record

    why = recheck_record(rec, cond, system, given)
    return (f"its {rec['status']} record failed the exact re-check ({why})" if why else "",
            rec, "hit")


def _vacuous(rec: dict[str, Any], cond: Condition, system: PolySystem, given: Functions,
             st: Settings, solver_status: str) -> Checked:
    """The proof holds exactly, and the claim says nothing: derived again, not read."""
    from ..claims.rederive import vacuity_problem

    why, searched = vacuity_problem(rec, cond, system, given, st.box)
    return why, rec, "" if why else (RESEARCHED if searched else "hit")


def _undecided(rec: dict[str, Any], cond: Condition, system: PolySystem, given: Functions,
               st: Settings, solver_status: str) -> Checked:
    """Nothing claimed; the search that would refute it is made again."""
    from ..claims.rederive import undecided_problem
    from ..decide.single import record

    if solver_status not in CLEAN | STORABLE_WORDS:
        return (f"its undecided verdict records a solve that did not end cleanly "
                f"({solver_status!r}): never stored, so forged or stale", rec, "")
    why, searched = undecided_problem(cond, system, given, st)
    if why:
        return why, rec, ""
    solver = rec.get("solver")  # keep only its words: nothing else is claimed
    return "", record(cond, "undecided", rec["reason"], st.cone, solver=solver), (
        RESEARCHED if searched else "hit")


def storable(res: ConditionResult) -> bool:
    """Whether ``res`` (just solved) may be cached: not a hit already, and a fact about the
    claim, not about this run (:attr:`ConditionResult.transient`)."""
    return not res.cache.startswith("hit") and not res.transient


def miss(res: ConditionResult, lookup: Lookup, why: str = "") -> ConditionResult:
    """``res`` (just solved) marked with what the cache had for it."""
    if lookup is None:
        return res
    if why:
        return replace(res, cache=f"rejected: {why}; solved again")
    return replace(res, cache="miss" if lookup == "absent" else f"rejected: {lookup}; solved "
                   "again")


__all__ = ["RESEARCHED", "miss", "revive", "storable"]
