"""The exact check of one claim's record: its proof (Gram matrices, multipliers, the
identity coefficient by coefficient), or its counterexample, in rational arithmetic.

:func:`judge` is what :mod:`.verify` applies to every record of a file, and what the
certifier (:mod:`.run`) applies to each verdict before it reports it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ..exact.gram import CONES, gram_poly, in_cone
from ..hybrid.system import PolySystem
from ..poly.affine import Affine
from ..poly.polynomial import Monomial, Poly, to_fraction
from .conditions import Condition, FunctionOf, base_expression, factors
from .kinds import BadRecord, mode_sets
from .vacuity import certified_reason, constant_reason, refuted_reason, witness_reason


@dataclass(frozen=True)
class Check:
    """The verifier's verdict on one claim: ``verdict`` is what the file proves."""

    id: str
    status: str  # what the file says
    ok: bool
    reason: str
    verdict: str = ""  # certified, refuted, undecided, vacuous ("" when not ok)


# -- proofs --------------------------------------------------------------------------------------
def _matrix(data: object, n: int, what: str) -> list[list[Any]]:
    if not isinstance(data, list) or len(data) != n:
        raise BadRecord(f"{what}: expected {n} rows")
    rows = []
    for i, row in enumerate(data):
        if not isinstance(row, list) or len(row) != n:
            raise BadRecord(f"{what}: row {i} must have {n} entries")
        if not all(isinstance(v, str) for v in row):
            raise BadRecord(f"{what}: entries must be exact 'p/q' strings")
        rows.append([to_fraction(v) for v in row])
    return rows


def _basis(data: object, nvars: int, what: str) -> list[Monomial]:
    if not isinstance(data, list):
        raise BadRecord(f"{what}: basis must be a list")
    out = []
    for m in data:
        if (not isinstance(m, list) or len(m) != nvars
                or not all(isinstance(e, int) and not isinstance(e, bool) and e >= 0
                           for e in m)):
            raise BadRecord(f"{what}: bad basis monomial {m!r}")
        out.append(tuple(m))
    if len(set(out)) != len(out):
        raise BadRecord(f"{what}: repeated basis monomial")
    return out


def _sos_poly(entry: Mapping[str, Any], nvars: int, cone: str, what: str) -> Poly:
    basis = _basis(entry.get("basis"), nvars, what)
    q = _matrix(entry.get("gram"), len(basis), what)
    scaling = entry.get("scaling")
    scale = None if scaling is None else [to_fraction(str(v)) for v in scaling]
    ok, why = in_cone(q, cone, scale)
    if not ok:
        raise BadRecord(f"{what}: Gram matrix not in the {cone.upper()} cone: {why}")
    return gram_poly(basis, q, nvars)


def functions_of(rec: Mapping[str, object], cond: Condition,
                 functions: Mapping[str, Mapping[str, Poly]], nvars: int) -> FunctionOf:
    """The functions a record's proof refers to (a leave proof may carry its own ``W``)."""
    proof = rec.get("proof")
    raw = proof.get("local_functions", {}) if isinstance(proof, dict) else {}
    local = {k: Poly.from_json(nvars, v) for k, v in dict(raw).items()}
    if local and not cond.rule.own_function:
        raise BadRecord("only a leave condition may carry its own function")
    if set(local) - {cond.function}:
        raise BadRecord(f"local functions {sorted(local)} other than {cond.function!r}")

    def fn(name: str, mode: str) -> Affine:
        if name in local and mode == cond.mode:
            return Affine.from_poly(local[name])
        if name not in functions or mode not in functions[name]:
            raise BadRecord(f"function {name!r} has no polynomial for mode {mode!r}")
        return Affine.from_poly(functions[name][mode])
    return fn


