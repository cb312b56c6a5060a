"""Exact rounding on the face the solver found (facial reduction, then Peyrl & Parrilo).

With every block written as ``Q_b = L_b(g_b)`` on its face (:mod:`certify.sos.exact.face`),
the program's equations are linear in

* stage 1: the free polynomial coefficients ``f`` and the multipliers' coordinates
  ``g_s``: each identity ``expr_b(f, g_s) = z^T L_b(g_b) z`` has a solution ``g_b``
  iff its coefficient vector ``c_b(f, g_s)`` lies in the range of ``M_b`` (the
  coefficients of ``z^T L_b(.) z``): ``n^T c_b = 0`` for a basis ``n`` of the left
  kernel of ``M_b`` (for an unreduced block: the monomials no Gram entry reaches, the
  "pure rows" of :mod:`certify.sos.exact.rounding`; on a face also, e.g., "vanishes on the
  guard");
* stage 2: each main block alone, ``M_b g_b = c_b``.

Each stage rounds the solver's point to rationals and projects it exactly (minimum-norm
correction ``u + E^T y`` with ``E E^T y = defect``) onto its equations; then every
block is proven in its cone by the exact checks of :mod:`certify.sos.exact.gram`.  On the face
the reduced matrices ``G`` are well inside their cone, so the rounding error no longer
pushes an eigenvalue below zero.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Sequence

import numpy as np

from ..poly.affine import CONST
from ..poly.polynomial import Monomial
from ..solve.program import GramBlock, Identity, SOSProgram
from .exactlin import left_kernel, project
from .face import Face, Form, find_face
from .face import numeric_gram as face_numeric
from .gram import pair_index, sdd_scaling
from .rounding import ExactSolution, Matrix, cone_failure, exact_solution, round_value
from .squares import square_solution

#: relative size below which an eigenvalue (a DD slack, an entry) counts as zero
FACE_TOLERANCES: tuple[float, ...] = (1e-6, 1e-4)
FACE_DENOMINATORS: tuple[int, ...] = (2**20, 2**36)
#: Size limits of the face rounding: its exact projections are dense, and on larger
#: identities their minimum-norm corrections grow rationals of thousands of digits (a
#: 4-variable quartic's 209 monomials: 30 s, and no certificate); beyond, it gives up
MAX_STAGE1_ROWS = 400
MAX_IDENTITY_MONOMIALS = 120


def exact_rounding(prog: SOSProgram, w: np.ndarray | None) -> ExactSolution:
    """The ordinary rounding of ``w`` (:func:`certify.sos.exact.rounding.exact_solution`), and
    when it fails, the exact square root of each identity's polynomial
    (:func:`certify.sos.exact.squares.square_solution`: a rank-one Gram matrix in rationals),
    then the rounding on the face of the cone the point lies on: the point may be on a
    face (a Gram matrix singular at every feasible point), which no rounding off the face
    can reach."""
    ordinary = exact_solution(prog, w)
    if ordinary.ok or w is None:
        return ordinary
    # a polynomial that is exactly c q^2: its rank-one Gram matrix in rationals (squares.py)
    square = square_solution(prog)
    if square.ok:
        return square
    on_face = face_solution(prog, w)
    if on_face.ok:
        return on_face
    ordinary.reason = f"{ordinary.reason}; on the solver's face: {on_face.reason}"
    return ordinary


def face_solution(prog: SOSProgram, w: np.ndarray,
                  tolerances: Sequence[float] = FACE_TOLERANCES,
                  denominators: Sequence[int] = FACE_DENOMINATORS) -> ExactSolution:
    """Identify each block's face at ``tolerances`` and round on it; the first exact
    solution, else the last reason."""
    for ident in prog.identities:
        size = len(set(ident.expr.terms) | set(pair_index(ident.block.basis)))
        if size > MAX_IDENTITY_MONOMIALS:
            return ExactSolution(False, f"{ident.name}: {size} monomials, more than the "
                                 f"face rounding takes ({MAX_IDENTITY_MONOMIALS})")
    last = ExactSolution(False, "no face found")
    program_scale = max([float(np.abs(face_numeric(b, w)).max()) for b in prog.blocks
                         if b.size] + [0.0])
    tried: set[tuple[object, ...]] = set()
    for tol in tolerances:
        for floor in (0.0, program_scale):  # zero relative to the block, then the program
            faces: dict[str, Face] = {}
            for b in prog.blocks:
                f = find_face(b, w, tol, floor)
                if f is None:
                    return ExactSolution(False, f"{b.name}: the kernel of the solver's Gram "
                                         "matrix has no small rational basis")
                faces[b.name] = f
            if not any(f.dim_kernel for f in faces.values()):
                continue  # no face: the ordinary rounding already tried this point
            key = tuple(tuple(map(tuple, (sorted(e.items()) for e in f.entries)))
                        for f in faces.values())
            if key in tried:
                continue
            tried.add(key)
            for den in denominators:
                last = _round_on_face(prog, w, faces, den)
                if last.ok:
                    return last
    return last


def _round_on_face(prog: SOSProgram, w: np.ndarray, faces: dict[str, Face], den: int
                   ) -> ExactSolution:
    """Stage-1 columns: the free unknowns, then each multiplier's face coordinates."""
    block_vars = {v for b in prog.blocks for v in range(b.offset, b.offset + b.nvar)}
    free = [v for v in range(prog.n) if v not in block_vars]
    col: dict[int, int] = {v: i for i, v in enumerate(free)}
    start: dict[str, int] = {}
    ncol = len(free)
    for b in prog.blocks:
        if not b.main:
            start[b.name] = ncol
            ncol += faces[b.name].ncoords
    u: list[Fraction] = [Fraction(0)] * ncol
    for v, i in col.items():
        u[i] = round_value(float(w[v]), den)
    for b in prog.blocks:
        if not b.main:
            for k, g in enumerate(faces[b.name].g0):
                u[start[b.name] + k] = round_value(g, den)
    return _stages(prog, faces, den, col, start, u)


