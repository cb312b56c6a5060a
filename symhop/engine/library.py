"""Compile a model's engine library and cache it (``$SYMHOP_CACHE`` or ``~/.cache/symhop``).

The key of a cached library is :func:`recipe_digest`, a digest of the model's *inputs*:
a warm start neither builds the model's CasADi functions (:func:`symhop.engine.build.
functions`) nor generates their C.  Libraries are written atomically (a half-written one
is never loaded).
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Sequence

import casadi as ca

from .. import progress
from ..hybrid import HybridSystem
from .build import BuildError, Layout, casadi_source, engine_sources, functions, model_source
from .observers import Observer


def compiler() -> str | None:
    """The C compiler (``$CC`` or ``gcc``), or ``None``."""
    return shutil.which(os.environ.get("CC", "gcc"))


def cache_dir() -> Path:
    """Where compiled models are cached (``$SYMHOP_CACHE`` or ``~/.cache/symhop``)."""
    root = os.environ.get("SYMHOP_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "symhop")
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


#: a build directory's name: ``.build-<host>-<pid>-<random>`` in :func:`cache_dir`
_BUILD = ".build-"


def build_dir() -> "tempfile.TemporaryDirectory[str]":
    """A temporary directory in :func:`cache_dir` for one compile, named after this host
    and process.  A process killed while it compiles leaves its directory behind
    (sources of up to tens of MB): by SIGKILL or the kernel's out-of-memory killer, or by
    SIGTERM in a script (the CLI turns SIGTERM into a clean exit, :mod:`symhop.interrupt`).
    Each new build first removes the directories of this host whose process is gone
    and that are over an hour old (a process of the same host name in another PID
    namespace, such as a container sharing the cache, is not seen by :func:`_alive`)."""
    root = cache_dir()
    # the host name as a file name and a literal glob: letters, digits, '_' and '.'
    host = re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname())
    for old in root.glob(f"{_BUILD}{host}-*"):
        pid = old.name.split("-")[2]
        if re.fullmatch(r"[0-9]{1,9}", pid) and not _alive(int(pid)) and _age(old) > 3600:
            shutil.rmtree(old, ignore_errors=True)
    return tempfile.TemporaryDirectory(dir=root, prefix=f"{_BUILD}{host}-{os.getpid()}-")


def _age(path: Path) -> float:
    try:
        return time.time() - path.stat().st_mtime
    except OSError:  # removed meanwhile
        return 0.0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def recipe_digest(system: HybridSystem, lay: Layout, observers: Sequence[Observer],
                  variational: bool) -> str:
    """A digest of everything the model C of :func:`functions` and :func:`model_source`
    is made from: the *inputs* (each mode's closed-loop flow, domain and constraint
    functions, each guard's function and reset, the observers, serialised), the layout,
    the variational flag, the engine's C files, the texts of this module and of
    :mod:`~symhop.engine.build`, and the CasADi version.

    The generated C is a deterministic function of these, so they key the compile cache:
    a warm start builds none of the conditional functions, derivatives and common
    subexpressions (0.14 s for the hopper) and skips CasADi's code generation (0.26 s).
    """
    h = hashlib.sha256()

    def put(text: str) -> None:
        h.update(text.encode())
        h.update(b"\0")

    put(str(getattr(ca, "__version__", "")))
    put(Path(__file__).read_text())  # this module and the generator of the model C
    put(Path(__file__).with_name("build.py").read_text())
    for k, v in sorted(engine_sources().items()):
        put(f"{k}\0{v}")
    put(repr((lay, variational, system.nx, system.npar)))
    for m in system.modes:
        # the counts delimit each mode's functions in the stream (no regrouping collides)
        put(repr((m.name, len(m.domain), len(m.constraints))))
        put(system.closed_loop_flow(m).serialize())
        for f in (*m.domain, *(c.function for c in m.constraints)):
            put(f.serialize())
    for g in system.guards:
        put(repr((g.name, g.source, g.target, g.label, g.reset is not None)))
        put(g.function.serialize())
        if g.reset is not None:
            put(g.reset.serialize())
    for o in observers:
        put(repr(o.key()))
    return h.hexdigest()[:24]


def model_library(system: HybridSystem, lay: Layout, observers: Sequence[Observer],
                  variational: bool) -> Path:
    """The engine compiled with the model C of ``system`` (cached by
    :func:`recipe_digest`; built on a miss)."""
    lib = cache_dir() / f"engine_{recipe_digest(system, lay, observers, variational)}.so"
    if lib.exists():
        return lib
    # minutes for a large law (symhop-sat): say so at a terminal (symhop.progress)
    with progress.working(f"compiling the engine of {system.name} (once: cached in "
                          f"{cache_dir()})"):
        funcs = functions(system, lay, observers, variational)
        return compile_library(casadi_source(funcs) + "\n" + model_source(system, lay, funcs),
                               lib)


def compile_library(model_c: str, lib: Path | None = None) -> Path:
    """Compile the engine with ``model_c`` into the shared library ``lib`` (default: a
    name in :func:`cache_dir` from the sources' hash); an existing ``lib`` is reused."""
    cc = compiler()
    if cc is None:
        raise BuildError("the engine needs a C compiler: install gcc or set $CC")
    files = engine_sources()
    files["sh_model.c"] = model_c
    if lib is None:
        digest = hashlib.sha256("\0".join(f"{k}\0{v}" for k, v in sorted(files.items()))
                                .encode()).hexdigest()[:24]
        lib = cache_dir() / f"engine_{digest}.so"
    if lib.exists():
        return lib
    with build_dir() as tmp:
        for name, text in files.items():
            Path(tmp, name).write_text(text)
        out = Path(tmp, "lib.so")
        # no FMA contraction: the export's Makefile says the same, so both round alike
        cmd = [cc, "-O3", "-ffp-contract=off", "-shared", "-fPIC", "-o", str(out),
               str(Path(tmp, "sh_engine.c")), str(Path(tmp, "sh_model.c")), "-lm"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode:
            raise BuildError(f"compiling the model failed:\n{done.stderr[-2000:]}")
        os.replace(out, lib)  # atomic: a half-written library is never loaded
    return lib
