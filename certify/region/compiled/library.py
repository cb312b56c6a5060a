"""Compile generated interval C into a shared library, cache it, load it with ctypes.

The compiler and the cache folder are the engine's (:func:`symhop.engine.library.
compiler`, :func:`~symhop.engine.library.cache_dir`); the engine's own compile step
links its integrator and is not reused.  A library's name is the digest of its sources
and of the compiler command, and it is written atomically.

The flags matter for soundness: ``-frounding-math`` (no constant folding or
reordering that assumes round-to-nearest), ``-fno-fast-math``,
``-ffp-contract=off`` (no fused multiply-add contraction),
``-fexcess-precision=standard``.  After loading, ``shr_selftest`` checks that the
directed rounding is in effect in this build; a library that fails it is refused.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import subprocess
import threading
from importlib import resources
from pathlib import Path
from typing import Any, Sequence

from .codegen import CodegenError, FieldSource

__all__ = ["FLAGS", "OPS", "Library", "compile_fields", "headers", "arithmetic", "code_digest"]

FLAGS = ("-O2", "-std=gnu99", "-frounding-math", "-fno-fast-math", "-ffp-contract=off",
         "-fexcess-precision=standard", "-fno-strict-aliasing", "-fvisibility=hidden",
         "-Wall", "-Wextra", "-Werror", "-Wno-unused-function", "-shared", "-fPIC")
#: the operations of ``shr_ops`` in ``c/shr_step.h``, in its order
OPS = ("add", "sub", "mul", "div", "sqr", "sqrt", "exp", "log", "tanh", "sin", "cos", "ipow")
HEADERS = ("shr_ivl.h", "shr_series.h", "shr_step.h")
_LOCK = threading.Lock()
_LOADED: dict[str, "Library"] = {}


def headers() -> dict[str, str]:
    """The library's own C headers (``certify/region/compiled/c``)."""
    pkg = resources.files("certify.region.compiled") / "c"
    return {name: (pkg / name).read_text() for name in HEADERS}


def code_digest() -> str:
    """SHA-256 (hex) of the interval code a compiled enclosure runs: the C headers, the
    code generator's source, the compiler flags, and the sources that convert balls to
    intervals and make the steps (a region certificate records it, and verify
    recomputes only with the same code)."""
    parts = [f"{k}\0{v}" for k, v in sorted(headers().items())]
    mine = resources.files("certify.region.compiled")  # read, not imported: they import this
    parts += [(mine / f).read_text() for f in ("codegen.py", "field.py", "flow.py", "function.py")]
    parts.append(" ".join(FLAGS))
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


class Library:
    """A loaded library of compiled fields (``<name>_get`` returns a field pointer)."""

    def __init__(self, path: Path, names: Sequence[str]) -> None:
        self.path = path
        self.dll = ctypes.CDLL(str(path))
        vp, ip, dp, i, d = ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, \
            ctypes.c_double
        self.dll.shr_step.argtypes = [vp, dp, dp, i, d, d, i, d, dp, dp, dp, dp]
        self.dll.shr_taylor.argtypes = [vp, dp, dp, i, dp]
        self.dll.shr_eval.argtypes = [vp, dp, dp, dp]
        self.dll.shr_at.argtypes = [i, i, dp, dp, dp, dp]
        self.dll.shr_ops.argtypes = [i, i, dp, dp, dp]
        self.dll.shr_field_sizes.argtypes = [vp, ip]
        for fn in ("shr_step", "shr_taylor", "shr_eval", "shr_at", "shr_ops", "shr_selftest",
                   "shr_field_sizes"):
            getattr(self.dll, fn).restype = ctypes.c_int
        if self.dll.shr_selftest() != 1:
            raise CodegenError(f"{path}: directed rounding is not in effect in this build "
                               "(fesetround(FE_UPWARD) failed or was optimised away)")
        self.fields: dict[str, int] = {}
        for name in names:
            get = getattr(self.dll, f"{name}_get")
            get.restype = ctypes.c_void_p
            get.argtypes = []
            self.fields[name] = int(get())

    def ops(self, op: str, a: Any, b: Any = None) -> Any:
        """``op`` (a name of :data:`OPS`) applied to the interval rows of ``a`` (and
        ``b``; for ``ipow`` the exponent is ``b[:, 0]``): an ``(n, 2)`` array.  The
        elementary operations, exposed for the tests against arb."""
        import numpy as np

        x = np.ascontiguousarray(a, dtype=float).reshape(-1, 2)
        y = x if b is None else np.ascontiguousarray(b, dtype=float).reshape(-1, 2)
        if op not in OPS or y.shape != x.shape:
            raise ValueError(f"op must be one of {', '.join(OPS)} on arrays of one shape")
        out = np.empty_like(x)
        if self.dll.shr_ops(OPS.index(op), len(x), x.ctypes.data, y.ctypes.data,
                            out.ctypes.data):
            raise ValueError(f"shr_ops({op}) refused its arguments")
        return out


def compile_fields(sources: Sequence[FieldSource]) -> Library:
    """The library of ``sources`` (compiled on a cache miss, loaded once per process)."""
    from symhop.engine.library import build_dir, cache_dir, compiler

    cc = compiler()
    if cc is None:
        raise CodegenError("the compiled enclosures need a C compiler: install gcc or set $CC")
    names = [s.name for s in sources]
    if len(set(names)) != len(names):
        raise CodegenError(f"two fields share a name: {sorted(names)}")
    body = '#include "shr_step.h"\n\n' + "\n".join(s.source for s in sources)
    hdrs = headers()
    key = hashlib.sha256("\0".join([cc, *FLAGS, body, *(f"{k}\0{v}" for k, v in
                                                        sorted(hdrs.items()))]).encode())
    digest = key.hexdigest()[:24]
    with _LOCK:
        if digest in _LOADED:
            return _LOADED[digest]
        lib = cache_dir() / f"region_{digest}.so"
        if not lib.exists():
            with build_dir() as tmp:
                for name, text in hdrs.items():
                    Path(tmp, name).write_text(text)
                src = Path(tmp, "fields.c")
                src.write_text(body)
                out = Path(tmp, "lib.so")
                done = subprocess.run([cc, *FLAGS, "-o", str(out), str(src), "-lm"],
                                      capture_output=True, text=True)
                if done.returncode:
                    raise CodegenError(f"compiling the interval code failed:\n"
                                       f"{done.stderr[-2000:]}")
                os.replace(out, lib)  # atomic: a half-written library is never loaded
        loaded = Library(lib, names)
        _LOADED[digest] = loaded
        return loaded


def arithmetic() -> Library:
    """A library holding only the identity field ``x' = x`` (for :meth:`Library.ops`)."""
    import casadi as ca

    from .codegen import field_source

    x = ca.SX.sym("x", 1)
    return compile_fields([field_source(ca.Function("shr_identity", [x], [x]))])
