"""Calling the compiled engine: one C call per run, no Python per step or per event."""

from __future__ import annotations

import ctypes
import enum
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .. import interrupt, progress
from ..hybrid import HybridSystem
from . import build
from .config import EngineConfig
from .library import model_library
from .observers import Observer

_D = ctypes.POINTER(ctypes.c_double)
_I = ctypes.POINTER(ctypes.c_int)


class Status(enum.Enum):
    """Why a run stopped (the C ``sh_status``, in the same order)."""

    COMPLETED = "completed"  # reached t_end
    ZENO = "zeno"  # ever shorter dwell times, or an endless cascade at one instant
    CONSTRAINT = "constraint"  # a physical-validity constraint failed (see message)
    MAX_EVENTS = "max_events"
    NONFINITE = "nonfinite"  # the state or its derivative became NaN or infinite
    STEP_SIZE = "step_size"  # the error target cannot be met (the step fell below h_min)
    MAX_STEPS = "max_steps"
    OBSERVER = "observer"  # a terminal observer (a section) was crossed
    FAILED = "failed"  # a model error: an evaluation failed or an event has no guard
    BUFFER = "buffer"  # internal: an output buffer was too small (run() retries)
    INTERRUPTED = "interrupted"  # internal: Ctrl-C (run() raises KeyboardInterrupt)


_STATUS = list(Status)



def _poll(t: float) -> int:
    """The engine's poll hook (``sh_poll_hook``): progress, and 1 to stop on Ctrl-C."""
    try:
        progress.engine_tick(t)
    except Exception:  # noqa: BLE001 - an exception here would be printed and lost
        pass
    return interrupt.poll()


_POLL = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_double)(_poll)
_POLL_ADDRESS = ctypes.cast(_POLL, ctypes.c_void_p).value


class _Config(ctypes.Structure):
    _fields_ = [(n, ctypes.c_double) for n in (  # type: ignore[assignment]
        "t_end", "rtol", "atol", "h_max", "h_min", "fixed_step", "event_tol", "guard_tol",
        "time_tol", "zeno_dwell")] + [(n, ctypes.c_long) for n in (
            "zeno_count", "cascade_limit", "max_events", "max_steps", "max_samples")] + [
        ("sample_dt", ctypes.c_double), ("interp_points", ctypes.c_int),
        ("variational", ctypes.c_int)]


class _Output(ctypes.Structure):
    _fields_ = [("cap_samples", ctypes.c_long), ("n_samples", ctypes.c_long),
                ("stride", ctypes.c_long), ("s_t", _D), ("s_x", _D), ("s_mode", _I),
                ("cap_events", ctypes.c_long), ("n_events", ctypes.c_long),
                ("e_t", _D), ("e_g", _D), ("e_xb", _D), ("e_x", _D), ("e_phi", _D),
                ("e_source", _I), ("e_target", _I), ("e_nbag", _I), ("e_rows", _I),
                ("cap_obs", ctypes.c_long), ("n_obs", ctypes.c_long),
                ("o_t", _D), ("o_x", _D), ("o_row", _I), ("o_mode", _I), ("grow", ctypes.c_int)]


class _Result(ctypes.Structure):
    _fields_ = [("status", ctypes.c_int), ("t", ctypes.c_double), ("mode", ctypes.c_int),
                ("n_steps", ctypes.c_long), ("n_rejected", ctypes.c_long),
                ("n_evals", ctypes.c_long), ("detail", ctypes.c_int), ("value", ctypes.c_double)]


@dataclass(frozen=True)
class RawEvents:
    """The bags of one run, as arrays (row indices are the mode's :class:`build.Row` s)."""

    t: np.ndarray
    source: np.ndarray
    target: np.ndarray
    rows: list[np.ndarray]
    values: list[np.ndarray]
    x_before: np.ndarray  # (n, nx)
    x_after: np.ndarray  # (n, nx)
    phi: np.ndarray | None  # (n, nx, nx): state-transition matrix of the segment before


@dataclass(frozen=True)
class RawRun:
    """What the C engine returns for one run."""

    status: Status
    t: float
    mode: int
    z: np.ndarray  # final state (then Phi, column-major, if variational)
    samples_t: np.ndarray
    samples_x: np.ndarray
    samples_mode: np.ndarray
    events: RawEvents
    n_events: int  # events that happened (may exceed the stored ones)
    obs_t: np.ndarray
    obs_x: np.ndarray
    obs_row: np.ndarray
    obs_mode: np.ndarray
    n_steps: int
    n_rejected: int
    n_evals: int
    detail: int
    value: float
    stride: int  # samples kept one in `stride` (1: all)


def _ptr(a: np.ndarray, kind: type) -> object:
    return a.ctypes.data_as(ctypes.POINTER(kind))


