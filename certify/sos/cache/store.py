"""Verdicts of unchanged claims kept across runs, and never trusted: each hit is re-checked.

A claim with given functions is decided again only when its problem data changed.  One
file per claim, named by a SHA-256 digest of exactly what the verdict depends on
(:meth:`ClaimCache.key`):

* the condition (kind, function, mode, guard, margins, flags, ball, level, constraint);
* the exact data of the modes it reads (domain and constraint polynomials with their
  names, the flow if its kind reads one: not for positivity, jump and bound; for a jump
  the guard, its reset and the target mode) and the state names;
* the given polynomials of its function in those modes (a changed ``V`` misses);
* the run's settings (cone, search box, falsification, exit template, solver, the
  no-solve reason), the digest of every source file of :mod:`certify.sos` (the builder
  of the multipliers, the rounding and the checker) and the versions of the numerical
  packages (a new solver may decide more).

A parameter edit that leaves a mode's closed loop and functions unchanged leaves its
claims' keys unchanged; any other edit misses.

A hit is not believed: :mod:`.reuse` derives it again (a ``certified`` or ``refuted``
record checked exactly as ``symhop verify`` does, a ``vacuous`` one's proof checked and
its vacuity derived again, an ``undecided`` one's counterexample search repeated), and
falls back to solving the claim, saying why (``ConditionResult.cache``).  A verdict that
is a fact about one run only (an undecided claim after a solver exception or limit:
``ConditionResult.transient``) is never stored.

Entries are written atomically (:func:`symhop.io.write_text`: a temporary file renamed
into place), by the parent process only, each as soon as its claim is decided (with
``--jobs``, in the order of the claims; on Dask after all of them), so an interrupted run
keeps what it decided.  Only a regular file of at most :data:`MAX_ENTRY_BYTES` is read
(no symbolic link is followed, nothing blocks: a FIFO or a device is not read); any other,
unreadable or malformed file is a miss with a note, never an error.  Where:
``--cache-dir``, else ``$SYMHOP_SOS_CACHE``, else ``sos/`` in symhop's cache folder
(``$SYMHOP_CACHE`` or ``$XDG_CACHE_HOME/symhop``, :func:`symhop.engine.library.cache_dir`).
"""

from __future__ import annotations

import errno
import functools
import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Union

from ..claims.conditions import Condition
from ..hybrid.system import PolySystem
from ..poly.polynomial import Poly

if TYPE_CHECKING:
    from ..decide.single import ConditionResult, Settings

FORMAT = "symhop-sos-claim-cache/1"
ENV = "SYMHOP_SOS_CACHE"
#: packages whose version may change a verdict (a solver that decides more)
PACKAGES = ("clarabel", "scs", "cvxpy", "numpy", "scipy", "python-flint")

#: what a claim's task carries: ``None`` (no cache), an entry read from the cache (to be
#: re-checked), or the word why there is none (``"absent"``, or what was wrong with it)
Lookup = Union[None, Mapping[str, Any], str]


def default_dir() -> Path:
    """``$SYMHOP_SOS_CACHE``, else ``sos/`` in symhop's cache folder."""
    env = os.environ.get(ENV)
    if env:
        return Path(env)
    from symhop.engine.library import cache_dir

    return cache_dir() / "sos"


@functools.lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 of the checker's code (every source file of :mod:`certify.sos`,
    :func:`certify.sos.files.certificate.hash_sources`) and of the versions of :data:`PACKAGES`."""
    from importlib.metadata import PackageNotFoundError, version

    from ..files.certificate import hash_sources

    h = hash_sources(hashlib.sha256(FORMAT.encode()))
    for name in PACKAGES:
        try:
            h.update(f"{name}={version(name)}".encode())
        except PackageNotFoundError:
            h.update(f"{name}=absent".encode())
    return h.hexdigest()


def _mode_json(system: PolySystem, name: str, flow: bool) -> dict[str, object]:
    m = system.mode(name)
    return {"name": m.name, "flow": [f.to_json() for f in m.flow] if flow else None,
            "domain": [h.to_json() for h in m.domain], "domain_names": list(m.domain_names),
            "constraints": [c.to_json() for c in m.constraints],
            "constraint_names": list(m.constraint_names)}


def _settings_json(st: Settings) -> dict[str, object]:
    tpl = st.exit_template
    return {"cone": st.cone, "box": None if st.box is None else [[repr(float(v)) for v in row]
                                                                  for row in st.box],
            "falsify": st.falsify, "exit": [tpl.degree, tpl.min_degree, tpl.common],
            "solver": st.solver, "no_solve": st.no_solve}


#: the largest entry read (the hopper's largest is ~40 kB): a larger file is a miss
MAX_ENTRY_BYTES = 64 * 2**20


def read_entry(path: Path) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most :data:`MAX_ENTRY_BYTES`,
    read by symhop's one bounded reader (:func:`symhop.io.read_bounded`) without
    following a symbolic link: an ``OSError`` saying what it is otherwise (``errno``
    ``ENOENT`` when there is nothing)."""
    from symhop.io import read_bounded

    return read_bounded(path, "cache entry", MAX_ENTRY_BYTES, follow=False)


