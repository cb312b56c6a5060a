"""One condition with given functions: refute, prove, or leave undecided; records as data.

The order is chosen for speed without losing anything: a cheap sampling pass for an
exact counterexample first (most false claims fall here), then the SOS program (most
true claims end here), and only then the expensive polished search (SLSQP from many
starts), which a true claim would otherwise always pay for in full.  A ``leave``
condition searches its own ``W`` first (cheap) and its refuting equilibrium last.

Every certified verdict must also show that it is not vacuous (:mod:`.vacuity`):
a non-constant function and a rational witness point of the claim's set.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Callable, Mapping

import numpy as np

from symhop.verdict import Verdict

from ..claims.conditions import Condition, Factor, FunctionOf, base_expression, factors
from ..claims.vacuity import (
    IDENTICALLY_ZERO,
    certified_reason,
    constant_reason,
    refuted_reason,
    witness_reason,
)
from ..exact.face_rounding import exact_rounding
from ..exact.rounding import ExactSolution, exact_solution
from ..hybrid.system import PolySystem
from ..poly.affine import Affine
from ..poly.polynomial import Poly
from ..search.witnesses import WitnessCache, remember, witness
from ..solve import scs_direct
from ..solve.program import SOSProgram
from ..solve.solution import CLEAN, Solution
from ..solve.solvers import solve as solve_program


@dataclass(frozen=True)
class Template:
    """A searched polynomial: all monomials of degree in ``[min_degree, degree]``.

    ``common=True``: one polynomial shared by every mode (a common Lyapunov function).
    """

    degree: int
    min_degree: int = 0
    common: bool = False


#: the certificate's status words, in the one Verdict vocabulary (:mod:`symhop.verdict`)
VERDICTS: dict[str, Verdict] = {"certified": Verdict.HOLDS, "refuted": Verdict.FAILS,
                                "undecided": Verdict.UNDECIDED, "vacuous": Verdict.VACUOUS}


@dataclass(frozen=True)
class ConditionResult:
    """The verdict on one condition, with what backs it (``status`` is the JSON word)."""

    condition: Condition
    status: str
    reason: str
    cone: str
    solver: str = ""
    solver_status: str = ""
    time: float = 0.0
    n_gram: int = 0
    record: Mapping[str, object] = field(default_factory=dict, compare=False)
    #: what the claim cache did (:mod:`.cache`): "" (no cache), "hit" (re-checked
    #: exactly), "hit: re-searched" (undecided or vacuous: its search repeated), "miss",
    #: or "rejected: why; solved again"
    cache: str = field(default="", compare=False)
    #: why this verdict is a fact about this run, not about the claim ("" if it is not):
    #: an undecided verdict after a solver exception, iteration limit or numerical
    #: breakdown, which another run may decide; such a verdict is never cached
    transient: str = field(default="", compare=False)

    @property
    def verdict(self) -> Verdict:
        """``status`` as a :class:`symhop.verdict.Verdict`."""
        return VERDICTS[self.status]

    @property
    def passed(self) -> bool:
        return self.verdict.passed

    @property
    def margin(self) -> str:
        c = self.condition
        return f"rate={c.rate}, eps={c.eps}"

    def summary(self) -> dict[str, object]:
        c = self.condition
        return {"id": c.id, "condition": c.kind, "function": c.function, "mode": c.mode,
                "guard": c.guard, "cone": self.cone, "status": self.status,
                "passed": self.passed, "reason": self.reason, "solver": self.solver,
                "solver_status": self.solver_status, "margin": self.margin,
                "time": round(self.time, 4), "gram_variables": self.n_gram,
                "claim": c.claim(), "cache": self.cache}


def structural_degree(a: Affine) -> int:
    return max((sum(m) for m in a.terms), default=-1)


def _gram_json(q: list[list[Fraction]]) -> list[list[str]]:
    return [[str(v) for v in row] for row in q]


class Builder:
    """Adds one condition's identity to a program and reads its proof back."""

    def __init__(self, prog: SOSProgram, cond: Condition, system: PolySystem,
                 fn: FunctionOf, tag: str) -> None:
        self.cond, self.tag = cond, tag
        self.base = base_expression(cond, system, fn)
        self.slots: list[tuple[Factor, str, Any]] = []
        facs = factors(cond, system, fn)
        top = max([structural_degree(self.base)] + [f.times.degree() for f in facs])
        top += top % 2
        expr = self.base
        for fac in facs:
            deg = top - fac.times.degree()
            if fac.kind == "sos":
                deg -= deg % 2
                if deg < 0:
                    self.slots.append((fac, "", None))
                    continue
                mult, block = prog.sos_poly_degree(deg, f"{tag}/{fac.name}")
                self.slots.append((fac, block.name, block))
            else:
                if deg < 0:
                    self.slots.append((fac, "", None))
                    continue
                mult = prog.free_poly_degree(deg)
                self.slots.append((fac, "", mult))
            expr = expr - mult.times(fac.times)
        self.identity = prog.add_sos(expr, f"{tag}/sos")

    def proof(self, ex: ExactSolution) -> dict[str, object]:
        mults = []
        for fac, bname, obj in self.slots:
            entry: dict[str, object] = {"name": fac.name, "kind": fac.kind}
            if fac.kind == "sos":
                block = obj
                entry["basis"] = [list(m) for m in block.basis] if block is not None else []
                entry["gram"] = _gram_json(ex.grams[bname]) if block is not None else []
                if bname in ex.scalings:
                    entry["scaling"] = [str(v) for v in ex.scalings[bname]]
            else:
                poly = obj.evaluate(ex.values) if isinstance(obj, Affine) else None
                entry["poly"] = poly.to_json() if poly is not None else []
            mults.append(entry)
        b = self.identity.block
        sos: dict[str, object] = {"basis": [list(m) for m in ex.bases.get(b.name, b.basis)],
                                  "gram": _gram_json(ex.grams[b.name])}
        if b.name in ex.scalings:
            sos["scaling"] = [str(v) for v in ex.scalings[b.name]]
        return {"multipliers": mults, "sos": sos}


