"""The cross-check of the C export: the exported C computes what the Python model computes.

:func:`compare_blocks` evaluates every block of the C export on random states and
modes and the same blocks of the Python model (CasADi's virtual machine, and the
simulator's own :mod:`symhop.engine.build` guard rows), and reports the largest error of
each.  The error of a value ``c`` against its Python value ``y`` is the mixed
relative error ``|c - y| / max(1, |y|)``: relative for values above 1 in SI units,
absolute below (guards and inputs cross zero, where a pure relative error is
meaningless).

:func:`compare_closed_loop` runs the C example and :func:`symhop.simulate.simulate`
from the same initial state and compares the apex heights.
"""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from ..engine import DEFAULT, compiled
from ..engine import build as engine_build
from ..hopper.analysis import apex_observer
from ..hopper.system import Hopper
from ..io import write_text
from ..simulate import simulate
from . import c_harness
from .export import ExportResult
from .tables import fill, labels_of, next_mode_table

BLOCK_NAMES: tuple[str, ...] = ("control", "flow", "closedflow", "guards", "gdot", "domain",
                                "energy")


def make(out: Path, *targets: str, jobs: int = 2, cflags: str | None = None) -> None:
    """``make -C out -j jobs targets``; a failed build raises with the compiler output.

    ``cflags`` replaces the Makefile's ``CFLAGS`` (default ``-std=c99 -Wall -Wextra
    -Werror -O2 -ffp-contract=off``).
    """
    extra = [f"CFLAGS={cflags}"] if cflags is not None else []
    proc = subprocess.run(["make", "-s", "-C", str(out), f"-j{jobs}", *extra, *targets],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"make {' '.join(targets)} failed in {out}:\n"
                           f"{proc.stdout}\n{proc.stderr}")


