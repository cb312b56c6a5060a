"""Generate and compile the C of a hybrid system for the engine (and for the C export).

A model's C is CasADi-generated code for four switched functions plus its tables:

* ``flow(m, x, p) -> xdot``: the closed loop of mode ``m`` (:meth:`HybridSystem.closed_loop_flow`);
* ``rows(m, x, p) -> (g, gdot)``: the mode's guard rows, then constraints, then
  observers, padded with ``1`` to ``nrow``; ``gdot`` is the derivative along the flow;
* ``reset(k, x, p) -> x+``: guard ``k``'s reset (the identity where it has none);
* ``vflow(m, z, p) -> zdot`` (only for variational runs): ``z = (x, vec Phi)``,
  ``zdot = (F, dF/dx Phi)``.

The tables say what each row is (``ROW_GUARD``, ...), which guard or constraint it
belongs to, each guard's event label and reset, and the supervisor's transition
``(mode, label) -> target`` (:class:`symhop.devs.Supervisor`'s ``delta_ext`` as a table).
The library is ``sh_engine.c`` (shipped unchanged by ``symhop codegen``) compiled with
the model's C: :mod:`symhop.engine.library` compiles and caches it.
"""

from __future__ import annotations

import functools
import os
import re
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Sequence

import casadi as ca

from ..devs import Supervisor, SupervisorError
from ..hybrid import HybridSystem
from .observers import Observer

ROW_NONE, ROW_GUARD, ROW_CONSTRAINT, ROW_OBSERVER, ROW_TERMINAL = range(5)


class BuildError(RuntimeError):
    """The model's C could not be generated or compiled; the message says why."""


@dataclass(frozen=True)
class Row:
    """One row of a mode's watch vector."""

    kind: int
    ref: int  # guard index in system.guards, constraint index in the mode, observer index
    name: str


@dataclass(frozen=True)
class Layout:
    """The rows of every mode and the tables of a system with its observers."""

    rows: tuple[tuple[Row, ...], ...]  # per mode
    nrow: int
    labels: tuple[str, ...]
    label_next: tuple[tuple[int, ...], ...]  # [mode][label] -> target mode or -1

    @functools.cached_property
    def guard_rows(self) -> int:
        """The most guard and constraint rows of one mode (the cascade limit's unit)."""
        return max((sum(r.kind in (ROW_GUARD, ROW_CONSTRAINT) for r in rows)
                    for rows in self.rows), default=0)


def check_observers(system: HybridSystem, observers: Sequence[Observer]) -> None:
    """Raise ``ValueError`` (one line, naming the observer) unless every observer is a
    scalar ``w(x, p)`` of this system's sizes watched in modes the system has: otherwise
    CasADi would fail deep inside code generation with a message about a matrix."""
    nx, npar = len(system.state_names), len(system.param_names)
    names = {m.name for m in system.modes}
    for o in observers:
        f = o.function
        sizes = tuple(f.nnz_in(i) for i in range(f.n_in()))
        if sizes != (nx, npar) or f.n_out() != 1 or f.nnz_out(0) != 1:
            outs = tuple(f.nnz_out(i) for i in range(f.n_out()))
            raise ValueError(
                f"observer {o.name!r}: its function must be w(x[{nx}], p[{npar}]) -> scalar "
                f"for system {system.name!r}, got inputs of sizes {sizes} and outputs {outs}")
        unknown = sorted(set(o.modes or ()) - names)
        if unknown:
            raise ValueError(f"observer {o.name!r}: unknown mode(s) {', '.join(unknown)}; "
                             f"the modes are {', '.join(sorted(names))}")


