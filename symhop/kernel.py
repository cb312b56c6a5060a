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

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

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
    chunk: Callable  # (m, x, p, h) -> (X[nx x n], G[ng x n])
    point: Callable  # (m, x, p, h) -> (x1, g(x1), gdot(x1))
    flow: Callable  # (m, x, p) -> xdot
    guards: Callable  # (m, x, p) -> (g, gdot)
    driver: "Driver | None" = None

    def advance(self, m: int, x: np.ndarray, p: np.ndarray, h: float, n_max: int,
                n_row: int) -> tuple[np.ndarray, np.ndarray]:
        """Up to ``n_max`` steps from ``x``, stopping after the first step at which one of
        the first ``n_row`` guards is ``<= 0`` or the state is not finite.

        Returns ``X`` of shape ``(nx, n)`` and ``G`` of shape ``(n_guard, n)``.
        """
        if self.driver is not None:
            return self.driver(m, x, p, h, n_max, n_row)
        n_max = min(n_max, self.n_chunk)
        X, G = self.chunk(m, x, p, h)
        X, G = np.asarray(X)[:, :n_max], np.asarray(G)[:, :n_max]
        stop = (G[:n_row] <= 0.0).any(axis=0) | ~np.isfinite(X).all(axis=0)
        hit = np.flatnonzero(stop)
        n = int(hit[0]) + 1 if hit.size else n_max
        return X[:, :n], G[:, :n]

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
    flows, gfuns, gonly = [], [], []
    for i, mode in enumerate(system.modes):
        f = system.closed_loop_flow(mode)(x, p)
        g = _guard_vector(system, i, x, p, n_guard)
        flows.append(ca.Function(f"flow_{i}", [x, p], [f]))
        gfuns.append(ca.Function(f"guard_{i}", [x, p], [g, ca.jtimes(g, x, f)]))
        gonly.append(ca.Function(f"g_{i}", [x, p], [g]))
    # each flow appears once in the generated C; the integrator calls it through a
    # switch on the mode index (inlining RK8 per mode multiplies the code ~12-fold
    # and the compile time with it, for little speed)
    flow = ca.Function.conditional("symhop_flow", flows, flows[0])
    guards = ca.Function.conditional("symhop_guards", gfuns, gfuns[0])
    g_sw = ca.Function.conditional("symhop_g", gonly, gonly[0])

    m = ca.MX.sym("m")
    X = ca.MX.sym("x", nx)
    P = ca.MX.sym("p", npar)
    H = ca.MX.sym("h")
    x1 = rk8_step(lambda xi: flow(m, xi, P), X, H)
    step = ca.Function("symhop_step", [X, m, P, H], [x1])
    step1 = ca.Function("symhop_step1", [m, X, P, H], [x1])
    Xs = step.mapaccum("symhop_steps", n_chunk)(X, m, P, H)
    chunk = ca.Function("symhop_chunk", [m, X, P, H], [Xs, g_sw.map(n_chunk)(m, Xs, P)],
                        ["m", "x", "p", "h"], ["X", "G"])
    g1, gd1 = guards(m, x1, P)
    point = ca.Function("symhop_point", [m, X, P, H], [x1, g1, gd1],
                        ["m", "x", "p", "h"], ["x1", "g", "gdot"])
    if backend == "auto":
        backend = "c" if _compiler() else "vm"
    if backend == "vm":
        return Kernel(system, n_chunk, n_guard, backend, chunk, point, flow, guards)
    lib = _compile([step1, g_sw, point, flow, guards],
                   _driver_source([step1, g_sw, point], nx, n_guard))
    return Kernel(system, n_chunk, n_guard, backend, chunk, CFunction(lib, point),
                  CFunction(lib, flow), CFunction(lib, guards), Driver(lib, nx, n_guard))


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc"))


def compiler_available() -> bool:
    """Whether the ``"c"`` backend can be used (``gcc`` or ``$CC`` on the PATH)."""
    return _compiler() is not None


