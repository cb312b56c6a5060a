"""Run a list of conditions on a polynomial hybrid system: results as data.

Given Lyapunov functions: each condition is its own small program (a failure stays
local), and a numerical search for an exact counterexample runs first (a refuted
claim needs no solve).  Searched functions (a polynomial template per mode): all the
conditions that mention them form one joint program, certified or not together.

Statuses: ``certified`` (exact identity and exact cone membership proven),
``refuted`` (an exact rational counterexample), ``undecided`` (neither; the reason
says why: infeasible at this degree and cone, inaccurate solve, failed rounding).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from typing import Any, Callable, ContextManager, Mapping, Sequence

import numpy as np

from ..cache.store import ClaimCache
from ..claims.conditions import Condition
from ..exact.gram import check_cone_name
from ..files.schema import FORMAT, STATUSES
from ..hybrid.casadi_poly import NUMBERS
from ..hybrid.system import PolySystem
from ..poly.affine import Affine
from ..poly.polynomial import Poly
from ..solve.program import SOSProgram
from .dispatch import rechecked as _recheck
from .single import (
    Builder,
    ConditionResult,
    Settings,
    Template,
    WitnessCache,
    certified,
    lookup,
    record,
    solve,
)

DEFAULT_EXIT = Template(2, 1)  # the exit function W of a leave condition: a quadratic


@dataclass
class Run:
    """The results of :func:`decide_conditions`, and the certificate they make.

    ``origin`` (see :func:`certify.sos.models.claims.origin`) says which model the system and
    functions were extracted from; without it a certificate can only be checked
    standalone.
    """

    system: PolySystem
    results: list[ConditionResult]
    functions: dict[str, dict[str, Poly]]
    origin: Mapping[str, object] | None = None

    def certificate(self) -> dict[str, object]:
        return {
            "format": FORMAT,
            "numbers": NUMBERS,  # how every number of the model was read
            "origin": None if self.origin is None else dict(self.origin),
            "system": self.system.to_json(),
            "functions": {f: {m: p.to_json() for m, p in per.items()}
                          for f, per in self.functions.items()},
            "conditions": [dict(r.record) for r in self.results],
        }

    def counts(self) -> dict[str, int]:
        return {s: sum(r.status == s for r in self.results) for s in STATUSES}


def decide_conditions(system: PolySystem, conditions: Sequence[Condition],
                      functions: Mapping[str, Mapping[str, Poly]] | None = None,
                      templates: Mapping[str, Template] | None = None, cone: str = "sos",
                      box: np.ndarray | None = None, falsify: bool = True,
                      exit_template: Template = DEFAULT_EXIT, solver: str = "CLARABEL",
                      no_solve: str = "", jobs: int = 1, cache: ClaimCache | None = None,
                      scheduler: Any = None,
                      on_result: Callable[[ConditionResult], None] | None = None) -> Run:
    """Decide each condition: certified (exact proof), refuted (exact counterexample),
    vacuous or undecided (what ``symhop certify`` reports).

    Named for what it does: ``certify`` is the package, the command and (as
    ``certificates``) the report section; :func:`certify` is the deprecated old name.

    Parameters
    ----------
    system : PolySystem
    conditions : sequence of Condition
    functions : mapping name -> mode -> Poly
        Given Lyapunov functions.
    templates : mapping name -> Template
        Searched Lyapunov functions (one polynomial per mode, jointly).
    cone : {"sos", "sdsos", "dsos"}
    box : array (nx, 2), optional
        Where counterexamples and witnesses are searched; default: boxes of growing size
        cut to the bounds the sets imply (:func:`certify.sos.search.falsify.search_boxes`).
    falsify : bool
        Search exact counterexamples for given functions.
    exit_template : Template
        Template of ``W`` for a ``leave`` condition whose function is not given.
    no_solve : str
        If not empty: do not attempt SOS proofs (only exact counterexamples); a condition
        without a counterexample is undecided with this reason.
    jobs : int
        Worker processes for the conditions with given functions (1: this process).
    cache : ClaimCache, optional
        Verdicts of unchanged claims with given functions (:mod:`.cache`): each hit is
        re-checked exactly, a failed one solved again; new verdicts are stored.
    scheduler : str or distributed.Client, optional
        Decide the claims with given functions on this Dask cluster instead (``jobs`` is
        then ignored for them).
    on_result : callable, optional
        Called in this process with each claim with given functions as its verdict
        arrives, cached or solved (a progress bar: ``symhop certify``).
    """
    check_cone_name(cone)
    given = {k: dict(v) for k, v in (functions or {}).items()}
    searched = dict(templates or {})
    for name in searched:
        if name in given:
            raise ValueError(f"function {name!r} is both given and searched")
    if box is not None:
        box = np.asarray(box, float)
        if box.shape != (system.nx, 2):
            raise ValueError(f"box must have shape ({system.nx}, 2), got {box.shape}")
    st = Settings(cone, box, falsify, exit_template, solver, no_solve)
    with single_threaded_blas():
        return _decide(system, conditions, given, searched, st, jobs, cache, scheduler,
                       on_result)


def certify(*args: Any, **kwargs: Any) -> Run:
    """Deprecated name of :func:`decide_conditions` (docs/certify.md showed it); warns."""
    warnings.warn("certify.sos.certify is deprecated: use certify.sos.decide_conditions",
                  DeprecationWarning, stacklevel=2)
    return decide_conditions(*args, **kwargs)


def single_threaded_blas() -> ContextManager[object]:
    """One BLAS thread: our matrices are small, and OpenBLAS threads spinning on them
    cost twice the work (measured: 1.36 -> 0.54 s CPU on 18 hopper claims)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(1, user_api="blas")