def layout(system: HybridSystem, observers: Sequence[Observer] = ()) -> Layout:
    """The row layout of ``system`` (the one order every caller uses)."""
    check_observers(system, observers)
    index = {g.name: k for k, g in enumerate(system.guards)}
    per_mode = []
    for m in system.modes:
        rows = [Row(ROW_GUARD, index[g.name], g.name) for g in system.guards_from(m.name)]
        rows += [Row(ROW_CONSTRAINT, j, c.name) for j, c in enumerate(m.constraints)]
        rows += [Row(ROW_TERMINAL if o.terminal else ROW_OBSERVER, j, o.name)
                 for j, o in enumerate(observers) if o.applies_to(m.name)]
        per_mode.append(tuple(rows))
    nrow = max(1, max(len(r) for r in per_mode))
    labels = tuple(sorted({g.label for g in system.guards}))
    supervisor = Supervisor(system, system.modes[0].name)

    def target(mode: str, label: str) -> int:
        try:  # the supervisor's delta_ext, tabulated: one copy of the transition rule
            return system.mode_index(supervisor.delta_ext(mode, 0.0, (label,)))
        except SupervisorError:
            return -1

    label_next = tuple(tuple(target(m.name, lab) for lab in labels) for m in system.modes)
    return Layout(tuple(per_mode), nrow, labels, label_next)


def _row_functions(system: HybridSystem, lay: Layout, observers: Sequence[Observer],
                   x: ca.SX, p: ca.SX) -> list[ca.Function]:
    out = []
    for i, mode in enumerate(system.modes):
        f = system.closed_loop_flow(mode)(x, p)
        exprs = []
        for row in lay.rows[i]:
            if row.kind == ROW_GUARD:
                exprs.append(system.guards[row.ref].function(x, p))
            elif row.kind == ROW_CONSTRAINT:
                exprs.append(mode.constraints[row.ref].function(x, p))
            else:
                exprs.append(observers[row.ref].function(x, p))
        exprs += [ca.SX(1.0)] * (lay.nrow - len(exprs))
        g = ca.vertcat(*exprs)
        out.append(ca.Function(f"rows_{i}", [x, p], ca.cse([ca.densify(g),
                                                             ca.densify(ca.jtimes(g, x, f))])))
    return out


def functions(system: HybridSystem, lay: Layout, observers: Sequence[Observer],
              variational: bool, prefix: str = "shm") -> list[ca.Function]:
    """The switched CasADi functions of the model C (see the module docstring)."""
    nx, npar = system.nx, system.npar
    x = ca.SX.sym("x", nx)
    p = ca.SX.sym("p", npar)
    # outputs are dense: the C wrappers read every entry (CasADi writes nonzeros only)
    # common subexpressions merged (the symhop law's leg weights appear twice per leg)
    flows = [ca.Function(f"flow_{i}", [x, p],
                         [ca.cse(ca.densify(system.closed_loop_flow(m)(x, p)))])
             for i, m in enumerate(system.modes)]
    rows = _row_functions(system, lay, observers, x, p)
    resets = [ca.Function(f"reset_{k}", [x, p],
                          [ca.densify(g.reset(x, p) if g.reset is not None else x)])
              for k, g in enumerate(system.guards)]
    if not resets:
        resets = [ca.Function("reset_none", [x, p], [x])]
    ndom = max([1] + [len(m.domain) for m in system.modes])
    domains = []
    for i, m in enumerate(system.modes):
        hs = [h(x, p) for h in m.domain] + [ca.SX(1.0)] * (ndom - len(m.domain))
        domains.append(ca.Function(f"domain_{i}", [x, p], [ca.densify(ca.vertcat(*hs))]))
    out = [ca.Function.conditional(f"{prefix}_fn_flow", flows, flows[0]),
           ca.Function.conditional(f"{prefix}_fn_domain", domains, domains[0]),
           ca.Function.conditional(f"{prefix}_fn_rows", rows, rows[0]),
           ca.Function.conditional(f"{prefix}_fn_reset", resets, resets[0])]
    if variational:
        phi = ca.SX.sym("phi", nx, nx)
        z = ca.vertcat(x, ca.vec(phi))
        vflows = []
        for i, f in enumerate(flows):
            fx = f(x, p)
            dz = ca.vertcat(fx, ca.vec(ca.mtimes(ca.jacobian(fx, x), phi)))
            vflows.append(ca.Function(f"vflow_{i}", [z, p], [ca.cse(ca.densify(dz))]))
        out.append(ca.Function.conditional(f"{prefix}_fn_vflow", vflows, vflows[0]))
    for f in out:
        for i in range(f.n_out()):
            if f.nnz_out(i) != f.numel_out(i):
                raise BuildError(f"{f.name()}: output {i} is sparse; the engine reads dense C")
    return out