def cache_dir() -> Path:
    root = os.environ.get("SYMHOP_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "symhop"
    )
    path = Path(root)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _driver_source(funcs: list[ca.Function], nx: int, n_guard: int) -> str:
    """C of ``symhop_advance``: the stepping loop, stopping at the first guard crossing.

    Static work arrays make it non-reentrant within one process (sweeps use processes).
    """
    sz = {k: max(max(getattr(f, f"sz_{k}")() for f in funcs), 1) for k in ("arg", "res", "iw", "w")}
    return f"""
static const casadi_real* sh_arg[{sz['arg']}];
static casadi_real* sh_res[{sz['res']}];
static casadi_int sh_iw[{sz['iw']}];
static casadi_real sh_w[{sz['w']}];

/* Advance up to nmax RK8 steps of mode *m from x0; X (nx x n) and G (ng x n) column-major.
   Returns the number of steps taken (stops after the first step where one of the first
   nrow guards is <= 0 or the state is not finite), or -1 on an evaluation error. */
CASADI_SYMBOL_EXPORT long long symhop_advance(const casadi_real* m, const casadi_real* x0,
    const casadi_real* p, const casadi_real* h, long long nmax, long long nrow,
    casadi_real* X, casadi_real* G) {{
  const casadi_real* xprev = x0;
  long long k, r;
  for (k = 0; k < nmax; ++k) {{
    casadi_real* xk = X + k * {nx};
    casadi_real* gk = G + k * {n_guard};
    sh_arg[0] = m; sh_arg[1] = xprev; sh_arg[2] = p; sh_arg[3] = h; sh_res[0] = xk;
    if ({funcs[0].name()}(sh_arg, sh_res, sh_iw, sh_w, 0)) return -1;
    sh_arg[0] = m; sh_arg[1] = xk; sh_arg[2] = p; sh_res[0] = gk;
    if ({funcs[1].name()}(sh_arg, sh_res, sh_iw, sh_w, 0)) return -1;
    for (r = 0; r < {nx}; ++r) if (!isfinite(xk[r])) return k + 1;
    for (r = 0; r < nrow; ++r) if (gk[r] <= 0) return k + 1;
    xprev = xk;
  }}
  return nmax;
}}

static int sh_point(const casadi_real* m, const casadi_real* x, const casadi_real* p,
    casadi_real tau, casadi_real* x1, casadi_real* g, casadi_real* gd) {{
  casadi_real hh = tau;
  sh_arg[0] = m; sh_arg[1] = x; sh_arg[2] = p; sh_arg[3] = &hh;
  sh_res[0] = x1; sh_res[1] = g; sh_res[2] = gd;
  return {funcs[2].name()}(sh_arg, sh_res, sh_iw, sh_w, 0);
}}

/* Earliest tau in [0, h] at which one of the first nrow guards with g1[r] <= 0 reaches
   zero, by bracketed Newton on the step length (the same algorithm as
   symhop.simulate._Run.localise).  Returns -1 on an evaluation error. */
CASADI_SYMBOL_EXPORT double symhop_locate(const casadi_real* m, const casadi_real* x,
    const casadi_real* p, double h, long long nrow, const casadi_real* g0,
    const casadi_real* g1) {{
  casadi_real x1[{nx}], g[{n_guard}], gd[{n_guard}];
  double best = h;
  long long r;
  int it;
  for (r = 0; r < nrow; ++r) {{
    double lo = 0.0, hi = h, flo = g0[r], fhi = g1[r], tau, val, slope, nw;
    int done;
    if (!(fhi <= 0.0)) continue;
    if (flo <= 0.0) {{
      int found = 0;
      lo = 0.5 * hi;
      while (lo > 1e-18) {{
        if (sh_point(m, x, p, lo, x1, g, gd)) return -1.0;
        flo = g[r];
        if (flo > 0.0) {{ found = 1; break; }}
        lo *= 0.25;
      }}
      if (!found) {{ if (best > 0.0) best = 0.0; continue; }}
    }}
    tau = (flo != fhi) ? lo + (hi - lo) * flo / (flo - fhi) : 0.5 * (lo + hi);
    for (it = 0; it < 60; ++it) {{
      if (sh_point(m, x, p, tau, x1, g, gd)) return -1.0;
      val = g[r]; slope = gd[r];
      if (val > 0.0) lo = tau; else hi = tau;
      nw = (slope != 0.0) ? tau - val / slope : 0.5 * (lo + hi);
      if (!(lo <= nw && nw <= hi)) nw = 0.5 * (lo + hi);
      done = fabs(nw - tau) < 1e-15 || hi - lo < 1e-15;
      tau = nw;
      if (done) break;
    }}
    if (tau < best) best = tau;
  }}
  return best;
}}
"""