def _decide(system: PolySystem, conditions: Sequence[Condition],
            given: dict[str, dict[str, Poly]], searched: dict[str, Template], st: Settings,
            jobs: int, cache: ClaimCache | None = None, scheduler: Any = None,
            on_result: Callable[[ConditionResult], None] | None = None) -> Run:
    joint = [c for c in conditions if c.function in searched]
    single = [c for c in conditions if c.function not in searched]
    results: dict[int, ConditionResult] = {}
    out_functions = {k: dict(v) for k, v in given.items()}
    if joint:
        jres, solved = _joint(system, joint, given, searched, st)
        for c, r in zip(joint, jres):
            results[id(c)] = r
        out_functions.update(solved)
    for c, r in zip(single, run_many(system, single, given, st, jobs, cache, scheduler,
                                     on_result)):
        results[id(c)] = r
    # the single conditions were re-checked where they ran (in the workers, in parallel)
    for c in joint:
        results[id(c)] = _recheck(results[id(c)], system, out_functions)
    return Run(system, [results[id(c)] for c in conditions], out_functions)


def run_many(system: PolySystem, conds: Sequence[Condition],
             given: Mapping[str, Mapping[str, Poly]], st: Settings, jobs: int = 1,
             cache: ClaimCache | None = None, scheduler: Any = None,
             on_result: Callable[[ConditionResult], None] | None = None
             ) -> list[ConditionResult]:
    """Decide each condition (:func:`certify.sos.decide.dispatch.decide_one`); identical programs
    are solved once, unchanged claims come from ``cache`` (re-checked).

    A global positivity claim depends on the polynomial only, not on the mode, so the
    claims with equal polynomials share one result.  With ``jobs > 1`` the distinct
    claims run in a pool of worker processes, with ``scheduler`` on Dask
    (:mod:`.dispatch`).  Solved verdicts are written to ``cache`` by this process, each as
    it arrives, except the transient ones (:func:`certify.sos.cache.reuse.storable`), and
    then given to ``on_result``.
    """
    from ..cache.reuse import storable
    from .dispatch import decide_all

    keys = [_global_key(c, given) for c in conds]
    first: dict[object, int] = {}
    todo: list[int] = []
    for i, k in enumerate(keys):
        if k is None or k not in first:
            todo.append(i)
            if k is not None:
                first[k] = i
    digests = [cache.key(conds[i], system, given, st) for i in todo] if cache else []
    lookups = [cache.load(d) for d in digests] if cache else [None] * len(todo)

    def store(j: int, res: ConditionResult) -> None:  # as soon as it is decided
        if cache is not None and storable(res):
            cache.store(digests[j], res)
        if on_result is not None:
            on_result(res)

    solved = decide_all(system, [conds[i] for i in todo], lookups, given, st, jobs, scheduler,
                        done=store)
    done = dict(zip(todo, solved))
    out = []
    for i, k in enumerate(keys):
        out.append(done[i] if i in done else
                   _recheck(_reuse(done[first[k]], conds[i]), system, given))
    return out


def _global_key(c: Condition, given: Mapping[str, Mapping[str, Poly]]
                ) -> tuple[object, ...] | None:
    """A global positivity claim depends on the polynomial only, not on the mode."""
    if c.kind != "positivity" or c.on_domain or c.valid:
        return None
    poly = given.get(c.function, {}).get(c.mode)
    return None if poly is None else (c.eps, tuple(sorted(poly.terms.items())))


def _reuse(res: ConditionResult, c: Condition) -> ConditionResult:
    rec = dict(res.record)
    rec.update(id=c.id, condition=c.to_json(), claim=c.claim())
    return replace(res, condition=c, time=0.0, record=rec)


def _joint(system: PolySystem, conds: Sequence[Condition],
           given: Mapping[str, Mapping[str, Poly]], searched: Mapping[str, Template],
           st: Settings) -> tuple[list[ConditionResult], dict[str, dict[str, Poly]]]:
    t0 = time.perf_counter()
    cone = st.cone
    prog = SOSProgram(system.nx, cone)
    extra: dict[tuple[str, str], Affine] = {}
    for name, tpl in searched.items():
        shared = prog.free_poly_degree(tpl.degree, tpl.min_degree) if tpl.common else None
        for m in system.modes:
            extra[(name, m.name)] = (shared if shared is not None
                                     else prog.free_poly_degree(tpl.degree, tpl.min_degree))
    builders = [Builder(prog, c, system, lookup(given, extra), f"{i}:{c.id}")
                for i, c in enumerate(conds)]
    sol, ex = solve(prog, st.solver)
    dt = time.perf_counter() - t0
    sv, stx = str(getattr(sol, "solver", "")), str(getattr(sol, "status", ""))
    info = {"name": sv, "status": stx}
    out: list[ConditionResult] = []
    solved: dict[str, dict[str, Poly]] = {}
    if ex.ok:
        for (name, mode), a in extra.items():
            solved.setdefault(name, {})[mode] = a.evaluate(ex.values)
    functions = {**{k: dict(v) for k, v in given.items()}, **solved}
    fn = lookup(functions, {})
    cache: WitnessCache = {}
    for c, b in zip(conds, builders):
        if ex.ok:
            status, reason, rec = certified(c, system, functions, fn, b.proof(ex), cone,
                                            st.box, cache, solver=info)
        else:
            status = "undecided"
            reason = (f"joint program has no {cone.upper()} certificate with these templates "
                      f"(not a refutation): {ex.reason}")
            rec = record(c, status, reason, cone, solver=info)
        out.append(ConditionResult(c, status, reason, cone, sv, stx, dt,
                                   prog.n_gram_variables, rec))
    return out, solved


__all__ = ["ConditionResult", "FORMAT", "Run", "Template", "certify", "decide_conditions",
           "run_many"]
