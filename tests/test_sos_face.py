"""Facial reduction of the solver's point (certify/sos/exact/face.py): the face is recovered
exactly, or not at all; nothing it returns is trusted without the exact checks."""

from fractions import Fraction as F

import numpy as np
import pytest

from certify.sos.exact.exactlin import left_kernel, project
from certify.sos.exact.face import _complement, find_face
from certify.sos.solve.program import GramBlock


def block(n, cone="sos"):
    return GramBlock("b", tuple((i,) for i in range(n)), cone, 0, False)


def as_w(q):
    n = len(q)
    b = block(n)
    w = np.zeros(b.nvar)
    for i in range(n):
        for j in range(i, n):
            w[b.index(i, j)] = q[i][j]
    return w


def entries_at(face, g):
    return [sum(float(c) * g[k] for k, c in form.items()) for form in face.entries]


def test_complement_is_exactly_orthogonal_to_the_kernel():
    # kernel [I; R] with pivot rows 0 and 2
    kern = [[F(1), F(0)], [F(1, 3), F(-2)], [F(0), F(1)], [F(5, 7), F(1, 2)]]
    comp = _complement(kern, [0, 2])
    assert len(comp[0]) == 2
    for col in range(2):
        for a in range(2):
            assert sum(kern[i][a] * comp[i][col] for i in range(4)) == 0


def test_a_psd_face_with_a_rational_kernel_is_recovered():
    # Q = b b^T + c c^T with kernel spanned by (1, 1, 1) and (1, -1, 1) (the degree-2
    # monomials x1^2, x1 x2, x2^2 at x = (t, +-t)): rank 1, range (1, 0, -1)
    v = np.array([1.0, 0.0, -1.0])
    q = 2.0 * np.outer(v, v) + 1e-10 * np.eye(3)  # a solver's point, 1e-10 off the face
    face = find_face(block(3), as_w(q), 1e-6)
    assert face is not None and face.dim_kernel == 2 and face.ncoords == 1
    for form in face.entries:  # Q(g) annihilates both kernel vectors for every g
        assert all(c.denominator == 1 for c in form.values())
    got = np.array(entries_at(face, face.g0))
    want = np.array([2.0, 0.0, -2.0, 0.0, 0.0, 2.0])  # upper triangle of 2 v v^T
    assert np.allclose(got, want, atol=1e-9)


def test_an_irrational_kernel_is_not_rounded_into_a_wrong_face():
    # kernel (1, sqrt 2)/sqrt 3: no small rational vector is a kernel: no face, not a guess
    v = np.array([np.sqrt(2.0), -1.0])
    q = np.outer(v, v)
    assert find_face(block(2), as_w(q), 1e-6) is None


def test_a_tight_dd_row_keeps_its_equality_exactly():
    q = np.array([[1.0, -1.0, 0.0], [-1.0, 2.0, 0.5], [0.0, 0.5, 3.0]])
    face = find_face(block(3, "dsos"), as_w(q), 1e-6)
    assert face is not None and face.dim_kernel == 1  # row 0 is tight
    g = [v * 1.1 for v in face.g0]  # any point of the face keeps row 0 tight, (0, 2) zero
    e = entries_at(face, g)  # upper triangle: (0,0) (0,1) (0,2) (1,1) (1,2) (2,2)
    assert e[0] == pytest.approx(-e[1]) and e[2] == 0


def test_projection_reports_an_inconsistent_face():
    u = [F(0), F(0)]
    assert project([{0: F(1)}, {0: F(1)}], [F(1), F(2)], u)  # x = 1 and x = 2
    assert project([{}], [F(1)], u)  # 0 = 1: the face leaves no room
    u = [F(1, 3), F(0)]
    assert project([{0: F(1), 1: F(1)}], [F(1)], u) == "" and u[0] + u[1] == 1


def test_left_kernel_is_exact():
    # rows (1, 2), (2, 4), (0, 1/3), () : n^T M = 0 for n = (2, -1, 0, 0) and (0, 0, 0, 1)
    rows = [{0: F(1), 1: F(2)}, {0: F(2), 1: F(4)}, {1: F(1, 3)}, {}]
    basis = left_kernel(rows, 2)
    assert len(basis) == 2
    for n in basis:
        for col in range(2):
            assert sum(a * r.get(col, 0) for a, r in zip(n, rows)) == 0