def _ints(name: str, values: Sequence[int]) -> str:
    body = ", ".join(str(int(v)) for v in values) or "0"
    return f"static const int {name}[] = {{{body}}};\n"


def _wrapper(fn: ca.Function, cname: str, args: str, ins: Sequence[str],
             outs: Sequence[str], index: str) -> str:
    """A C function with the engine's signature around a CasADi function (static work)."""
    sz = {k: max(getattr(fn, f"sz_{k}")(), 1) for k in ("arg", "res", "iw", "w")}
    lines = [f"static int {cname}({args}) {{",
             f"  static const casadi_real *arg[{sz['arg']}];",
             f"  static casadi_real *res[{sz['res']}];",
             f"  static casadi_int iw[{sz['iw']}];",
             f"  static casadi_real w[{sz['w']}];",
             f"  casadi_real index = (casadi_real) {index};",
             "  arg[0] = &index;"]
    lines += [f"  arg[{i + 1}] = {a};" for i, a in enumerate(ins)]
    lines += [f"  res[{i}] = {o};" for i, o in enumerate(outs)]
    lines += [f"  return {fn.name()}(arg, res, iw, w, 0);", "}", ""]
    return "\n".join(lines)


def model_source(system: HybridSystem, lay: Layout, funcs: Sequence[ca.Function],
                 prefix: str = "shm") -> str:
    """The C tables and wrappers of a model (appended to its CasADi-generated code)."""
    nm = len(system.modes)
    ndom = max([1] + [len(m.domain) for m in system.modes])
    kinds, refs = [], []
    for rows in lay.rows:
        padded = list(rows) + [Row(ROW_NONE, -1, "")] * (lay.nrow - len(rows))
        kinds += [r.kind for r in padded]
        refs += [r.ref for r in padded]
    label_of = {lab: i for i, lab in enumerate(lay.labels)}
    src = ['#include "sh_engine.h"', ""]
    src.append(_ints(f"{prefix}_row_kind", kinds))
    src.append(_ints(f"{prefix}_row_ref", refs))
    src.append(_ints(f"{prefix}_guard_label", [label_of[g.label] for g in system.guards]))
    src.append(_ints(f"{prefix}_guard_reset", [g.reset is not None for g in system.guards]))
    src.append(_ints(f"{prefix}_label_next", [t for row in lay.label_next for t in row]))
    names = {f.name(): f for f in funcs}
    src.append(_wrapper(names[f"{prefix}_fn_flow"], f"{prefix}_flow",
                        "int mode, const sh_real *x, const sh_real *p, sh_real *xdot",
                        ["x", "p"], ["xdot"], "mode"))
    src.append(_wrapper(names[f"{prefix}_fn_rows"], f"{prefix}_rows",
                        "int mode, const sh_real *x, const sh_real *p, sh_real *g, "
                        "sh_real *gdot", ["x", "p"], ["g", "gdot"], "mode"))
    src.append(_wrapper(names[f"{prefix}_fn_reset"], f"{prefix}_reset",
                        "int guard, const sh_real *x, const sh_real *p, sh_real *xplus",
                        ["x", "p"], ["xplus"], "guard"))
    src.append(_wrapper(names[f"{prefix}_fn_domain"], f"{prefix}_domain",
                        "int mode, const sh_real *x, const sh_real *p, sh_real *h",
                        ["x", "p"], ["h"], "mode"))
    vflow = "0"
    if f"{prefix}_fn_vflow" in names:
        src.append(_wrapper(names[f"{prefix}_fn_vflow"], f"{prefix}_vflow",
                            "int mode, const sh_real *z, const sh_real *p, sh_real *zdot",
                            ["z", "p"], ["zdot"], "mode"))
        vflow = f"{prefix}_vflow"
    src.append(
        f"const sh_model {prefix}_model = {{{system.nx}, {system.npar}, {lay.nrow}, {nm}, "
        f"{len(system.guards)}, {len(lay.labels)}, {ndom}, {prefix}_row_kind, "
        f"{prefix}_row_ref, {prefix}_guard_label, {prefix}_guard_reset, {prefix}_label_next, "
        f"{prefix}_flow, {vflow}, {prefix}_rows, {prefix}_reset, {prefix}_domain}};\n")
    src.append(f"const sh_model *{prefix}_get_model(void) {{ return &{prefix}_model; }}\n")
    return "\n".join(src)