def _harness(export: ExportResult, name: str, template: str,
             cflags: str | None = None) -> Path:
    """Compile ``template`` (check.c or bench.c) against the export's objects.

    It is built by the export's own Makefile (its ``CC``, ``CFLAGS`` and ``LDLIBS``, so
    ``$CC`` and ``-ffp-contract=off`` are the user's build's), plus one link rule read
    from standard input: no second copy of the compile line."""
    src = write_text(export.out / f"{name}.c", fill(template, {
        "P": export.prefix, "PU": export.prefix.upper(),
        "EVENTTOL": repr(DEFAULT.event_tol), "ABSTOL": repr(bag_guard_tol(export.precision))}))
    rule = (f".INTERMEDIATE: {name}.o\n{name}: {name}.o $(LIB_OBJS)\n"
            f"\t$(CC) $(CFLAGS) -o $@ {name}.o $(LIB_OBJS) $(LDLIBS)\n")
    extra = [f"CFLAGS={cflags}"] if cflags is not None else []
    proc = subprocess.run(["make", "-s", "-C", str(export.out), "-f", "Makefile", "-f", "-",
                           *extra, name], input=rule, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {src} failed:\n{proc.stdout}\n{proc.stderr}")
    return export.out / name


@dataclass(frozen=True)
class BlockComparison:
    """Largest mixed relative error of each block, C against Python."""

    precision: str
    n_states: int
    n_modes: int
    errors: dict[str, float]  # elementwise |c - y| / max(1, |y|)
    norm_errors: dict[str, float]  # per record ||c - y||_inf / max(1, ||y||_inf)
    mode_select_mismatches: int
    bag_mismatches: int | None  # None: not checked (float bags use other tolerances)
    next_mismatches: int
    modes_covered: int

    @property
    def max_error(self) -> float:
        return max(self.errors.values())


def bag_guard_tol(precision: str) -> float:
    """The bag's zero tolerance: the engine's in double; in float a localised guard is
    only zero to a few ulps (about 2e-7 m at 0.5 m), so 5 ulps (3e-7)."""
    return DEFAULT.guard_tol if precision == "double" else 3e-7


def random_states(hopper: Hopper, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """``n`` random (mode, x, u): every mode equally likely; ``z`` in [0.2, 0.8] m
    (legs near their rest length 0.5 m, so contact modes see real compressions),
    angles in [-0.5, 0.5] rad, speeds in [-5, 5] m/s and rad/s, ``|u| <= u_max``."""
    rng = np.random.default_rng(seed)
    system = hopper.system
    modes = rng.integers(0, len(system.modes), n)
    lo = np.array([0.2, -0.5, -0.5, -5.0, -5.0, -5.0])
    hi = np.array([0.8, 0.5, 0.5, 5.0, 5.0, 5.0])
    x = lo + (hi - lo) * rng.random((n, system.nx))
    u_max = float(system.params[system.param_names.index("u_max")])
    u = u_max * (2 * rng.random((n, system.nu)) - 1)
    return modes, x, u


def _python_blocks(hopper: Hopper, rows_fn: ca.Function, modes: np.ndarray, x: np.ndarray,
                   u: np.ndarray,
                   p: np.ndarray, n_rows: int, n_domain: int) -> dict[str, np.ndarray]:
    system = hopper.system
    n = len(modes)
    out = {"control": np.zeros((n, system.nu)), "flow": np.zeros((n, system.nx)),
           "closedflow": np.zeros((n, system.nx)), "guards": np.ones((n, n_rows)),
           "gdot": np.zeros((n, n_rows)), "domain": np.ones((n, n_domain)),
           "energy": np.zeros((n, 1))}
    for i, mode in enumerate(system.modes):
        idx = np.flatnonzero(modes == i)
        if not idx.size:
            continue
        X, U, k = x[idx].T, u[idx].T, idx.size
        if mode.feedback is not None:
            out["control"][idx] = np.asarray(mode.feedback.map(k)(X, p)).T
        out["flow"][idx] = np.asarray(mode.flow.map(k)(X, U, p)).T
        out["closedflow"][idx] = np.asarray(system.closed_loop_flow(mode).map(k)(X, p)).T
        g, gd = rows_fn.map(k)(np.full((1, k), i), X, p)
        out["guards"][idx] = np.asarray(g).T
        out["gdot"][idx] = np.asarray(gd).T
        for j, h in enumerate(mode.domain):
            out["domain"][idx, j] = np.asarray(h.map(k)(X, p)).ravel()
        if mode.energy is not None:
            out["energy"][idx, 0] = np.asarray(mode.energy.map(k)(X, p)).ravel()
    return out


def _python_select(hopper: Hopper, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``HybridSystem.mode_of`` for every row of ``x``, vectorised (-1: no mode)."""
    n = len(x)
    chosen = np.full(n, -1)
    for i, mode in enumerate(hopper.system.modes):
        left = np.flatnonzero(chosen < 0)
        if not left.size:
            break
        inside = np.ones(left.size, dtype=bool)
        for h in mode.domain:
            inside &= np.asarray(h.map(left.size)(x[left].T, p)).ravel() >= 0.0
        chosen[left[inside]] = i
    return chosen


def compare_blocks(hopper: Hopper, export: ExportResult, n: int = 10_000,
                   seed: int = 0, cflags: str | None = None) -> BlockComparison:
    """Evaluate every block in C and in Python on ``n`` random (mode, state, input).

    In ``float`` the inputs are rounded to float first and Python evaluates the
    rounded values, so the errors are those of the float arithmetic alone.
    """
    system = hopper.system
    exe = _harness(export, "check", c_harness.CHECK, cflags)
    modes, x, u = random_states(hopper, n, seed)
    p = system.params.copy()
    if export.precision == "float":
        x, u, p = (a.astype(np.float32).astype(float) for a in (x, u, p))
    payload = np.int32(n).tobytes() + p.astype(float).tobytes()
    records = np.zeros(n, dtype=[("m", "<i4"), ("x", "<f8", system.nx), ("u", "<f8", system.nu)])
    records["m"], records["x"], records["u"] = modes, x, u
    proc = subprocess.run([str(exe)], input=payload + records.tobytes(), capture_output=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{exe} failed with exit code {proc.returncode}")
    rows_n = export.functions.n_rows
    n_domain = max([1] + [len(m.domain) for m in system.modes])
    widths = {"control": system.nu, "flow": system.nx, "closedflow": system.nx,
              "guards": rows_n, "gdot": rows_n, "domain": n_domain, "energy": 1, "extra": 2}
    per = sum(widths.values())
    data = np.frombuffer(proc.stdout, dtype="<f8")
    n_labels = len(labels_of(system))
    if data.size != n * per + len(system.modes) * n_labels:
        raise RuntimeError(f"{exe} wrote {data.size} numbers, expected "
                           f"{n * per + len(system.modes) * n_labels}")
    table = data[n * per:].reshape(len(system.modes), n_labels)
    data = data[:n * per].reshape(n, per)
    c_out, col = {}, 0
    for name, width in widths.items():
        c_out[name] = data[:, col:col + width]
        col += width
    lay = engine_build.layout(system)
    rows_fn = next(f for f in engine_build.functions(system, lay, (), False)
                   if f.name().endswith("_fn_rows"))
    py = _python_blocks(hopper, rows_fn, modes, x, u, p, rows_n, n_domain)
    errors = {name: float(np.max(np.abs(c_out[name] - py[name])
                                 / np.maximum(1.0, np.abs(py[name]))))
              for name in BLOCK_NAMES}
    norm_errors = {
        name: float(np.max(np.max(np.abs(c_out[name] - py[name]), axis=1)
                           / np.maximum(1.0, np.max(np.abs(py[name]), axis=1))))
        for name in BLOCK_NAMES}
    select = _python_select(hopper, x, p)
    bag_bad: int | None = None
    if export.precision == "double":
        # the engine's sh_bag on the Python side's rows (the engine library of this
        # process) against the export's P_bag on the C side's rows
        engine = compiled(system)
        bag_bad = 0
        for k in range(n):
            rows = engine.bag(int(modes[k]), py["guards"][k], py["gdot"][k], DEFAULT.event_tol,
                              DEFAULT.guard_tol)
            bag_bad += int(sum(2.0 ** r for r in rows) != c_out["extra"][k, 1])
    return BlockComparison(
        export.precision, n, len(system.modes), errors, norm_errors,
        int(np.sum(select != c_out["extra"][:, 0])), bag_bad,
        int(np.sum(np.array(next_mode_table(system)) != table)),
        len(np.unique(modes)))


@dataclass(frozen=True)
class ClosedLoopComparison:
    """Apex heights of the C example and of :func:`symhop.simulate.simulate`."""

    c_status: str
    py_status: str
    c_apex: list[float]
    py_apex: list[float]
    c_events: int
    py_events: int
    output: str

    @property
    def max_apex_error(self) -> float:
        if len(self.c_apex) != len(self.py_apex):
            return float("inf")
        return max([0.0] + [abs(a - b) for a, b in zip(self.c_apex, self.py_apex)])


def run_example(export: ExportResult, *args: str, cflags: str | None = None) -> str:
    """Build the example and run it with ``args`` (``symhop simulate`` options)."""
    make(export.out, cflags=cflags)
    proc = subprocess.run([str(export.out / export.example), *args], capture_output=True,
                          text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{export.example} {' '.join(args)} failed:\n{proc.stderr}")
    return proc.stdout


def parse_example(text: str) -> tuple[str, list[float], int]:
    """``(status, apex heights, events)`` from the example's output."""
    status = re.search(r"^status: (\w+)", text, re.M)
    apex = re.search(r"^apex heights \[m\]:(.*)$", text, re.M)
    events = re.search(r"^events: (\d+)", text, re.M)
    if not (status and apex and events):
        raise ValueError(f"not the output of the C example:\n{text}")
    values = [] if apex.group(1).strip() == "none" else [
        float(v) for v in apex.group(1).split(",")]
    return status.group(1), values, int(events.group(1))


def compare_closed_loop(hopper: Hopper, export: ExportResult, height: float = 3.5,
                        theta0: float = 0.0, phi0: float = 0.0, zdot0: float = 0.0,
                        t_end: float = 5.0, step: float | None = None,
                        cflags: str | None = None) -> ClosedLoopComparison:
    """Run the C example and the Python simulator from the same state (the same engine
    and apex observer in both)."""
    args = ["--height", repr(height), "--theta0", repr(theta0), "--phi0", repr(phi0),
            "--zdot0", repr(zdot0), "--t-end", repr(t_end)]
    if step is not None:
        args += ["--step", repr(step)]
    text = run_example(export, *args, cflags=cflags)
    c_status, c_apex, c_events = parse_example(text)
    x0 = hopper.initial_state(height, theta0, phi0, zdot0)
    traj = simulate(hopper.system, x0, t_end, step=step, observers=(apex_observer(hopper),))
    iz = hopper.system.state_names.index("z")
    return ClosedLoopComparison(c_status, traj.status.value, c_apex,
                                [float(o.x[iz]) for o in traj.observations], c_events,
                                len(traj.events), text)
