"""Sign-symmetry reduction of SOS programs (certify/sos/solve/symmetry.py) and its solver path."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

from certify.sos.exact.rounding import exact_solution
from certify.sos.poly.affine import Affine
from certify.sos.poly.polynomial import Poly
from certify.sos.solve import clarabel_direct
from certify.sos.solve.program import SOSProgram
from certify.sos.solve.symmetry import _null_space, reduce

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from sos_dense import dense_system, lyapunov_program  # noqa: E402


def _parity(a: int, b: int) -> int:
    return (a & b).bit_count() & 1


@pytest.mark.parametrize("seed", range(6))
def test_null_space_is_exactly_the_orthogonal_complement(seed: int) -> None:
    rng = np.random.default_rng(seed)
    nbits = 5
    rows = {int(r) for r in rng.integers(1, 2 ** nbits, size=int(rng.integers(0, 5)))}
    basis = _null_space(rows, nbits)
    span = {0}
    for s in basis:
        span |= {t ^ s for t in span}
    brute = {s for s in range(2 ** nbits) if all(_parity(r, s) == 0 for r in rows)}
    assert span == brute and len(span) == 2 ** len(basis)  # a basis: independent, complete


def test_odd_field_has_the_global_sign_flip_and_splits_by_parity() -> None:
    prog = lyapunov_program(dense_system(2))
    red = reduce(prog)
    assert red.group == (0b11,)
    for block in prog.blocks:
        classes = red.classes[block.name]
        parities = [{sum(block.basis[i]) % 2 for i in c} for c in classes]
        assert all(len(p) == 1 for p in parities) and len(classes) == 2
    for v, m in prog.monomial_of.items():  # V keeps its even-degree coefficients only
        assert red.keep[v] == (sum(m) % 2 == 0)


def test_a_constant_or_an_odd_constraint_breaks_the_symmetry() -> None:
    x, y = Poly.variables(2)
    prog = SOSProgram(2)
    prog.add_sos(Affine.from_poly(x * x + x.scale(2) + 1 + y ** 4), "p")  # (x+1)^2 + y^4
    red = reduce(prog)
    assert red.group == (0b10,)  # y -> -y only
    prog2 = SOSProgram(2)
    v = prog2.free_poly_degree(2, 2)
    mult, _ = prog2.sos_poly_degree(0)
    prog2.add_sos(v - mult.times(x + y * y), "q")  # x odd in x, y even
    assert reduce(prog2).group == (0b10,)
    prog3 = SOSProgram(2)
    prog3.add_sos(Affine.from_poly(x * x + x * y + y ** 4 + x.scale(3) + 2), "r")
    assert reduce(prog3).trivial


def test_reduced_solve_is_a_point_of_the_full_program_and_certifies() -> None:
    for n in (2, 4):
        prog = lyapunov_program(dense_system(n))
        red = reduce(prog)
        a_full, _, _ = clarabel_direct.conic_data(prog)
        a_red, _, _ = clarabel_direct.conic_data(prog, red)
        assert a_red.shape[1] == sum(red.keep) < a_full.shape[1]
        assert a_red.shape[0] < a_full.shape[0]
        sol = clarabel_direct.solve(prog)
        assert sol.status == "optimal" and sol.values is not None
        assert len(sol.values) == prog.n
        dropped = ~np.array(red.keep)
        assert np.all(sol.values[dropped] == 0.0)
        ex = exact_solution(prog, sol.values)
        assert ex.ok, ex.reason
        # the exact Gram matrices inherit the block structure: cross-class entries are 0
        for block in prog.blocks:
            q = ex.grams[block.name]
            index = {m: k for k, m in enumerate(ex.bases[block.name])}
            for c1, c2 in itertools.combinations(red.classes[block.name], 2):
                for i, j in itertools.product(c1, c2):
                    mi, mj = block.basis[i], block.basis[j]
                    if mi in index and mj in index:
                        assert q[index[mi]][index[mj]] == 0
        plain = clarabel_direct.solve(prog, symmetry=False)
        assert plain.status == "optimal" and exact_solution(prog, plain.values).ok


def test_infeasible_program_stays_infeasible_when_reduced() -> None:
    x, y = Poly.variables(2)
    prog = SOSProgram(2)
    prog.add_sos(Affine.from_poly(x * x - y * y), "indefinite")
    assert reduce(prog).group  # both sign flips
    assert clarabel_direct.solve(prog).status == "infeasible"
