"""The first-order (SCS) solve tried first on large SOS programs
(certify/sos/solve/scs_direct.py)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.sos.decide.single import solve
from certify.sos.poly.affine import Affine
from certify.sos.poly.basis import monomials
from certify.sos.poly.polynomial import Poly
from certify.sos.solve import scs_direct
from certify.sos.solve.program import SOSProgram


def test_lower_triangle_order_is_the_transposed_upper_one() -> None:
    # upper, column-major: (0,0) (0,1) (1,1) (0,2) (1,2) (2,2) -> positions 0..5
    # SCS lower, column-major: (0,0) (1,0) (2,0) (1,1) (2,1) (2,2)
    assert scs_direct._lower_order(3) == [0, 1, 3, 2, 4, 5]
    assert sorted(scs_direct._lower_order(7)) == list(range(28))


def _big_sos(sign: int = 1) -> SOSProgram:
    """``sum q_k^2 + |z|^2 / 10`` in 5 variables, degree 6: a 56 x 56 Gram block (times
    ``sign``: -1 is not SOS)."""
    rng = np.random.default_rng(0)
    n, basis = 5, monomials(5, 3)
    p = Poly.zero(n)
    for _ in range(3):
        q = Poly(n, {m: Fraction(int(c)) for m, c in zip(basis, rng.integers(-2, 3, len(basis)))})
        p = p + q * q
    p = p + Poly(n, {tuple(2 * e for e in m): Fraction(1, 10) for m in basis})
    prog = SOSProgram(n)
    prog.add_sos(Affine.from_poly(p.scale(sign)), "p")
    return prog


def test_a_large_program_is_certified_from_the_first_order_point() -> None:
    prog = _big_sos()
    assert scs_direct.applies(prog)
    sol, ex = solve(prog, "CLARABEL", slow=False)
    assert sol.solver == "SCS" and ex.ok, ex.reason  # type: ignore[attr-defined]


def test_a_miss_goes_on_to_clarabel() -> None:
    prog = _big_sos(-1)
    assert scs_direct.applies(prog)
    assert scs_direct.solve(prog).values is None  # SCS finds it infeasible
    sol, ex = solve(prog, "CLARABEL", slow=False)
    assert sol.solver == "CLARABEL" and sol.status == "infeasible"  # type: ignore[attr-defined]
    assert not ex.ok


def test_small_programs_and_other_cones_stay_with_clarabel() -> None:
    x, y = Poly.variables(2)
    small = SOSProgram(2)
    small.add_sos(Affine.from_poly(x ** 4 + y ** 4 + 1), "small")
    assert not scs_direct.applies(small)
    prog = _big_sos()
    dsos = SOSProgram(prog.nvars, cone="dsos")
    dsos.add_sos(prog.identities[0].expr, "p")
    assert not scs_direct.applies(dsos)