class Driver:
    """``symhop_advance`` of a compiled kernel, called through ``ctypes``."""

    def __init__(self, library: str, nx: int, n_guard: int, n_buffer: int = 4096) -> None:
        lib = ctypes.CDLL(library)
        self._fn = lib.symhop_advance
        self._fn.restype = ctypes.c_longlong
        self._fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_longlong] * 2 + [ctypes.c_void_p] * 2
        self._locate = lib.symhop_locate
        self._locate.restype = ctypes.c_double
        vp, d, ll = ctypes.c_void_p, ctypes.c_double, ctypes.c_longlong
        self._locate.argtypes = [vp, vp, vp, d, ll, vp, vp]
        self.nx, self.n_guard, self.n_buffer = nx, n_guard, n_buffer
        # fixed input/output buffers: their addresses are computed once
        self._m, self._h = np.zeros(1), np.zeros(1)
        self._x, self._p = np.zeros(nx), np.zeros(0)
        self._g0, self._g1 = np.zeros(n_guard), np.zeros(n_guard)
        self._X = np.zeros(nx * n_buffer)
        self._G = np.zeros(n_guard * n_buffer)
        self._ptr = {k: getattr(self, f"_{k}").ctypes.data
                     for k in ("m", "h", "x", "p", "g0", "g1", "X", "G")}

    def _set_p(self, p: np.ndarray) -> int:
        if self._p.shape != p.shape or not np.array_equal(self._p, p):
            self._p = np.ascontiguousarray(p, dtype=np.float64).copy()
            self._ptr["p"] = self._p.ctypes.data
        return self._ptr["p"]

    def __call__(self, m: int, x: np.ndarray, p: np.ndarray, h: float, n_max: int,
                 n_row: int) -> tuple[np.ndarray, np.ndarray]:
        self._m[0], self._h[0] = m, h
        self._x[:] = x
        ptr = self._ptr
        n_max = min(n_max, self.n_buffer)
        n = self._fn(ptr["m"], ptr["x"], self._set_p(p), ptr["h"], n_max, n_row,
                     ptr["X"], ptr["G"])
        if n < 0:
            raise RuntimeError("symhop_advance: evaluation error")
        X = self._X[: n * self.nx].reshape(n, self.nx).T.copy()
        G = self._G[: n * self.n_guard].reshape(n, self.n_guard).T.copy()
        return X, G

    def locate(self, m: int, x: np.ndarray, p: np.ndarray, h: float, n_row: int,
               g0: np.ndarray, g1: np.ndarray) -> float:
        """The earliest root in ``[0, h]`` of the guards that are ``<= 0`` at ``h``."""
        self._m[0] = m
        self._x[:], self._g0[:], self._g1[:] = x, g0, g1
        ptr = self._ptr
        tau = self._locate(ptr["m"], ptr["x"], self._set_p(p), h, n_row, ptr["g0"], ptr["g1"])
        if tau < 0:
            raise RuntimeError("symhop_locate: evaluation error")
        return float(tau)


def _compile(funcs: list[ca.Function], extra: str = "") -> str:
    """Generate C for ``funcs`` (plus ``extra`` C), compile it to a shared object cached
    by the hash of its source, and return the library's path."""
    cc = _compiler()
    if cc is None:
        raise RuntimeError("backend 'c' needs a C compiler (gcc or $CC); use backend='vm'")
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("symhop_kernel.c", {"with_header": False})
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + os.sep)
        source = Path(tmp, "symhop_kernel.c").read_text() + extra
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
    return str(lib)


class CFunction:
    """A generated CasADi function called straight through ``ctypes``.

    Calling through :func:`casadi.external` costs tens of microseconds per call in
    argument conversion; the simulator makes thousands of small calls, so this
    wrapper keeps the work arrays and pointer tables allocated and passes numpy
    buffers directly.  Outputs are fresh numpy arrays (column-major data reshaped
    to CasADi's shape), so callers may keep them.
    """

    def __init__(self, library: str, fn: ca.Function) -> None:
        self._lib = ctypes.CDLL(library)
        name = fn.name()
        self._fn = getattr(self._lib, name)
        self._fn.restype = ctypes.c_int
        self._name = name
        self._n_in, self._n_out = fn.n_in(), fn.n_out()
        self._shapes = [fn.size_out(i) for i in range(self._n_out)]
        for i in range(self._n_in):
            if fn.nnz_in(i) != fn.numel_in(i):
                raise ValueError(f"{name}: sparse input {i} is not supported by CFunction")
        for i in range(self._n_out):
            if fn.nnz_out(i) != fn.numel_out(i):
                raise ValueError(f"{name}: sparse output {i} is not supported by CFunction")
        # fixed buffers: their addresses go into the pointer tables once
        self._ins = [np.zeros(fn.nnz_in(i)) for i in range(self._n_in)]
        self._outs = [np.zeros(fn.nnz_out(i)) for i in range(self._n_out)]
        self._iw = np.zeros(max(fn.sz_iw(), 1), dtype=np.int64)
        self._w = np.zeros(max(fn.sz_w(), 1), dtype=np.float64)
        self._arg = (ctypes.c_void_p * max(fn.sz_arg(), 1))()
        self._res = (ctypes.c_void_p * max(fn.sz_res(), 1))()
        for i, a in enumerate(self._ins):
            self._arg[i] = a.ctypes.data
        for i, o in enumerate(self._outs):
            self._res[i] = o.ctypes.data
        checkout = getattr(self._lib, f"{name}_checkout", None)
        mem = int(checkout()) if checkout is not None else 0
        self._fn.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        self._call_args = (ctypes.addressof(self._arg), ctypes.addressof(self._res),
                           self._iw.ctypes.data, self._w.ctypes.data, mem)

    def name(self) -> str:
        return self._name

    def __call__(self, *inputs: Any) -> np.ndarray | tuple[np.ndarray, ...]:
        for buf, value in zip(self._ins, inputs):
            buf[:] = value  # broadcasts a scalar, copies (and checks the size of) a vector
        status = self._fn(*self._call_args)
        if status:
            raise RuntimeError(f"{self._name} returned error status {status}")
        shaped = tuple(o.reshape(c, r).T.copy() if c > 1 else o.reshape(r, 1).copy()
                       for o, (r, c) in zip(self._outs, self._shapes))
        return shaped[0] if len(shaped) == 1 else shaped


def as_column(v: object) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(-1)
