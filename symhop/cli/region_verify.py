"""``symhop verify`` of region certificates: one file, or ``--merge`` of shards.

Every enclosure is recomputed from the model the file names (certify.region); a
signal ends the verification and its worker processes.
"""

from __future__ import annotations

import argparse
import json
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Iterator

__all__ = ["RegionFile", "region_file", "run_verify", "run_merge"]


@dataclass(frozen=True)
class RegionFile:
    """A region certificate as read: its JSON and what the strict reading found wrong
    (a duplicate key: two values compete for one field, and ``json.load`` keeps the last)."""

    doc: dict[str, Any]
    violations: tuple[str, ...] = ()


def region_file(path: str) -> RegionFile | None:
    """The file if it is a region certificate, else ``None`` (another kind)."""
    from certify.region.certificate import FORMAT
    from certify.sos.files.schema import CertificateInputError, load_strict

    try:
        with open(path, encoding="utf-8") as fh:
            doc, violations = load_strict(fh.read(), path)
    except (OSError, ValueError, CertificateInputError):
        return None  # the other verifier reports unreadable files
    if not (isinstance(doc, dict) and isinstance(doc.get("format"), str)
            and doc["format"].startswith(FORMAT.split("/")[0] + "/")):
        return None  # a region file of another format version is rejected by name
    return RegionFile(doc, tuple(violations))


def run_verify(args: argparse.Namespace, region: RegionFile) -> int:
    """``symhop verify`` of a region certificate: exit 0 verified, 1 rejected."""
    from certify.region import verify_region

    if args.standalone:
        raise ValueError("--standalone does not apply to a region certificate: its check "
                         "always recomputes every enclosure from the model it names")
    if region.violations:
        ok, why = False, "; ".join(region.violations)
    else:
        with _signals_end_workers():
            ok, why = verify_region(region.doc, progress=not args.json,
                                    trust_model=args.trust_model)
    if args.json:
        json.dump({"ok": ok, "reason": why, "kind": "region"}, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(("verified: " if ok else "rejected: ") + why)
    return 0 if ok else 1


def run_merge(args: argparse.Namespace) -> int:
    """``symhop verify --merge``: every shard verified and the union checked exactly
    (certify.region.shards); exit 0 verified, 1 rejected, 2 unreadable file."""
    from certify.region.shards import load_shards, merge_shards

    if args.standalone:
        raise ValueError("--standalone does not apply to region shards: their check always "
                         "recomputes every enclosure from the model they name")
    docs = load_shards(args.merge)
    with _signals_end_workers():
        res = merge_shards(docs, progress=not args.json, trust_model=args.trust_model)
    if args.json:
        json.dump({"ok": res.ok, "reason": res.reason, "kind": "region-merge",
                   "tiles": res.tiles, "proven": res.proven, "radius": res.radius,
                   "whole": res.whole}, sys.stdout)
        sys.stdout.write("\n")
    else:
        print(("verified: " if res.ok else "rejected: ") + res.reason)
    return 0 if res.ok else 1


@contextmanager
def _signals_end_workers() -> Iterator[None]:
    """SIGTERM and SIGHUP raise ``SystemExit`` while verify runs, so the worker pool's
    cleanup (:func:`certify.orbit.sweep.run_tasks`) terminates its processes; a worker
    whose parent dies anyway (SIGKILL) ends itself (:func:`certify.region.workers`)."""
    import signal

    def stop(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    old = {s: signal.signal(s, stop) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