def casadi_source(funcs: Sequence[ca.Function], name: str = "sh_model_fns.c") -> str:
    """CasADi's C for ``funcs`` (one translation unit, no header), warning-free under
    ``-std=c99 -Wall -Wextra -Werror`` (:func:`silence_unused`)."""
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(name, {"with_header": False, "casadi_int": "long long"})
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + os.sep)
        return fast_math(silence_unused(Path(tmp, name).read_text()))


_TANH = re.compile(r"\btanh\(")


def fast_math(source: str) -> str:
    """Make CasADi's double-precision C call ``sh_tanh`` (``c/sh_math.h``) for ``tanh``.

    ``sh_tanh`` is within 1.5 ulp of tanh (``tests/test_sh_math.py``) at about half of
    glibc's cost; every model's C, in the engine and in the ``symhop codegen`` folder,
    goes through here, so both evaluate the same function."""
    if not _TANH.search(source):
        return source
    source = source.replace("#include <math.h>\n", '#include <math.h>\n#include "sh_math.h"\n', 1)
    if '#include "sh_math.h"' not in source:
        raise BuildError("generated C has no '#include <math.h>' to put sh_math.h after")
    return _TANH.sub("sh_tanh(", source)


_DEF = re.compile(r"^(?:static |CASADI_SYMBOL_EXPORT )?[A-Za-z_][\w \*]*?\b(\w+)\(([^)]*)\) \{$")


def silence_unused(source: str) -> str:
    """Add ``(void)name;`` for every parameter a generated function does not use.

    A function is a line ``<type> name(<params>) {`` up to the next line ``}`` at
    column 0 (the layout CasADi emits); parameters are found by name in its body.
    """
    lines = source.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        out.append(line)
        match = _DEF.match(line)
        if not match or match.group(2).strip() in ("", "void"):
            i += 1
            continue
        end = i + 1
        while end < len(lines) and lines[end] != "}":
            end += 1
        body = "\n".join(lines[i + 1:end])
        unused = []
        for param in match.group(2).split(","):
            name = re.findall(r"(\w+)\s*$", param.strip())
            if name and not re.search(rf"\b{name[0]}\b", body):
                unused.append(name[0])
        if unused:
            out.append("  " + " ".join(f"(void){n};" for n in unused))
        i += 1
    return "\n".join(out)


def tableau_header() -> str:
    """``sh_tableau.h``: SciPy's DOP853 coefficients as C arrays (the one tableau).

    The file ships in ``symhop/engine/c`` (importing scipy.integrate costs seconds at
    every start); ``tests/test_engine.py`` checks that it is exactly this text."""
    from scipy.integrate._ivp import dop853_coefficients as d

    def arr(name: str, values: object, shape: str) -> str:
        import numpy as np

        v = np.asarray(values, dtype=float)
        if v.ndim == 1:
            body = ", ".join(repr(float(a)) for a in v)
        else:
            body = ",\n  ".join("{" + ", ".join(repr(float(a)) for a in row) + "}" for row in v)
        return f"static const double {name}{shape} = {{\n  {body}\n}};\n"

    s, se = d.N_STAGES, d.N_STAGES_EXTENDED
    return "\n".join([
        "/* sh_tableau.h -- DOP853 coefficients, generated from",
        " * scipy.integrate._ivp.dop853_coefficients by symhop.engine.build. */",
        "#ifndef SH_TABLEAU_H", "#define SH_TABLEAU_H",
        f"#define SH_S {s}", f"#define SH_SE {se}",
        arr("SH_A", d.A, f"[{se}][{se}]"), arr("SH_B", d.B, f"[{s}]"),
        arr("SH_C", d.C, f"[{se}]"), arr("SH_E3", d.E3, f"[{s + 1}]"),
        arr("SH_E5", d.E5, f"[{s + 1}]"), arr("SH_D", d.D, f"[4][{se}]"),
        "#endif", ""])


