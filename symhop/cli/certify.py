"""``symhop certify``: the paper's Lyapunov claims on the hopper, or the energy claims of a
polynomial zoo model (``--model``), proven or refuted exactly."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from typing import TYPE_CHECKING, Callable, Iterator, Sequence

from .common import (
    add_model_options,
    at_least,
    check_outputs,
    model_from_args,
    positive_fraction,
)

if TYPE_CHECKING:
    from fractions import Fraction

    from certify.sos.cache.store import ClaimCache
    from certify.sos.decide.run import Run
    from certify.sos.decide.single import ConditionResult

HELP = "certify V1/V2 decrease, lift-off and bounds per mode (exact SOS)"
#: what --help says of the command (argparse refills the lines)
DESCRIPTION = """
For every contact mode and psi branch of the hopper: positivity and decrease of the paper's
V1 and V2, non-increase across guards, whether the mode is left in finite time, and the
constraint bounds on a V2 sublevel set.  Each claim is certified (exact SOS proof), refuted
(exact counterexample) or undecided.  With --model a polynomial zoo model (bouncing_ball):
its mode energies are >= 0 on the domains, never grow along the flow and never grow across
a reset on the guard set (g = 0 in the source mode's domain; this set also holds states
where the guard is not falling, so a jump refuted there shows a state on the surface, not
necessarily an event that happens)."""


def register(sub: argparse._SubParsersAction) -> None:
    import os

    if "numpy" not in sys.modules:
        # before the model options import numpy: OpenBLAS without its thread pool (the
        # claims' matrices are small, BLAS is held to one thread anyway), so that this
        # process has one thread and may fork its --jobs workers (certify/sos/decide/workers.py)
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    p = sub.add_parser("certify", help=HELP, description=DESCRIPTION)
    add_model_options(p, hopper_controller="paper")
    p.add_argument("--cone", choices=("sos", "sdsos", "dsos"), default="sos",
                   help="Gram-matrix cone: SDP, SOCP or LP (default sos)")
    p.add_argument("--level", metavar="P/Q", type=positive_fraction, default=None,
                   help="V2 sublevel of the bound checks, > 0 (default (g/2)^2/2)")
    p.add_argument("--mode", action="append", default=None, metavar="NAME",
                   help="certify only this mode (repeatable), e.g. 'l1+l2+r1+r2|energy-'")
    p.add_argument("--jobs", type=at_least(0), default=None, metavar="N",
                   help="worker processes for the extraction and the claims (default 2, or "
                   "1 on one available core; 1: none; 0: one per available core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="decide the claims on this Dask scheduler, or 'local' for a local "
                   "Dask cluster of --jobs processes (default: local worker processes)")
    p.add_argument("--cache-dir", metavar="DIR", default=None,
                   help="where verdicts of unchanged claims are kept across runs; each one "
                   "is re-checked exactly before it is reused (default $SYMHOP_SOS_CACHE, "
                   "else sos/ in symhop's cache folder)")
    p.add_argument("--no-cache", action="store_true",
                   help="decide every claim afresh, and store nothing")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="CERT.json", help="write the certificate file")
    p.set_defaults(func=run)


def available_cores() -> int:
    """Cores this process may run on (the affinity mask, not the machine's count)."""
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


COLUMNS = ("positivity V1", "decrease V1", "positivity V2", "decrease V2", "jump V1", "jump V2",
           "mode left")


def columns(table: dict[str, dict[str, str]]) -> tuple[str, ...]:
    """The paper's :data:`COLUMNS`, or the claims a law names for itself (``symhop-poly``:
    ``E``, ``V1``, ``V2H``), in the order they first appear."""
    seen = [key for row in table.values() for key in row if key != "bounds"]
    if set(seen) <= set(COLUMNS):
        return COLUMNS
    kinds = ("positivity", "decrease", "jump", "mode left")
    return tuple(sorted(dict.fromkeys(seen), key=lambda k: kinds.index(
        next(kd for kd in kinds if k.startswith(kd)))))


def claim_cache(args: argparse.Namespace) -> "ClaimCache | None":
    """The cache of ``--cache-dir`` (default folder otherwise), or none with ``--no-cache``.

    A ``--cache-dir`` that cannot be used is bad input (exit 2); a default folder that
    cannot be created (a read-only home) only loses the cache, said on stderr."""
    from certify.sos.cache.store import ClaimCache

    if args.no_cache:
        if args.cache_dir is not None:
            raise ValueError("--cache-dir and --no-cache contradict each other: give one")
        return None
    if args.cache_dir is not None and not args.cache_dir.strip():
        raise ValueError("--cache-dir: an empty folder name; give a folder (DIR), or "
                         "--no-cache for none")
    try:
        return ClaimCache.open(args.cache_dir)
    except OSError as exc:
        if args.cache_dir is not None:
            raise ValueError(f"--cache-dir: {exc}") from None
        print(f"symhop certify: no claim cache this run ({exc}); --cache-dir DIR chooses "
              "another folder, --no-cache silences this", file=sys.stderr)
        return None


def cache_counts(results: "Sequence[ConditionResult]") -> dict[str, int]:
    """How many claims the cache gave (``rechecked`` exactly, ``researched``: a search
    repeated) and how many were solved (``decided``; ``rejected``: an entry was there but
    did not hold; ``not_stored``: transient, never cached)."""
    from certify.sos.cache.reuse import RESEARCHED

    rechecked = sum(r.cache == "hit" for r in results)
    researched = sum(r.cache == RESEARCHED for r in results)
    return {"reused": rechecked + researched, "rechecked": rechecked,
            "researched": researched, "decided": len(results) - rechecked - researched,
            "rejected": sum(r.cache.startswith("rejected") for r in results),
            "not_stored": sum(bool(r.transient) for r in results)}


def cache_summary(results: "Sequence[ConditionResult]", cache: "ClaimCache | None"
                  ) -> dict[str, object] | None:
    """What the cache did, as data (``--json``); ``None`` without a cache."""
    if cache is None:
        return None
    return {"directory": str(cache.directory), **cache_counts(results),
            "notes": list(cache.notes)}


def cache_line(results: "Sequence[ConditionResult]", cache: "ClaimCache | None") -> list[str]:
    """What the cache did, in words (empty without a cache)."""
    from certify.sos.cache.reuse import RESEARCHED

    if cache is None:
        return []
    n = cache_counts(results)
    what = ("undecided" if all(r.status == "undecided" for r in results
                               if r.cache == RESEARCHED) else "undecided or vacuous")
    out = [f"cache {cache.directory}: {n['rechecked']} claims re-checked exactly, "
           f"{n['researched']} {what} re-searched, {n['decided']} solved "
           f"({n['rejected']} of them had an entry that was rejected)"]
    if n["not_stored"]:
        out[0] += (f"; {n['not_stored']} not stored (a solver failed or stopped at a "
                   "limit: another run may decide them)")
    rejected = [r for r in results if r.cache.startswith("rejected")]
    out += [f"  {r.condition.id}: cache {r.cache}" for r in rejected[:20]]
    return out + [f"  {note}" for note in cache.notes[:20]]


def deliver(args: argparse.Namespace, run: "Run", summary: dict[str, object],
            cache: "ClaimCache | None") -> bool:
    """Write ``--out``; with ``--json`` print ``summary`` and the cache's, and say so
    (``True``: nothing else is printed)."""
    from certify.sos.files.certificate import write_certificate

    if args.out:
        write_certificate(run.certificate(), args.out)
    if not args.json:
        return False
    json.dump({**summary, "cache": cache_summary(run.results, cache)}, sys.stdout)
    sys.stdout.write("\n")
    return True


def closing_lines(args: argparse.Namespace, run: "Run", cache: "ClaimCache | None") -> int:
    """The cache's lines and where the certificate went, after the table; exit code 0."""
    for line in cache_line(run.results, cache):
        print(line)
    from certify.sos.hybrid.casadi_poly import NUMBERS_READING

    print(NUMBERS_READING)
    if args.out:
        from certify.sos.models.claims import outside_registry

        trust = " --trust-model" if run.origin and outside_registry(run.origin) else ""
        print(f"\ncertificate written to {args.out} (check it with `symhop verify{trust} "
              f"{args.out}`)")
    return 0


@contextlib.contextmanager
def claims_bar() -> "Iterator[Callable[[ConditionResult], None]]":
    """A count of the claims decided, cached or solved, at a terminal (:func:`symhop.
    progress.bar`, which starts no thread: the worker pools may still fork); yields the
    ``on_result`` of :func:`certify.sos.models.claims.certify_claims`."""
    from .. import progress

    with progress.bar(None, "symhop certify: claims decided", unit=" claims") as bar:
        yield lambda result: bar.update()


def run(args: argparse.Namespace) -> int:

    from certify.sos.poly.polynomial import to_fraction

    if args.out is not None and not args.out.lower().endswith(".json"):
        raise ValueError(f"--out must end in .json, got {args.out!r}")
    check_outputs(files={"--out": args.out})  # before any work
    level = None if args.level is None else to_fraction(args.level)
    cache = claim_cache(args)
    spec = model_from_args(args)
    jobs = min(2, available_cores()) if args.jobs is None else args.jobs or available_cores()
    with contextlib.ExitStack() as stack:
        scheduler = None
        if args.scheduler is not None:
            from certify.sos.decide.dispatch import dask_client

            scheduler = stack.enter_context(dask_client(args.scheduler, jobs))
        return run_hopper(args, spec, level, jobs, cache, scheduler)


def run_hopper(args: argparse.Namespace, spec: object, level: "Fraction | None", jobs: int,
               cache: "ClaimCache | None", scheduler: object) -> int:
    """``certify`` on the hopper (its paper claims), or :func:`run_model` for a zoo model."""
    from certify.sos.models.claims import certify_claims

    from ..models.hopper import HopperSpec

    if not isinstance(spec, HopperSpec):
        return run_model(args, spec, jobs, cache, scheduler)
    with claims_bar() as on_result:
        res = certify_claims(spec, cone=args.cone, level=level, modes=args.mode, jobs=jobs,
                             cache=cache, scheduler=scheduler, on_result=on_result)
    if deliver(args, res.run, res.summary(), cache):
        return 0
    print(f"controller {res.controller} (psi={res.psi}), cone {res.cone}: "
          + ", ".join(f"{k} {v}" for k, v in res.run.counts().items())
          + f"  [{res.convert_time:.1f} s extract, {res.certify_time:.1f} s certify]")
    table = res.table()
    cols = columns(table)
    print("| mode | " + " | ".join(cols) + " | bounds c/r/u |")
    for mode, row in table.items():
        bounds = row.get("bounds", "").split()
        tally = "/".join(str(sum(b.endswith(s) for b in bounds))
                         for s in ("certified", "refuted", "undecided"))
        print(f"| {mode} | " + " | ".join(row.get(c, "-") for c in cols) + f" | {tally} |")
    print("\nreasons (decrease and mode-left claims that are not certified):")
    for r in res.run.results:
        if r.condition.kind in ("decrease", "leave") and not r.passed:
            print(f"  {r.condition.id}: {_status(r)}: {r.reason}")
    return closing_lines(args, res.run, cache)


def _status(r: "ConditionResult") -> str:
    """The status word; an undecided verdict that came from the cache says so (its
    reason text is the cache's: not re-derivable, unlike a proof or a vacuity)."""
    cached = r.cache.startswith("hit") and r.status == "undecided"
    return f"{r.status} (cached)" if cached else r.status


def run_model(args: argparse.Namespace, spec: object, jobs: int,
              cache: "ClaimCache | None" = None, scheduler: object = None) -> int:
    """``certify --model NAME`` for a model other than the hopper (energy claims)."""
    from certify.sos.models.claims import certify_claims

    for option, value in (("--level", args.level), ("--mode", args.mode)):
        if value is not None:
            raise ValueError(f"{option} applies to the hopper's claims, not --model "
                             f"{args.model}")
    with claims_bar() as on_result:
        res = certify_claims(spec, cone=args.cone, jobs=jobs, cache=cache, scheduler=scheduler,
                             on_result=on_result)
    if deliver(args, res.run, res.summary(), cache):
        return 0
    print(f"model {res.model}, cone {res.cone}: "
          + ", ".join(f"{k} {v}" for k, v in res.run.counts().items())
          + f"  [{res.seconds:.1f} s]")
    for r in res.run.results:
        print(f"  {r.condition.id}: {_status(r)}: {r.reason}")
    return closing_lines(args, res.run, cache)