def record(cond: Condition, status: str, reason: str, cone: str, **extra: object
           ) -> dict[str, object]:
    """The certificate record of one verdict (``extra``: proof, counterexample, witness,
    solver; ``None`` values are left out)."""
    rec: dict[str, object] = {"id": cond.id, "condition": cond.to_json(), "claim": cond.claim(),
                              "status": status, "reason": reason, "cone": cone}
    rec.update({k: v for k, v in extra.items() if v is not None})
    return rec


def solve(prog: SOSProgram, solver: str, slow: bool | str = True,
          failures: list[str] | None = None) -> tuple[object, ExactSolution]:
    """Solve and round, trying the attempts of :data:`ATTEMPTS` until one rounds exactly.

    Every point a solver returns, an ``optimal_inaccurate`` one too, is a candidate for
    the exact rounding: the exact check decides, not the solver's status (Clarabel's
    "almost solved" points of the hopper's positivity claims round fine, and waiting
    for SCS instead cost ~2 s each).  A clean ``infeasible`` without margin ends the
    search: no certificate of this degree and cone exists.  Each attempt that did not end
    cleanly (an exception, an iteration limit, a numerical breakdown: not
    :data:`~certify.sos.solve.solution.CLEAN`) is appended to ``failures``, in words.
    """
    def attempt(sol: Solution) -> Solution:
        if failures is not None and sol.status not in CLEAN:
            failures.append(f"{sol.solver}: {sol.status} {sol.message}".strip())
        return sol

    if solver == "CLARABEL" and slow != "only" and scs_direct.applies(prog):
        sol = attempt(scs_direct.solve(prog))  # a large program: first order first
        if sol.values is not None:
            ex = exact_solution(prog, sol.values, scs_direct.DENOMINATORS)
            if ex.ok:
                return sol, ex
    margin = prog.margin
    last: tuple[object, ExactSolution] | None = None
    try:
        for name, with_margin in _attempts(solver, slow):
            prog.margin = margin if with_margin else 0.0
            sol = attempt(solve_program(prog, name, fallback=False))
            ex = (exact_rounding(prog, sol.values) if sol.values is not None else
                  ExactSolution(False, f"solver status {sol.status} {sol.message}".strip()))
            if ex.ok:
                return sol, ex
            if last is None or sol.values is not None:
                last = (sol, ex)
            if sol.status == "infeasible" and not with_margin:
                break
    finally:
        prog.margin = margin
    assert last is not None  # at least one attempt ran
    return last


