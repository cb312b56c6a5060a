"""Compiled numerical kernel of a hybrid system: fixed-step RK8 chunks and guard values.

One kernel serves every mode: the closed-loop flows, the guard vectors and their
time derivatives are switched on the mode index by ``casadi.Function.conditional``,
so the generated C holds each mode's flow once and the integrator around it once.

The integrator is the explicit 12-stage, order-8 Dormand-Prince method (the
``DOP853`` tableau, taken from SciPy) used with a fixed step.  A *chunk* advances
``n_chunk`` steps in one call and returns every state and guard value, so the
Python loop only scans arrays for sign changes.

Backends: ``"c"`` generates C, compiles it once with the system compiler and caches
the shared object by the hash of its source; ``"vm"`` evaluates the same functions
in CasADi's virtual machine (no compiler needed, slower); ``"auto"`` is ``"c"`` when
``gcc`` (or ``$CC``) is present.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import casadi as ca
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop

from .hybrid import HybridSystem

_S = _dop.N_STAGES
_A = _dop.A[:_S, :_S]
_B = _dop.B
_C = _dop.C[:_S]


def rk8_step(flow: Callable[[ca.MX], ca.MX], x: ca.MX, h: ca.MX) -> ca.MX:
    """One fixed DOP853 step of length ``h`` of ``xdot = flow(x)``."""
    k: list[ca.MX] = []
    for i in range(_S):
        xi = x
        for j in range(i):
            if _A[i, j] != 0.0:
                xi = xi + h * float(_A[i, j]) * k[j]
        k.append(flow(xi))
    out = x
    for i in range(_S):
        if _B[i] != 0.0:
            out = out + h * float(_B[i]) * k[i]
    return out


def _guard_vector(system: HybridSystem, mode_index: int, x: ca.SX, p: ca.SX, width: int) -> ca.SX:
    mode = system.modes[mode_index]
    rows = [g.function(x, p) for g in system.guards_from(mode.name)]
    rows += [c.function(x, p) for c in mode.constraints]
    rows += [ca.SX(1.0)] * (width - len(rows))
    return ca.vertcat(*rows) if rows else ca.SX.zeros(0)


@dataclass
class Kernel:
    """Numerical functions of one hybrid system (see the module docstring)."""

    system: HybridSystem
    n_chunk: int
    n_guard: int
    backend: str
    chunk: ca.Function  # (m, x, p, h) -> (X[nx x n], G[ng x n])
    point: ca.Function  # (m, x, p, h) -> (x1, g(x1), gdot(x1))
    flow: ca.Function  # (m, x, p) -> xdot
    guards: ca.Function  # (m, x, p) -> (g, gdot)

    @property
    def guard_slots(self) -> list[list[tuple[str, str]]]:
        """Per mode, what each guard row is: ``("guard", name)`` or ``("constraint", name)``."""
        out = []
        for m in self.system.modes:
            rows = [("guard", g.name) for g in self.system.guards_from(m.name)]
            rows += [("constraint", c.name) for c in m.constraints]
            out.append(rows)
        return out


def build_kernel(system: HybridSystem, n_chunk: int = 64, backend: str = "auto") -> Kernel:
    """Build (and for ``backend="c"`` compile, with caching) the kernel of ``system``."""
    if backend not in ("auto", "c", "vm"):
        raise ValueError(f"backend must be 'auto', 'c' or 'vm', got {backend!r}")
    if n_chunk < 1:
        raise ValueError(f"n_chunk must be >= 1, got {n_chunk}")
    nx, npar = system.nx, system.npar
    n_guard = max(
        len(system.guards_from(m.name)) + len(m.constraints) for m in system.modes
    )
    n_guard = max(n_guard, 1)
    x = ca.SX.sym("x", nx)
    p = ca.SX.sym("p", npar)
    flows, gfuns = [], []
    for i, mode in enumerate(system.modes):
        f = system.closed_loop_flow(mode)(x, p)
        g = _guard_vector(system, i, x, p, n_guard)
        gdot = ca.jtimes(g, x, f)
        flows.append(ca.Function(f"flow_{i}", [x, p], [f]))
        gfuns.append(ca.Function(f"guard_{i}", [x, p], [g, gdot]))
    flow = ca.Function.conditional("symhop_flow", flows, flows[0])
    guards = ca.Function.conditional("symhop_guards", gfuns, gfuns[0])

    m = ca.MX.sym("m")
    X = ca.MX.sym("x", nx)
    P = ca.MX.sym("p", npar)
    H = ca.MX.sym("h")
    x1 = rk8_step(lambda xi: flow(m, xi, P), X, H)
    step = ca.Function("symhop_step", [X, m, P, H], [x1])
    Xs = step.mapaccum("symhop_steps", n_chunk)(X, m, P, H)
    Gs, _ = guards.map(n_chunk)(m, Xs, P)
    chunk = ca.Function("symhop_chunk", [m, X, P, H], [Xs, Gs], ["m", "x", "p", "h"], ["X", "G"])
    g1, gd1 = guards(m, x1, P)
    point = ca.Function("symhop_point", [m, X, P, H], [x1, g1, gd1],
                        ["m", "x", "p", "h"], ["x1", "g", "gdot"])
    funcs = [chunk, point, flow, guards]
    if backend == "auto":
        backend = "c" if _compiler() else "vm"
    if backend == "c":
        funcs = _compile(funcs)
    chunk, point, flow, guards = funcs
    return Kernel(system, n_chunk, n_guard, backend, chunk, point, flow, guards)


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc"))


def cache_dir() -> Path:
    root = os.environ.get("SYMHOP_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "symhop"
    )
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _compile(funcs: list[ca.Function]) -> list[ca.Function]:
    """Generate C for ``funcs``, compile to a shared object cached by source hash."""
    cc = _compiler()
    if cc is None:
        raise RuntimeError("backend 'c' needs a C compiler (gcc or $CC); use backend='vm'")
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("symhop_kernel.c", {"with_header": False})
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + os.sep)
        source = Path(tmp, "symhop_kernel.c").read_text()
    digest = hashlib.sha256(source.encode()).hexdigest()[:20]
    lib = cache_dir() / f"kernel_{digest}.so"
    if not lib.exists():
        with tempfile.TemporaryDirectory(dir=cache_dir()) as tmp:
            src = Path(tmp, "k.c")
            src.write_text(source)
            out = Path(tmp, "k.so")
            subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(out), str(src), "-lm"],
                           check=True, capture_output=True)
            os.replace(out, lib)  # atomic: a half-written library is never loaded
    return [ca.external(f.name(), str(lib)) for f in funcs]


def as_column(v: object) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(-1)
