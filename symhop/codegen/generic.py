"""The C export of any hybrid system: blocks, supervisor tables, engine, example, Makefile.

:func:`export_system` is the one writer of an export folder; :func:`symhop.codegen.
export_hopper` and :func:`symhop.codegen.model.export_model` call it with their example
program (``main.c``), its observers and the values its template needs.  The folder is
built whole in a sibling and renamed into place, with its manifest
(:mod:`symhop.codegen.folder`).
"""

from __future__ import annotations

import textwrap
from dataclasses import replace
from pathlib import Path
from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from ..engine import build as engine_build
from ..engine import compiled
from ..engine.observers import Observer
from ..hybrid import HybridSystem
from ..io import write_text
from ..validate import ATOL_RANGE, RTOL_RANGE
from . import c_example, c_supervisor
from .export import (
    ExportResult,
    FunctionSet,
    build_functions,
    c_array,
    c_real,
    check_precision,
    check_prefix,
    generate_casadi,
    generate_unit,
)
from .folder import export_folder, write_manifest
from .tables import branch_bits, contact_bits, fill, label_count, supervisor_tables

EXAMPLE = "closed_loop"


def wrap(text: str, indent: str, width: int = 76) -> str:
    """``text`` wrapped for a C comment, continuation lines starting with ``indent``."""
    lines = textwrap.wrap(text, width - len(indent))
    return ("\n" + indent).join(lines)


def block_sizes(fs: FunctionSet) -> str:
    """The header's table of work-array sizes: per block kind, the largest over modes."""
    rows = []
    for kind in fs.kinds:
        blocks = [b for b in fs.blocks if b.kind == kind]
        sz = {w: max(getattr(b, f"sz_{w}") for b in blocks) for w in ("arg", "res", "iw", "w")}
        rows.append(f" *   {fs.prefix}_{kind}_*: sz_arg {sz['arg']}, sz_res {sz['res']}, "
                    f"sz_iw {sz['iw']}, sz_w {sz['w']} (largest of {len(blocks)})")
    return "\n".join(rows)


def mode_list(system: HybridSystem) -> str:
    """The header's list of modes: index, name, contact set, label, rows."""
    lines = []
    for i, mode in enumerate(system.modes):
        contact = "{" + ", ".join(c for c in system.contact_names if c in mode.contact) + "}"
        lines.append(f" *   {i:2d}: {mode.name:<24s} contact {contact:<18s} label "
                     f"{mode.label}, {len(system.guards_from(mode.name))} + "
                     f"{len(mode.constraints)} rows")
    return "\n".join(lines)


def export_system(system: HybridSystem, out: str | Path, *, precision: str, prefix: str,
                  command: str, force: bool, param_low: Sequence[float],
                  param_high: Sequence[float], observers: Sequence[Observer],
                  main_template: str, main_values: Mapping[str, object],
                  selector: ca.Function | None = None) -> ExportResult:
    """Write the C export of ``system`` into ``out`` (see the module docstring).

    ``selector`` (optional) is ``s(x, p)``: ``s[j] > 0`` guesses contact element ``j``
    down, ``s[n_contacts + k] < 0`` guesses switch ``k`` on its ``-1`` branch; with it
    ``P_mode_select`` is a table look-up confirmed by one domain check.  A second output
    ``exact(x, p)`` (optional) is ``> 0`` where the law *proves* that the guessed mode's
    domain holds (e.g. :meth:`symhop.hopper.ours.SymhopController.exact_guess`); there
    the domain check, which evaluates the law, is skipped.

    ``param_low`` / ``param_high`` are the accepted parameter ranges the example checks
    ``--param`` against; ``observers`` are the engine observers the example reads;
    ``main_template`` is the example program, filled with the common values and
    ``main_values``.
    """
    precision = check_precision(precision)
    prefix = check_prefix(prefix)
    out = Path(out)
    with export_folder(out, force) as stage:  # built whole in a sibling, then renamed
        staged = _write(system, stage, precision, prefix, command, np.asarray(param_low),
                        np.asarray(param_high), observers, main_template, main_values, selector)
        names = [f.name for f in staged.files]
        products = [n[:-2] + ".o" for n in names if n.endswith(".c")] + [EXAMPLE]  # of `make`
        write_manifest(stage, names + products)
    return replace(staged, out=out, files=tuple(out / f.name for f in staged.files))