def _var_form(prog: SOSProgram, faces: dict[str, Face], col: dict[int, int],
              start: dict[str, int], owner: dict[int, GramBlock], v: int) -> Form:
    """Program variable ``v`` (free, or a multiplier's Gram entry) over the stage-1 columns."""
    if v in col:
        return {col[v]: Fraction(1)}
    b = owner[v]
    s = start[b.name]
    return {s + k: c for k, c in faces[b.name].entries[v - b.offset].items()}


def _coefficients(ident: Identity, form_of) -> tuple[list[Monomial], list[Form],
                                                    list[Fraction]]:
    """Monomials, stage-1 forms and constants of the identity's left-hand side."""
    mons = sorted(set(ident.expr.terms) | set(pair_index(ident.block.basis)))
    forms, consts = [], []
    for m in mons:
        lin = ident.expr.terms.get(m, {})
        form: Form = {}
        for v, c in lin.items():
            if v == CONST:
                continue
            for k, a in form_of(v).items():
                form[k] = form.get(k, Fraction(0)) + c * a
        forms.append({k: a for k, a in form.items() if a})
        consts.append(lin.get(CONST, Fraction(0)))
    return mons, forms, consts


def _gram_map(face: Face, mons: list[Monomial]) -> list[Form]:
    """Row ``m``: the coefficient of ``x^m`` in ``z^T L(g) z`` as a form over ``g``."""
    b = face.block
    index = pair_index(b.basis)
    rows = []
    for m in mons:
        row: Form = {}
        for i, j in index.get(m, []):
            wgt = Fraction(1 if i == j else 2)
            for k, c in face.entries[b.index(i, j) - b.offset].items():
                row[k] = row.get(k, Fraction(0)) + wgt * c
        rows.append({k: c for k, c in row.items() if c})
    return rows