def _attempts(solver: str, slow: bool | str) -> list[tuple[str, bool]]:
    """(solver, with interior margin) in order: the margin keeps a rounded matrix inside
    the cone; without it, boundary solutions are reachable; SCS last (slow, rarely needed;
    ``slow=False`` leaves it out, ``slow="only"`` runs only it)."""
    out = [(solver, True), (solver, False)]
    scs = [("SCS", True)] if solver != "SCS" else []
    return scs if slow == "only" else out + (scs if slow else [])


#: SLSQP starts of the full counterexample search, and of the quick pass before a solve
FULL_POLISH = 6
QUICK_POLISH = 2
NO_SOLVE_POLISH = 6  # the bounds no SOS program is tried for (3 lost one refutation)

def certified(cond: Condition, system: PolySystem, functions: Mapping[str, Mapping[str, Poly]],
              fn: FunctionOf, proof: dict[str, object], cone: str, box: np.ndarray | None,
              cache: WitnessCache, **extra: object) -> tuple[str, str, dict[str, object]]:
    """``(status, reason, record)`` of a proven identity: certified, or vacuous and why."""
    point = witness(cond, system, fn, box, cache)
    why = constant_reason(cond, system, functions) or witness_reason(cond, system, fn, point)
    status, reason = ("vacuous", why) if why else ("certified", certified_reason(proof))
    wit = None if point is None else [str(v) for v in point]
    return status, reason, record(cond, status, reason, cone, proof=proof, witness=wit, **extra)


def lookup(given: Mapping[str, Mapping[str, Poly]], extra: Mapping[tuple[str, str], Affine]
           ) -> FunctionOf:
    """``(name, mode) -> V`` from given polynomials, ``extra`` (unknowns) taking precedence."""
    def fn(name: str, mode: str) -> Affine:
        if (name, mode) in extra:
            return extra[(name, mode)]
        if name not in given or mode not in given[name]:
            raise ValueError(f"no function {name!r} for mode {mode!r}")
        return Affine.from_poly(given[name][mode])
    return fn


@dataclass(frozen=True)
class Settings:
    """How single conditions are run (picklable: it travels to worker processes)."""

    cone: str = "sos"
    box: np.ndarray | None = None
    falsify: bool = True
    exit_template: Template = Template(2, 1)  # noqa: RUF009 - frozen, shared safely
    solver: str = "CLARABEL"
    no_solve: str = ""


def cold_search(cond: Condition, st: Settings) -> int:
    """SLSQP starts of the widest (deterministic) counterexample search :func:`run_single`
    makes before ``cond`` ends undecided, 0 if none: the full one after a failed solve
    (its seeded samples and starts cover the quick pass's: ``QUICK_POLISH <=
    FULL_POLISH``), or the only one without a solve.  Repeated by :mod:`.reuse`."""
    if not st.falsify:
        return 0
    if st.no_solve:
        return NO_SOLVE_POLISH if cond.rule.falsify_first else 0
    return FULL_POLISH


def claim_base(system: PolySystem, cond: Condition, given: Mapping[str, Mapping[str, Poly]],
               st: Settings) -> tuple[SOSProgram, Affine | None, FunctionOf, Affine]:
    """The program a claim starts from, its own ``W`` (unknown; ``None`` unless a leave
    claim without a given one), the functions it reads and its base expression."""
    prog = SOSProgram(system.nx, st.cone)
    own = None
    if cond.rule.own_function and (cond.function not in given
                                   or cond.mode not in given[cond.function]):
        own = prog.free_poly_degree(st.exit_template.degree, st.exit_template.min_degree)
    fn = lookup(given, {} if own is None else {(cond.function, cond.mode): own})
    return prog, own, fn, base_expression(cond, system, fn)