def check_proof(rec: Mapping[str, object], cond: Condition, system: PolySystem,
                functions: Mapping[str, Mapping[str, Poly]]) -> None:
    """Raise :class:`BadRecord` unless the stored proof of ``cond`` holds exactly."""
    n = system.nx
    cone = rec.get("cone")
    if cone not in CONES:
        raise BadRecord(f"unknown cone {cone!r}")
    proof = rec.get("proof")
    if not isinstance(proof, dict):
        raise BadRecord("certified without a proof")
    fn = functions_of(rec, cond, functions, n)
    base = base_expression(cond, system, fn).evaluate({})
    slots = factors(cond, system, fn)
    mults = proof.get("multipliers")
    sos = proof.get("sos")
    if base.is_zero() and mults == [] and isinstance(sos, dict) and sos.get("basis") == []:
        return
    if not isinstance(mults, list):
        raise BadRecord("the proof has no multiplier list")
    by_name = {e.get("name"): e for e in mults if isinstance(e, dict)}
    wanted = [slot.name for slot in slots]
    if len(by_name) != len(mults) or set(by_name) != set(wanted):
        raise BadRecord(f"multipliers {sorted(map(str, by_name))} are not the condition's "
                   f"{sorted(wanted)}")
    expr = base
    for slot in slots:  # matched by name: their order in the file carries no meaning
        entry = by_name[slot.name]
        if entry.get("kind") != slot.kind:
            raise BadRecord(f"multiplier {slot.name!r} must be of kind {slot.kind!r}")
        if slot.kind == "sos":
            m = _sos_poly(entry, n, str(cone), f"multiplier {slot.name}")
        else:
            m = Poly.from_json(n, entry.get("poly", []))
        expr = expr - m * slot.times
    if not isinstance(sos, dict):
        raise BadRecord("no main SOS block")
    s = _sos_poly(sos, n, str(cone), "main Gram matrix")
    if s != expr:
        diff = expr - s
        mono = diff.support()[0]
        raise BadRecord(f"identity fails: coefficient of monomial {mono} differs by "
                   f"{diff.coeff(mono)}")


def check_counterexample(rec: Mapping[str, object], cond: Condition, system: PolySystem,
                         functions: Mapping[str, Mapping[str, Poly]]) -> None:
    cex = rec.get("counterexample")
    if not isinstance(cex, dict):
        raise BadRecord("refuted without a counterexample")
    pt = [to_fraction(str(v)) for v in cex.get("point", [])]
    if len(pt) != system.nx:
        raise BadRecord(f"counterexample has {len(pt)} coordinates, expected {system.nx}")
    system.mode(cond.mode)
    for slot in mode_sets(cond, system):
        if slot.times.evaluate(pt) < 0:
            name = slot.name.split(":", 1)[1]
            raise BadRecord(f"counterexample is outside the set ({name} < 0)")
    cond.rule.check_refutation(cond, cex, pt, system, functions_of({}, cond, functions, system.nx))


def check_references(cond: Condition, system: PolySystem) -> None:
    """The names a condition uses exist, and a bound's polynomial is the named constraint."""
    cond.rule.check_references(cond, system)


def judge(rec: Mapping[str, Any], cond: Condition, system: PolySystem,
          functions: Mapping[str, Mapping[str, Poly]]) -> Check:
    """Check one record whose schema and references are valid; never raises."""
    cid, status = str(rec["id"]), str(rec["status"])
    try:
        if status == "certified":
            check_proof(rec, cond, system, functions)
            fn = functions_of(rec, cond, functions, system.nx)
            raw = rec.get("witness")
            point = None if raw is None else [to_fraction(v) for v in raw]
            why = (constant_reason(cond, system, functions)
                   or witness_reason(cond, system, fn, point))
            if why:
                raise BadRecord(f"claimed certified, but {why}")
            _same_text(rec, certified_reason(rec["proof"]))
            return Check(cid, status, True, "proven", "certified")
        if status == "refuted":
            check_counterexample(rec, cond, system, functions)
            _same_text(rec, refuted_reason(cond, rec["counterexample"], system.state_names))
            return Check(cid, status, True, "counterexample checked", "refuted")
        # the reason of an undecided claim cannot be regenerated from the data, so it is
        # not repeated: a forged text must not reach the verdict as if it said something
        return Check(cid, status, True, "nothing claimed (the file's reason text is not "
                     "checked, so not shown)", status)
    except (BadRecord, ValueError, KeyError, TypeError, AttributeError, ZeroDivisionError) as exc:
        return Check(cid, status, False, str(exc))


def _same_text(rec: Mapping[str, Any], expected: str) -> None:
    if rec["reason"] != expected:
        raise BadRecord(f"reason text {rec['reason'][:60]!r} is not what the data shows "
                   f"({expected[:60]!r})")


def recheck_record(rec: Mapping[str, object], cond: Condition, system: PolySystem,
                   functions: Mapping[str, Mapping[str, Poly]]) -> str:
    """The verifier's verdict on one in-memory record: ``""`` if it holds, else why not."""
    check = judge(rec, cond, system, functions)
    return "" if check.ok else check.reason