def _write(system: HybridSystem, out: Path, precision: str, prefix: str, command: str,
           low: np.ndarray, high: np.ndarray, observers: Sequence[Observer],
           main_template: str, main_values: Mapping[str, object],
           selector: ca.Function | None = None) -> ExportResult:
    """Write the export's files into ``out`` (the staging folder of :func:`export_system`)."""
    fs = build_functions(system, prefix)
    files = generate_casadi(fs, out, precision)
    units = []
    if selector is not None:
        files += generate_unit(f"{prefix}_select", [selector], out, precision)
        units.append(f"{prefix}_select")
    engine_files = engine_build.export_sources(system, observers, prefix)
    work = compiled(system, observers).work_size
    work_bytes = (8 if precision == "double" else 4) * fs.max_size("w") + 4 * fs.max_size(
        "iw") + 8 * (fs.max_size("arg") + fs.max_size("res"))
    values: dict[str, object] = {
        "P": prefix, "PU": prefix.upper(), "SYSTEM": system.name, "COMMAND": command,
        "STATES": ", ".join(system.state_names), "INPUTS": ", ".join(system.input_names),
        "PARAMS": wrap(", ".join(system.param_names), " *             "), "REAL": precision,
        "NX": system.nx, "NU": system.nu, "NP": system.npar, "NMODES": len(system.modes),
        "NROWS": fs.n_rows, "NDOMAIN": fs.n_domain, "NLABELS": label_count(system),
        "NCONTACTS": len(system.contact_names),
        "NSWITCHES": max([0] + [len(m.branch) for m in system.modes]),
        "ISFLOAT": int(precision == "float"),
        "SZARG": fs.max_size("arg"), "SZRES": fs.max_size("res"), "SZIW": fs.max_size("iw"),
        "SZW": fs.max_size("w"), "WORKBYTES": work_bytes, "BLOCKSIZES": block_sizes(fs),
        "MODELIST": mode_list(system),
        "TABLES": supervisor_tables(system, fs, system.contact_names, low, high),
        "WORKSIZE": work, "EXAMPLE": EXAMPLE,
        # the ranges symhop simulate accepts (symhop.validate), checked by the example
        "RTOLLOW": c_real(RTOL_RANGE[0]), "RTOLHIGH": c_real(RTOL_RANGE[1]),
        "ATOLLOW": c_real(ATOL_RANGE[0]), "ATOLHIGH": c_real(ATOL_RANGE[1]), **main_values,
    }
    values.update(select_code(system, prefix, selector))
    values.update({k: fill(v, values) for k, v in c_supervisor.dispatchers(prefix).items()})
    headers = [f"{prefix}_{kind}.h" for kind in fs.kinds] + [f"{u}.h" for u in units]
    values["INCLUDES"] = "\n".join(f'#include "{h}"' for h in headers)
    values["OBJECTS"] = " ".join([f"{prefix}_{kind}.o" for kind in fs.kinds]
                                 + [f"{u}.o" for u in units]
                                 + [f"{prefix}.o", f"{prefix}_engine.o", "sh_engine.o"])
    values["HEADERS"] = " ".join(headers + [f"{prefix}.h", f"{prefix}_engine.h", "sh_engine.h",
                                            "sh_tableau.h", "sh_math.h"])
    sources: Mapping[str, str] = {
        f"{prefix}.h": c_supervisor.HEADER, f"{prefix}.c": c_supervisor.SOURCE,
        "main.c": main_template, "Makefile": c_example.MAKEFILE,
    }
    for name, template in sources.items():
        files.append(write_text(out / name, fill(template, values)))
    for name, text in engine_files.items():
        files.append(write_text(out / name, text))
    return ExportResult(out, precision, tuple(files), fs, work_bytes, EXAMPLE)