@dataclass
class ClaimCache:
    """A folder of claim verdicts (one JSON file per key), and what this run did with it.

    ``notes`` collects what was wrong with unreadable entries and failed writes (one line
    each); nothing here raises on a bad file.
    """

    directory: Path
    notes: list[str] = field(default_factory=list)

    @staticmethod
    def open(directory: str | os.PathLike[str] | None = None) -> "ClaimCache":
        """The cache in ``directory`` (default :func:`default_dir`), created if needed.

        ``OSError`` (naming the folder) when it cannot be created.
        """
        path = Path(directory) if directory is not None else default_dir()
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OSError(f"cache folder {path}: cannot create it ({exc.strerror or exc})"
                          ) from None
        if not path.is_dir():
            raise OSError(f"cache folder {path} is not a folder")
        return ClaimCache(path)

    def key(self, cond: Condition, system: PolySystem, given: Mapping[str, Mapping[str, Poly]],
            st: Settings) -> str:
        """The digest of everything ``cond``'s verdict depends on (module docstring)."""
        modes = cond.rule.data_modes(cond, system)
        per = given.get(cond.function, {})
        data: dict[str, object] = {
            "code": code_digest(), "settings": _settings_json(st),
            "condition": cond.to_json(), "states": list(system.state_names),
            "modes": [_mode_json(system, m, cond.rule.reads_flow) for m in modes],
            "functions": [per[m].to_json() if m in per else None for m in modes],
        }
        if cond.guard:
            g = system.guard(cond.guard)
            data["guard"] = {"name": g.name, "source": g.source, "target": g.target,
                             "function": g.function.to_json(),
                             "reset": None if g.reset is None else [r.to_json()
                                                                   for r in g.reset]}
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def path(self, key: str) -> Path:
        return self.directory / key[:2] / f"{key}.json"

    def load(self, key: str) -> Lookup:
        """The entry stored under ``key``, or why there is none (``"absent"``, or what is
        wrong with the file: a note is kept too)."""
        path = self.path(key)
        try:
            text = read_entry(path).decode("utf-8")
        except OSError as exc:
            if exc.errno == errno.ENOENT:
                return "absent"
            return self._bad(path, f"unreadable ({exc})")
        except UnicodeDecodeError as exc:
            return self._bad(path, f"unreadable ({exc})")
        try:
            entry = json.loads(text)
        except (ValueError, RecursionError) as exc:
            return self._bad(path, f"not JSON ({exc})")
        if not isinstance(entry, dict) or entry.get("format") != FORMAT:
            return self._bad(path, f"not a {FORMAT} entry")
        if entry.get("key") != key:
            return self._bad(path, "its key is not its name")
        return entry

    def _bad(self, path: Path, why: str) -> str:
        self.notes.append(f"cache entry {path.name} ignored: {why}")
        return f"entry {why}"

    def store(self, key: str, res: ConditionResult) -> None:
        """Write ``res`` under ``key`` atomically (a failed write is a note, not an error)."""
        from symhop.io import write_text

        entry = {"format": FORMAT, "key": key, "id": res.condition.id, "status": res.status,
                 "solver": res.solver, "solver_status": res.solver_status,
                 "time": res.time, "n_gram": res.n_gram, "record": dict(res.record)}
        try:
            write_text(self.path(key), json.dumps(entry, separators=(",", ":")))
        except OSError as exc:
            if not any(n.startswith("cache not written") for n in self.notes):
                self.notes.append(f"cache not written in {self.directory} ({exc})")


__all__ = ["ClaimCache", "ENV", "FORMAT", "Lookup", "MAX_ENTRY_BYTES", "code_digest",
           "default_dir", "read_entry"]
