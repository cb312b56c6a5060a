"""Export a hybrid system as self-contained C99: CasADi-generated blocks plus tables.

Every block is a CasADi function with named ports, called ``<model>_<block>_<what>``
where ``<what>`` is the mode tag ``m<i>`` (``i`` = index in ``system.modes``):

======================  =========================  ======================================
C function              ports                      maths
======================  =========================  ======================================
``P_control_m<i>``      ``(x, p) -> (u)``          feedback law ``u = k_i(x, p)``
``P_flow_m<i>``         ``(x, u, p) -> (xdot)``    open-loop flow ``f_i(x, u, p)``
``P_closedflow_m<i>``   ``(x, p) -> (xdot)``       closed loop ``f_i(x, k_i(x, p), p)``
``P_guards_m<i>``       ``(x, p) -> (g, gdot)``    guard rows, then constraint rows, padded
                                                   with ``1`` to ``P_NROWS``; ``gdot`` is
                                                   their derivative along the closed loop
``P_domain_m<i>``       ``(x, p) -> (h)``          domain functions, ``x`` in the mode iff
                                                   ``h >= 0`` (padded with ``1``)
``P_energy_m<i>``       ``(x, p) -> (E)``          ``mode.energy`` (``0`` if ``None``)
``P_reset_g<k>``        ``(x, p) -> (xplus)``      reset of guard ``k`` (only if it has one)
======================  =========================  ======================================

The guard rows are exactly those of :mod:`symhop.engine.build` (same order, same padding),
so the C supervisor and simulator see what :func:`symhop.simulate.simulate` sees.

CasADi's generated C leaves the unused ``iw``, ``w``, ``mem`` parameters of its
functions unnamed-in-use, which ``-Wextra`` reports; :func:`silence_unused`
adds ``(void)name;`` to each such function so the code compiles with
``-Wall -Wextra -Werror`` without pragmas.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import casadi as ca

from ..engine.build import fast_math, silence_unused
from ..hybrid import HybridSystem
from ..io import write_text

PRECISIONS: tuple[str, ...] = ("double", "float")
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Block:
    """One exported CasADi function and its work-array sizes (``f.sz_*()``)."""

    name: str
    kind: str  # control, flow, closedflow, guards, domain, energy, reset
    mode: int  # mode index, or guard index for a reset
    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int


@dataclass(frozen=True)
class FunctionSet:
    """The CasADi functions of a system, ready for :class:`casadi.CodeGenerator`."""

    prefix: str
    functions: tuple[ca.Function, ...]
    blocks: tuple[Block, ...]
    n_rows: int
    n_domain: int
    rows: tuple[tuple[tuple[str, str], ...], ...]  # per mode: ("guard"|"constraint", name)

    @property
    def kinds(self) -> tuple[str, ...]:
        """The block kinds present, in :data:`KINDS` order."""
        present = {b.kind for b in self.blocks}
        return tuple(k for k in KINDS if k in present)

    def max_size(self, what: str) -> int:
        """Largest ``sz_<what>`` over all blocks, at least 1 (C99 has no empty arrays)."""
        return max([1] + [getattr(b, f"sz_{what}") for b in self.blocks])


#: the C names and files of an export that are not the model's: the engine's ``sh_*``
#: (``sh_engine.c``, ``sh_run``...) and CasADi's ``casadi_*`` helpers (a prefix in these
#: namespaces, or equal to ``sh`` or ``casadi``, would overwrite or redefine them:
#: ``--prefix sh`` wrote its ``sh_engine.c`` over the engine's), and the example's
#: ``main.c`` (prefix ``main``).  Compared without case (a case-blind file system).
RESERVED_NAMESPACES: tuple[str, ...] = ("sh", "casadi")
RESERVED_NAMES: tuple[str, ...] = ("sh", "casadi", "main")


def check_prefix(prefix: str) -> str:
    """Validate a C identifier prefix (the ``<model>`` of every exported name): a C
    identifier of at most 40 characters, not reserved (:data:`RESERVED_NAMES`,
    :data:`RESERVED_NAMESPACES`)."""
    if not _IDENT.match(prefix) or len(prefix) > 40:
        raise ValueError(
            f"prefix must be a C identifier of at most 40 characters "
            f"([A-Za-z_][A-Za-z0-9_]*), got {prefix!r}")
    low = prefix.lower()
    if low in RESERVED_NAMES or low.startswith(tuple(w + "_" for w in RESERVED_NAMESPACES)):
        raise ValueError(
            f"prefix {prefix!r} collides with the export's own files and C names: "
            f"{', '.join(RESERVED_NAMES)} and names starting "
            f"{' or '.join(w + '_' for w in RESERVED_NAMESPACES)} are reserved (the engine's "
            "sh_engine.c/.h and sh_* functions, CasADi's casadi_* helpers, the example's "
            "main.c); choose another")
    return prefix


def check_precision(precision: str) -> str:
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
    return precision


def guard_rows(system: HybridSystem, i: int) -> tuple[tuple[str, str], ...]:
    """What each guard row of mode ``i`` is, in :mod:`symhop.engine.build` order."""
    mode = system.modes[i]
    rows = [("guard", g.name) for g in system.guards_from(mode.name)]
    rows += [("constraint", c.name) for c in mode.constraints]
    return tuple(rows)


def build_functions(system: HybridSystem, prefix: str, cse: bool = True) -> FunctionSet:
    """Name and build every block of ``system`` (see the module docstring).

    ``cse``: merge common subexpressions (:func:`casadi.cse`) of every block; the
    guard rows shrink about threefold (fewer bytes, faster compiles) at the price of
    a different rounding from the Python model (``cse=False`` evaluates the very
    operations of the CasADi virtual machine, bit for bit).
    """
    check_prefix(prefix)
    nx, nu, npar = system.nx, system.nu, system.npar
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", npar)
    rows = tuple(guard_rows(system, i) for i in range(len(system.modes)))
    n_rows = max([1] + [len(r) for r in rows])
    n_domain = max([1] + [len(m.domain) for m in system.modes])
    funcs: list[ca.Function] = []
    blocks: list[Block] = []

    def add(f: ca.Function, kind: str, index: int) -> None:
        if cse:
            syms = [ca.SX.sym(f.name_in(j), f.sparsity_in(j)) for j in range(f.n_in())]
            outs = [ca.cse(o) for o in f.call(syms)]
            f = ca.Function(f.name(), syms, outs, f.name_in(), f.name_out())
        funcs.append(f)
        blocks.append(Block(f.name(), kind, index, int(f.sz_arg()), int(f.sz_res()),
                            int(f.sz_iw()), int(f.sz_w())))

    for i, mode in enumerate(system.modes):
        tag = f"m{i}"
        law = mode.feedback(x, p) if mode.feedback is not None else ca.SX.zeros(nu)
        add(ca.Function(f"{prefix}_control_{tag}", [x, p], [law], ["x", "p"], ["u"]),
            "control", i)
        add(ca.Function(f"{prefix}_flow_{tag}", [x, u, p], [mode.flow(x, u, p)],
                        ["x", "u", "p"], ["xdot"]), "flow", i)
        closed = system.closed_loop_flow(mode)(x, p)
        add(ca.Function(f"{prefix}_closedflow_{tag}", [x, p], [closed], ["x", "p"], ["xdot"]),
            "closedflow", i)
        g_rows = [g.function(x, p) for g in system.guards_from(mode.name)]
        g_rows += [c.function(x, p) for c in mode.constraints]
        g_rows += [ca.SX(1.0)] * (n_rows - len(g_rows))
        g = ca.vertcat(*g_rows)
        add(ca.Function(f"{prefix}_guards_{tag}", [x, p], [g, ca.jtimes(g, x, closed)],
                        ["x", "p"], ["g", "gdot"]), "guards", i)
        h_rows = [h(x, p) for h in mode.domain]
        h_rows += [ca.SX(1.0)] * (n_domain - len(h_rows))
        add(ca.Function(f"{prefix}_domain_{tag}", [x, p], [ca.vertcat(*h_rows)],
                        ["x", "p"], ["h"]), "domain", i)
        e = mode.energy(x, p) if mode.energy is not None else ca.SX(0.0)
        add(ca.Function(f"{prefix}_energy_{tag}", [x, p], [e], ["x", "p"], ["E"]), "energy", i)
    for k, guard in enumerate(system.guards):
        if guard.reset is not None:
            add(ca.Function(f"{prefix}_reset_g{k}", [x, p], [guard.reset(x, p)],
                            ["x", "p"], ["xplus"]), "reset", k)
    return FunctionSet(prefix, tuple(funcs), tuple(blocks), n_rows, n_domain, rows)




def single_precision_math(source: str) -> str:
    """Make ``tanh(x)`` of a float call ``tanhf`` (C99 ``<tgmath.h>``), not the double
    ``tanh``: CasADi emits the double names, which a float-only FPU emulates."""
    return source.replace("#include <math.h>\n",
                          "#include <math.h>\n#include <tgmath.h> /* float math in float */\n",
                          1)


KINDS: tuple[str, ...] = ("control", "flow", "closedflow", "guards", "domain", "energy",
                         "reset")


def generate_casadi(fs: FunctionSet, out: Path, precision: str = "double") -> list[Path]:
    """Write ``<prefix>_<kind>.c`` and ``.h`` (CasADi CodeGenerator) for every block kind.

    One file per kind keeps each compilation unit small (``make -j``) and lets a
    target link only what it uses (a controller needs ``control`` and ``guards``).
    """
    check_precision(precision)
    written: list[Path] = []
    for kind in fs.kinds:
        funcs = [f for f, b in zip(fs.functions, fs.blocks) if b.kind == kind]
        written += generate_unit(f"{fs.prefix}_{kind}", funcs, out, precision)
    return written


def generate_unit(name: str, funcs: Sequence[ca.Function], out: Path,
                  precision: str = "double") -> list[Path]:
    """``<name>.c`` and ``<name>.h``: CasADi's C for ``funcs`` in ``precision``."""
    opts: dict[str, Any] = {"with_header": True, "casadi_real": precision, "casadi_int": "int",
                            "with_export": False, "verbose": False}
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c", opts)
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + "/")
        c_text = silence_unused(Path(tmp, f"{name}.c").read_text())
        c_text = single_precision_math(c_text) if precision == "float" else fast_math(c_text)
        h_text = Path(tmp, f"{name}.h").read_text()
    return [write_text(out / f"{name}.c", c_text), write_text(out / f"{name}.h", h_text)]


def c_string(text: str) -> str:
    """``text`` as a C string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def c_real(value: float) -> str:
    """A C literal that reads back to exactly ``value`` (``repr`` is round-trip)."""
    value = float(value)
    if value != value:
        return "NAN"
    if value in (float("inf"), float("-inf")):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(value)


def c_array(values: Sequence[object], per_line: int = 8, indent: str = "  ") -> str:
    """Comma-separated initialiser, ``per_line`` items a line."""
    items = [str(v) for v in values]
    lines = [", ".join(items[i:i + per_line]) for i in range(0, len(items), per_line)]
    return ("," + "\n" + indent).join(lines) if lines else "0"


@dataclass(frozen=True)
class ExportResult:
    """What :func:`symhop.codegen.export_hopper` wrote: the folder, its files and the
    function set they were generated from (its prefix, blocks and row count)."""

    out: Path
    precision: str
    files: tuple[Path, ...]
    functions: FunctionSet
    work_bytes: int  # the arrays of one ``<prefix>_work`` [bytes]
    example: str  # name of the example binary the Makefile builds

    @property
    def prefix(self) -> str:
        return self.functions.prefix

    @property
    def blocks(self) -> tuple[Block, ...]:
        return self.functions.blocks