def engine_sources() -> dict[str, str]:
    """The engine's own C files, exactly as compiled here and shipped by codegen."""
    pkg = resources.files("symhop.engine") / "c"
    return {name: (pkg / name).read_text()
            for name in ("sh_engine.h", "sh_engine.c", "sh_tableau.h", "sh_math.h")}


def config_source(prefix: str) -> str:
    """``<prefix>_engine_defaults``: :data:`symhop.engine.DEFAULT` as C (the one copy of
    the engine's numbers; the cascade limit uses the model's own row count)."""
    from .config import DEFAULT

    c = DEFAULT
    return "\n".join([
        f"void {prefix}_engine_defaults(sh_config *c, double t_end) {{",
        "  c->t_end = t_end;",
        f"  c->rtol = {c.rtol!r}; c->atol = {c.atol!r};",
        f"  c->h_max = {c.h_max!r}; c->h_min = {c.h_min!r}; c->fixed_step = 0.0;",
        f"  c->event_tol = {c.event_tol!r}; c->guard_tol = {c.guard_tol!r}; "
        f"c->time_tol = {c.time_tol!r};",
        f"  c->zeno_dwell = {c.zeno_dwell!r}; c->zeno_count = {c.zeno_count}L;",
        f"  c->cascade_limit = {c.cascade_per_row}L * {prefix}_GUARD_ROWS + "
        f"{c.cascade_per_row}L;",
        f"  c->max_events = {c.max_events}L; c->max_steps = {c.max_steps}L;",
        f"  c->max_samples = {c.max_samples}L; c->sample_dt = {c.sample_dt!r};",
        f"  c->interp_points = {c.interp_points}; c->variational = 0;",
        "}", ""])


def export_sources(system: HybridSystem, observers: Sequence[Observer],
                   prefix: str) -> dict[str, str]:
    """The engine and the model as C files for ``symhop codegen``: the engine's own files
    unchanged, and ``<prefix>_engine.{h,c}`` with the model exactly as
    :class:`~symhop.engine.CompiledModel` compiles it (only the prefix differs)."""
    lay = layout(system, observers)
    eng = f"{prefix}_eng"
    funcs = functions(system, lay, observers, variational=False, prefix=eng)
    files = engine_sources()
    up = prefix.upper()
    files[f"{prefix}_engine.h"] = "\n".join([
        f"/* {prefix}_engine.h -- the engine model of \"{system.name}\" (symhop codegen).",
        " * The same C as symhop.engine compiles for Python; do not edit. */",
        f"#ifndef {up}_ENGINE_H", f"#define {up}_ENGINE_H", '#include "sh_engine.h"',
        f"#define {up}_ENGINE_NX {system.nx}", f"#define {up}_ENGINE_NROW {lay.nrow}",
        f"/* {', '.join(r.name for r in lay.rows[0])} ... : rows per mode, see the .c */",
        f"extern const sh_model {eng}_model;",
        "/* symhop.engine.DEFAULT: tolerances and limits */",
        f"void {prefix}_engine_defaults(sh_config *c, double t_end);",
        "#endif", ""])
    body = model_source(system, lay, funcs, prefix=eng)
    files[f"{prefix}_engine.c"] = (
        casadi_source(funcs, f"{prefix}_engine.c") + "\n" + body
        + f"\n#define {prefix}_GUARD_ROWS {lay.guard_rows}\n" + config_source(prefix))
    return files
