"""Where each claim with given functions is decided: here, in worker processes, or on Dask.

Wherever it runs, one claim is :func:`decide_one`: its cached entry (if any) is re-checked
exactly and reused when it holds (:mod:`.cache`); otherwise the claim is solved
(:func:`certify.sos.decide.single.run_single`) and its verdict re-checked by the file verifier's
exact check (:func:`rechecked`).  The parent reads and writes the cache; the workers only
receive an entry with their claim, so a Dask worker needs no access to the cache folder.

Engines (:func:`decide_all`):

* one claim after another in this process (``jobs = 1``);
* a pool of ``jobs`` local processes, forked when that is safe (:mod:`.workers`), each
  given the system, the functions and the settings once (their initializer);
* a Dask cluster (``scheduler``: an address, or a ``distributed.Client``), through the
  one task runner of the sweeps (:func:`certify.orbit.sweep.run_tasks`: chunks, results
  in order).  The system, functions and settings travel once per chunk of claims.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from dataclasses import dataclass, replace
from typing import Any, Callable, Iterable, Iterator, Mapping, Sequence

from ..cache.reuse import miss, revive
from ..cache.store import Lookup
from ..claims.conditions import Condition
from ..hybrid.system import PolySystem
from ..poly.polynomial import Poly
from .single import ConditionResult, Settings, WitnessCache, record, run_single

Functions = Mapping[str, Mapping[str, Poly]]


def rechecked(res: ConditionResult, system: PolySystem, functions: Functions
              ) -> ConditionResult:
    """Belt and braces: every verdict goes through the file verifier's exact check."""
    from ..claims.proofs import recheck_record

    if res.status in ("undecided", "vacuous"):
        return res
    why = recheck_record(dict(res.record), res.condition, system, functions)
    if not why:
        return res
    reason = f"exact re-check failed ({why}); not certified"
    rec = record(res.condition, "undecided", reason, res.cone)
    # a disagreement of certifier and checker is a bug to see again, not a verdict to keep
    return replace(res, status="undecided", reason=reason, record=rec, transient=reason)


def decide_one(system: PolySystem, cond: Condition, given: Functions, st: Settings,
               wcache: WitnessCache, lookup: Lookup = None) -> ConditionResult:
    """``cond``'s cached verdict if it stands the exact re-check, else solved and re-checked."""
    why = ""
    if isinstance(lookup, Mapping):
        hit, why = revive(lookup, cond, system, given, st)
        if hit is not None:
            return hit
    res = rechecked(run_single(system, cond, given, st, wcache), system, given)
    return miss(res, lookup, why)


def decide_all(system: PolySystem, conds: Sequence[Condition], lookups: Sequence[Lookup],
               given: Functions, st: Settings, jobs: int = 1, scheduler: Any = None,
               done: Callable[[int, ConditionResult], None] | None = None
               ) -> list[ConditionResult]:
    """:func:`decide_one` on every claim, in order, on the engine chosen (module docstring).

    ``done(i, result)`` is called in this process as each claim's result arrives: one
    after another here, in claim order from the pool (a result waits for the ones before
    it), all at the end from Dask.
    """
    if scheduler is not None:
        out: Iterable[ConditionResult] = _dask_map(system, conds, lookups, given, st,
                                                   scheduler)
    elif jobs > 1 and len(conds) > 1:
        out = _pool_map(system, conds, lookups, given, st, jobs)
    else:
        wcache: WitnessCache = {}
        out = (decide_one(system, c, given, st, wcache, lk) for c, lk in zip(conds, lookups))
    results = []
    try:
        # the results to their end (not zip with conds, which stops before asking for one
        # more): the pool then shuts down and is joined as a finished pool, not an abandoned one
        for i, r in enumerate(out):
            c = conds[i]
            r = r if r.condition is c else replace(r, condition=c)  # a worker's copy: ours
            if done is not None:
                done(i, r)
            results.append(r)
    finally:  # interrupted: the pool's claims not started are cancelled now
        getattr(out, "close", lambda: None)()
    return results


# -- local processes -----------------------------------------------------------------------------
_WORK: dict[str, Any] = {}