def run_single(system: PolySystem, cond: Condition, given: Mapping[str, Mapping[str, Poly]],
               st: Settings, cache: WitnessCache | None = None) -> ConditionResult:
    """Refute, prove or leave undecided one condition with given functions."""
    t0 = time.perf_counter()
    cache = {} if cache is None else cache
    cone = st.cone
    prog, own, fn, base = claim_base(system, cond, given, st)

    failures: list[str] = []  # solves that did not end cleanly: an undecided is transient

    def done(status: str, reason: str, rec: dict[str, object], solver: str = "",
             solver_status: str = "", n_gram: int = 0) -> ConditionResult:
        transient = "; ".join(failures) if status == "undecided" else ""
        return ConditionResult(cond, status, reason, cone, solver, solver_status,
                               time.perf_counter() - t0, n_gram, rec, transient=transient)

    if not base.variables() and not base.terms:
        proof: dict[str, object] = {"multipliers": [], "sos": {"basis": [], "gram": []}}
        status, reason, rec = certified(cond, system, given, fn, proof, cone, st.box, cache)
        return done(status, reason, rec, "", "exact")
    refute: Callable[[int], ConditionResult | None] = lambda polish: _refute(  # noqa: E731
        system, cond, base, fn, st.box, cone, polish, done, cache)
    if st.falsify and cond.rule.falsify_first:
        hit = refute(NO_SOLVE_POLISH if st.no_solve else QUICK_POLISH)
        if hit is not None:
            return hit
    if st.no_solve:
        return done("undecided", st.no_solve, record(cond, "undecided", st.no_solve, cone),
                    "", "not attempted")
    builder = Builder(prog, cond, system, fn, cond.id)
    sol, ex = solve(prog, st.solver, slow=False, failures=failures)
    if not ex.ok and st.falsify:  # the polished search before the slow solver
        hit = refute(FULL_POLISH)
        if hit is not None:
            return hit
    if not ex.ok and str(getattr(sol, "status", "")) != "infeasible":
        sol2, ex2 = solve(prog, st.solver, slow="only", failures=failures)
        if ex2.ok or getattr(sol, "values", None) is None:
            sol, ex = sol2, ex2
    st_text, sv = str(getattr(sol, "status", "")), str(getattr(sol, "solver", ""))
    info = {"name": sv, "status": st_text}
    if ex.ok:
        proof = builder.proof(ex)
        if own is not None:
            w = own.evaluate(ex.values)
            proof["local_functions"] = {cond.function: w.to_json()}
            fn = lookup(given, {(cond.function, cond.mode): Affine.from_poly(w)})
        status, reason, rec = certified(cond, system, given, fn, proof, cone, st.box, cache,
                                        solver=info)
        return done(status, reason, rec, sv, st_text, prog.n_gram_variables)
    reason = f"no {cone.upper()} certificate of this degree: {ex.reason}"
    return done("undecided", reason, record(cond, "undecided", reason, cone, solver=info), sv,
                st_text, prog.n_gram_variables)


def _refute(system: PolySystem, cond: Condition, base: Affine, fn: FunctionOf,
            box: np.ndarray | None, cone: str, polish: int,
            done: Callable[..., ConditionResult], cache: WitnessCache
            ) -> ConditionResult | None:
    cex = counterexample(system, cond, base, fn, box, polish)
    if cex is None:
        return None
    # a point of the mode's sets: a seed for the witnesses of its other claims
    remember(cache, cond.mode, [Fraction(v) for v in cex["point"]])  # type: ignore[attr-defined]
    reason = refuted_reason(cond, cex, system.state_names)
    return done("refuted", reason, record(cond, "refuted", reason, cone, counterexample=cex),
                "", "exact")


def counterexample(system: PolySystem, cond: Condition, base: Affine, fn: FunctionOf,
                   box: np.ndarray | None, polish: int = FULL_POLISH
                   ) -> dict[str, object] | None:
    """An exact counterexample record (``kind``, ``point``, ``value``), or ``None`` (the
    condition's kind searches it: a point, or an equilibrium for ``leave``)."""
    return cond.rule.refute(cond, system, base, fn, box, polish)


__all__ = ["Builder", "ConditionResult", "IDENTICALLY_ZERO", "Settings", "Template",
           "certified", "counterexample", "lookup", "record", "run_single", "solve"]