def _left_kernel(rows: list[Form], ncols: int, trivial: bool) -> list[list[Fraction]]:
    """A basis of ``{n : n^T M = 0}`` for ``M`` given by its rows."""
    if trivial:  # unreduced block: rows of distinct monomials share no column
        return [[Fraction(int(i == r)) for i in range(len(rows))]
                for r, row in enumerate(rows) if not row]
    return left_kernel(rows, ncols)


def _stages(prog: SOSProgram, faces: dict[str, Face], den: int, col: dict[int, int],
            start: dict[str, int], u: list[Fraction]) -> ExactSolution:
    owner = {v: b for b in prog.blocks if not b.main for v in range(b.offset, b.offset + b.nvar)}

    def form_of(v: int) -> Form:
        return _var_form(prog, faces, col, start, owner, v)

    per_block = []
    rows1: list[Form] = []
    rhs1: list[Fraction] = []
    for ident in prog.identities:
        face = faces[ident.block.name]
        mons, forms, consts = _coefficients(ident, form_of)
        gmap = _gram_map(face, mons)
        for n in _left_kernel(gmap, face.ncoords, face.dim_kernel == 0):
            f: Form = {}
            for a, cf in zip(n, forms):
                if a:
                    for k, c in cf.items():
                        f[k] = f.get(k, Fraction(0)) + a * c
            rows1.append({k: c for k, c in f.items() if c})
            rhs1.append(-sum((a * c for a, c in zip(n, consts)), Fraction(0)))
        per_block.append((ident, face, forms, consts, gmap))
    if len(rows1) > MAX_STAGE1_ROWS:
        return ExactSolution(False, f"{len(rows1)} face equations: too many for the exact "
                             "projection", denominator=den)
    why = project(rows1, rhs1, u)
    if why:
        return ExactSolution(False, why, denominator=den)
    values: dict[int, Fraction] = {v: u[i] for v, i in col.items()}
    for v in owner:
        values[v] = sum((c * u[k] for k, c in form_of(v).items()), Fraction(0))
    grams: dict[str, Matrix] = {}
    for ident, face, forms, consts, gmap in per_block:
        target = [c + sum((a * u[k] for k, a in f.items()), Fraction(0))
                  for f, c in zip(forms, consts)]
        g = [round_value(x, den) for x in face.g0]
        why = project(gmap, target, g)
        if why:
            return ExactSolution(False, f"{ident.name}: {why}", denominator=den)
        grams[ident.block.name] = _matrix(face, g)
    for b in prog.blocks:
        if not b.main:
            grams[b.name] = [[values[b.index(i, j)] for j in range(b.size)]
                             for i in range(b.size)]
    return _check(prog, faces, grams, values, den)


def _matrix(face: Face, g: list[Fraction]) -> Matrix:
    b = face.block
    q: Matrix = [[Fraction(0)] * b.size for _ in range(b.size)]
    for i in range(b.size):
        for j in range(i, b.size):
            v = sum((c * g[k] for k, c in face.entries[b.index(i, j) - b.offset].items()),
                    Fraction(0))
            q[i][j] = q[j][i] = v
    return q


def _check(prog: SOSProgram, faces: dict[str, Face], grams: dict[str, Matrix],
           values: dict[int, Fraction], den: int) -> ExactSolution:
    scalings: dict[str, list[Fraction]] = {}
    for b in prog.blocks:
        q = grams[b.name]
        scale = None
        if b.cone == "sdsos":
            fs = faces[b.name].scaling
            scale = list(fs) if fs is not None else sdd_scaling(q)
            if scale is None:
                return ExactSolution(False, f"{b.name}: no SDD scaling on the face",
                                     denominator=den)
            scalings[b.name] = scale
        why = cone_failure(b.name, b.cone, q, scale, "Gram matrix on the face", " (on the face)")
        if why:
            return ExactSolution(False, why, denominator=den)
    bases = {b.name: list(b.basis) for b in prog.blocks if b.main}
    return ExactSolution(True, "", values, grams, scalings, den, bases)


__all__ = ["exact_rounding", "face_solution"]