def _init_worker(system: PolySystem, given: Functions, st: Settings) -> None:
    from threadpoolctl import threadpool_limits

    from .workers import worker_started

    worker_started()
    threadpool_limits(1, user_api="blas")  # a forkserver worker does not inherit the limit
    _WORK.update(system=system, given=given, st=st, cache={})


def _work(task: tuple[Condition, Lookup]) -> ConditionResult:
    cond, lookup = task
    return decide_one(_WORK["system"], cond, _WORK["given"], _WORK["st"], _WORK["cache"], lookup)


def _pool_map(system: PolySystem, conds: Sequence[Condition], lookups: Sequence[Lookup],
              given: Functions, st: Settings, jobs: int) -> Iterator[ConditionResult]:
    from .workers import pool_context, worker_pool

    # fork: the workers inherit the imported modules (scipy, clarabel) instead of
    # re-importing them for ~1 s each, but only from a single-threaded process (workers.py)
    ctx = pool_context()
    workers = max(1, min(jobs, len(conds), os.cpu_count() or 1))
    chunk = max(1, len(conds) // (8 * workers))
    # left at its end, the pool is joined; left by an exception (Ctrl-C, SIGTERM, an
    # error, the consumer leaving early) its workers are killed (workers.py)
    with worker_pool(workers, ctx, _init_worker, (system, given, st)) as pool:
        yield from pool.map(_work, list(zip(conds, lookups)), chunksize=chunk)


# -- Dask ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Shared:
    """What every claim of one run needs; the same object in every task, so pickled once
    per chunk.  ``token`` names the run (the worker keeps its witnesses per run)."""

    token: str
    system: PolySystem
    given: Mapping[str, Mapping[str, Poly]]
    st: Settings


_RUNS: dict[str, WitnessCache] = {}  # token -> witnesses found in this worker process
_LIMITED: list[bool] = []


def _dask_claim(task: tuple[_Shared, Condition, Lookup]) -> ConditionResult:
    shared, cond, lookup = task
    if not _LIMITED:  # our matrices are small: one BLAS thread (as the local workers)
        from threadpoolctl import threadpool_limits

        threadpool_limits(1, user_api="blas")
        _LIMITED.append(True)
    if shared.token not in _RUNS:
        while len(_RUNS) >= 4:  # a long-lived worker keeps the latest runs only
            _RUNS.pop(next(iter(_RUNS)))
        _RUNS[shared.token] = {}
    return decide_one(shared.system, cond, shared.given, shared.st, _RUNS[shared.token], lookup)


def _dask_map(system: PolySystem, conds: Sequence[Condition], lookups: Sequence[Lookup],
              given: Functions, st: Settings, scheduler: Any) -> list[ConditionResult]:
    from certify.orbit.sweep import run_tasks

    shared = _Shared(uuid.uuid4().hex, system, {k: dict(v) for k, v in given.items()}, st)
    return run_tasks(_dask_claim, [(shared, c, lk) for c, lk in zip(conds, lookups)],
                     scheduler=scheduler, progress=False, desc="claims")


@contextlib.contextmanager
def dask_client(address: str, workers: int = 2) -> Iterator[Any]:
    """A ``distributed.Client`` for ``address``, or for a fresh ``LocalCluster`` of
    ``workers`` single-threaded processes when ``address`` is ``"local"``; closed (and the
    cluster stopped) on leaving.  ``ValueError`` naming the address if none answers."""
    from distributed import Client, LocalCluster

    cluster = None
    try:
        if address == "local":
            import dask

            # the statistical profiler samples every worker thread each 10 ms: our
            # cluster, so switch it off (a remote cluster's workers are configured there)
            with dask.config.set({"distributed.worker.profile.enabled": False}):
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None)
            client = Client(cluster)
        else:
            client = Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        if cluster is not None:
            cluster.close()
        raise ValueError(f"--scheduler {address!r}: no Dask scheduler answers there ({exc}); "
                         "give a scheduler address (tcp://host:8786) or 'local'") from None
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


__all__ = ["dask_client", "decide_all", "decide_one", "rechecked"]