class CompiledModel:
    """A hybrid system (with observers, optionally variational) compiled for the engine."""

    def __init__(self, system: HybridSystem, observers: Sequence[Observer] = (),
                 variational: bool = False, library: Path | None = None) -> None:
        """Compile ``system`` (or load ``library``, built for the same system and
        observers *with* the variational equations: the engine integrates them only
        when a run asks, so that library also serves plain runs)."""
        self.system, self.observers, self.variational = system, tuple(observers), variational
        self.layout = build.layout(system, self.observers)
        if library is None:
            library = model_library(system, self.layout, self.observers, variational)
        self.library = library
        lib = ctypes.CDLL(str(self.library))
        lib.shm_get_model.restype = ctypes.c_void_p
        self._model = lib.shm_get_model()
        self._run = lib.sh_run
        self._run.restype = ctypes.c_int
        self._run.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Config), _D, _D, ctypes.c_int,
                              _D, ctypes.POINTER(_Output), ctypes.POINTER(_Result), _D]
        lib.sh_work_size.restype = ctypes.c_long
        lib.sh_work_size.argtypes = [ctypes.c_void_p, ctypes.c_int]
        self.work_size = int(lib.sh_work_size(self._model, int(variational)))
        self._work = np.zeros(self.work_size)
        self._lib = lib
        self._hook = ctypes.c_void_p.in_dll(lib, "sh_poll_hook")
        self._buffers: dict[tuple[int, int, int], tuple[dict[str, np.ndarray],
                                                        dict[str, object]]] = {}

    def bag(self, mode: int, g: np.ndarray, gdot: np.ndarray, event_tol: float,
            guard_tol: float) -> list[int]:
        """The engine's bag of ``mode`` for row values ``g`` and rates ``gdot``."""
        nr = self.layout.nrow
        gg, gd = np.ones(nr), np.zeros(nr)
        gg[:len(g)], gd[:len(gdot)] = g, gdot
        rows = np.zeros(nr, dtype=np.intc)
        fn = self._lib.sh_bag
        fn.restype = ctypes.c_int
        fn.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int, _D, _D, _I]
        n = fn(self._model, event_tol, guard_tol, mode, _ptr(gg, ctypes.c_double),
               _ptr(gd, ctypes.c_double), _ptr(rows, ctypes.c_int))
        return rows[:n].tolist()

    @property
    def nz(self) -> int:
        nx = self.system.nx
        return nx + (nx * nx if self.variational else 0)

    def _buffers_for(self, cap_s: int, cap_e: int,
                     cap_o: int) -> tuple[dict[str, np.ndarray], dict[str, object]]:
        """The output buffers of these capacities and their C pointers (made once: 20
        ctypes casts cost about 10 us a run)."""
        key = (cap_s, cap_e, cap_o)
        hit = self._buffers.get(key)
        if hit is None:
            nx, nr = self.system.nx, self.layout.nrow
            arrays: dict[str, np.ndarray] = {
                "s_t": np.empty(cap_s), "s_x": np.empty(cap_s * nx),
                "s_mode": np.empty(cap_s, np.intc),
                "e_t": np.empty(cap_e), "e_g": np.empty(cap_e * nr),
                "e_x": np.empty(cap_e * nx), "e_xb": np.empty(cap_e * nx),
                "e_phi": np.empty(cap_e * nx * nx if self.variational else 1),
                "e_source": np.empty(cap_e, np.intc), "e_target": np.empty(cap_e, np.intc),
                "e_nbag": np.empty(cap_e, np.intc), "e_rows": np.empty(cap_e * nr, np.intc),
                "o_t": np.empty(cap_o), "o_x": np.empty(cap_o * nx),
                "o_row": np.empty(cap_o, np.intc), "o_mode": np.empty(cap_o, np.intc)}
            pointers = {k: _ptr(v, ctypes.c_int if v.dtype == np.intc else ctypes.c_double)
                        for k, v in arrays.items()}
            hit = (arrays, pointers)
            self._buffers = {key: hit}  # one set at a time: memory stays bounded
        return hit

    def run(self, x0: np.ndarray, p: np.ndarray, mode: int, t_end: float,
            config: EngineConfig, phi0: np.ndarray | None = None) -> RawRun:
        """One run of the engine from ``x0`` in ``mode`` (``-1``: the first mode whose
        domain holds ``x0``) on ``[0, t_end]``.

        Buffers start small and grow eightfold when a run fills one (the run is then
        repeated: it is deterministic), up to ``config.max_samples`` samples and
        ``config.max_events`` events, so memory follows what the run needs.
        """
        cap_s = min(config.max_samples, 4096)
        cap_e = min(config.max_events + 1, 1024)
        while True:
            raw = self._run_once(x0, p, mode, t_end, config, phi0, cap_s, cap_e)
            if raw is not None:
                return raw
            cap_s = min(config.max_samples, 8 * cap_s)
            cap_e = min(config.max_events + 1, 8 * cap_e)

    def _run_once(self, x0: np.ndarray, p: np.ndarray, mode: int, t_end: float,
                  config: EngineConfig, phi0: np.ndarray | None, cap_s: int,
                  cap_e: int) -> RawRun | None:
        nx, nr = self.system.nx, self.layout.nrow
        z0 = np.empty(self.nz)
        z0[:nx] = x0
        if self.variational:
            z0[nx:] = (np.eye(nx) if phi0 is None else np.asarray(phi0)).reshape(-1, order="F")
        cfg = _Config(t_end, config.rtol, config.atol, config.h_max, config.h_min,
                      config.fixed_step or 0.0, config.event_tol, config.guard_tol,
                      config.time_tol, config.zeno_dwell, config.zeno_count,
                      config.cascade_limit(self.layout.guard_rows), config.max_events,
                      config.max_steps, config.max_samples, config.sample_dt,
                      config.interp_points, int(self.variational))
        b, ptr = self._buffers_for(cap_s, cap_e, cap_s)
        out = _Output(cap_s, 0, 1, ptr["s_t"], ptr["s_x"], ptr["s_mode"], cap_e, 0,
                      *(ptr[k] for k in ("e_t", "e_g", "e_xb", "e_x", "e_phi", "e_source",
                                         "e_target", "e_nbag", "e_rows")),
                      cap_s, 0, ptr["o_t"], ptr["o_x"], ptr["o_row"], ptr["o_mode"], 1)
        res = _Result()
        zf = np.empty(self.nz)
        pv = np.ascontiguousarray(p, dtype=float)
        if pv.size == 0:
            pv = np.zeros(1)
        # the command line's Ctrl-C stops a long run within SH_POLL_STEPS steps
        self._hook.value = _POLL_ADDRESS if interrupt.active() else None
        with interrupt.compiled_call():
            self._run(self._model, ctypes.byref(cfg), _ptr(pv, ctypes.c_double),
                      _ptr(z0, ctypes.c_double), int(mode), _ptr(self._work, ctypes.c_double),
                      ctypes.byref(out), ctypes.byref(res), _ptr(zf, ctypes.c_double))
        interrupt.check()  # recorded during the call (raised only now)
        if _STATUS[res.status] is Status.INTERRUPTED:
            raise KeyboardInterrupt
        if _STATUS[res.status] is Status.BUFFER:
            return None
        ns, ne, no = out.n_samples, min(out.n_events, cap_e), min(out.n_obs, cap_s)
        nbag = b["e_nbag"][:ne]
        rows = b["e_rows"][:ne * nr].reshape(ne, nr)
        gvals = b["e_g"][:ne * nr].reshape(ne, nr)
        events = RawEvents(
            b["e_t"][:ne].copy(), b["e_source"][:ne].copy(), b["e_target"][:ne].copy(),
            [rows[i, :nbag[i]].copy() for i in range(ne)],
            [gvals[i, :nbag[i]].copy() for i in range(ne)],
            b["e_xb"][:ne * nx].reshape(ne, nx).copy(),
            b["e_x"][:ne * nx].reshape(ne, nx).copy(),
            b["e_phi"][:ne * nx * nx].reshape(ne, nx, nx).transpose(0, 2, 1).copy()
            if self.variational else None)
        return RawRun(
            _STATUS[res.status], res.t, res.mode, zf,
            b["s_t"][:ns].copy(), b["s_x"][:ns * nx].reshape(ns, nx).copy(),
            b["s_mode"][:ns].astype(int), events, int(out.n_events),
            b["o_t"][:no].copy(), b["o_x"][:no * nx].reshape(no, nx).copy(),
            b["o_row"][:no].astype(int), b["o_mode"][:no].astype(int),
            res.n_steps, res.n_rejected, res.n_evals, res.detail, res.value, out.stride)


_MODELS: dict[tuple, tuple[HybridSystem, CompiledModel]] = {}


def compiled(system: HybridSystem, observers: Sequence[Observer] = (),
             variational: bool = False) -> CompiledModel:
    """The compiled model of ``system``, built once per process (and cached on disk)."""
    keys = tuple(o.key() for o in observers)
    key = (id(system), keys, variational)
    hit = _MODELS.get(key)
    if hit is None or hit[0] is not system:
        # a plain run after a variational one (the return map's FD check) shares its
        # library instead of generating and hashing the model again
        full = None if variational else _MODELS.get((id(system), keys, True))
        library = full[1].library if full is not None and full[0] is system else None
        hit = (system, CompiledModel(system, observers, variational, library))
        _MODELS[key] = hit
    return hit[1]