def select_code(system: HybridSystem, prefix: str,
                selector: ca.Function | None) -> dict[str, str]:
    """The ``$SELECTGUESS`` / ``$SELECTFIRST`` C of ``P_mode_select`` (empty without a
    selector): the table ``mode of (contact bits | branch bits << n_contacts)`` and the
    guess that reads it."""
    if selector is None:
        return {"SELECTGUESS": "", "SELECTFIRST": ""}
    nc = len(system.contact_names)
    ns = max([0] + [len(m.branch) for m in system.modes])
    table = [-1] * (1 << (nc + ns))
    for i, mode in enumerate(system.modes):
        key = contact_bits(mode, system.contact_names) | (branch_bits(mode) << nc)
        if table[key] < 0:
            table[key] = i
    p = prefix
    exact = selector.n_out() > 1
    nx, npar = system.nx, system.npar
    finite = ["/* Every entry of x and p finite (the fast path trusts no NaN or inf): a NaN",
              "   or inf anywhere makes the sum non-finite (so does an overflow of the sum,",
              "   which only sends the call to the domain check). */",
              f"static int {p}_all_finite(const casadi_real *x, const casadi_real *p) {{",
              "  casadi_real sum = 0;",
              "  int j;",
              f"  for (j = 0; j < {nx}; ++j) sum += x[j];",
              f"  for (j = 0; j < {npar}; ++j) sum += p[j];",
              "  return isfinite(sum);",
              "}", ""] if exact else []
    guess = "\n".join([*finite,
        f"static const int {p}_mode_by_bits[{len(table)}] = {{"
        + c_array([str(v) for v in table], 16, "  ") + "};",
        "",
        "/* The mode of the contact and branch bits that P_select guesses, or -1. */",
        f"static int {p}_guess(const casadi_real *x, const casadi_real *p"
        + (", casadi_real *exact) {" if exact else ") {"),
        "  static const casadi_real *arg[2];",
        f"  static casadi_real *res[{2 if exact else 1}];",
        f"  static int iw[{max(1, selector.sz_iw())}];",
        f"  static casadi_real sw[{max(1, selector.sz_w())}];",
        f"  casadi_real s[{max(1, selector.numel_out(0))}];",
        "  unsigned key = 0;",
        "  int j;",
        "  arg[0] = x; arg[1] = p; res[0] = s;",
        *(["  res[1] = exact;"] if exact else []),
        f"  if ({selector.name()}(arg, res, iw, sw, 0) != 0) return -1;",
        f"  for (j = 0; j < {nc}; ++j) if (s[j] > 0) key |= 1u << j;",
        f"  for (j = 0; j < {ns}; ++j) if (s[{nc} + j] < 0) key |= 1u << ({nc} + j);",
        f"  return {p}_mode_by_bits[key];",
        "}", ""])
    if exact:
        first = "\n".join([
            "  {",
            "    casadi_real exact[1] = {0};",
            f"    i = {p}_guess(x, p, exact);",
            "    /* the law proves the guess's domain where exact > 0 and every input is",
            "       finite: no domain check (which evaluates the law) */",
            f"    if (i >= 0 && ((exact[0] > 0 && {p}_all_finite(x, p)) ||",
            f"                   {p}_inside(i, x, p, w) == 1))",
            "      return i;",
            "  }"])
    else:
        first = "\n".join([
            f"  i = {p}_guess(x, p);",
            f"  if (i >= 0 && {p}_inside(i, x, p, w) == 1) return i;"])
    return {"SELECTGUESS": guess, "SELECTFIRST": first}
