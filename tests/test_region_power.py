"""The claim on P^k (certify/region/certificate.py): where the norm of DP is not below
1 on S but P(S) lies inside S, a contraction of P^k, with every factor of D(P^k) in the
hull of the boxes' DP enclosures."""

from __future__ import annotations

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.certificate import MAX_POWER, _judge, power_bounds  # noqa: E402
from certify.region.intervals import dump_ball  # noqa: E402

JORDAN = [[0.5, 0.8], [0.0, 0.5]]  # |M|_inf = 1.3, |M^2| = 1.05, |M^3| = 0.725


def _mat(rows, rad=0.0):
    return flint.arb_mat([[flint.arb(v, rad) for v in row] for row in rows])


def test_a_non_normal_contraction_is_proven_on_its_third_power():
    power, bounds = power_bounds([_mat(JORDAN)], np.eye(2))
    assert power == 3 and all(q < 1 for q in bounds)
    assert abs(float(bounds[0].mid()) - 0.725) < 1e-12


def test_a_matrix_with_spectral_radius_one_is_never_a_contraction():
    power, bounds = power_bounds([_mat([[1.0, 0.1], [0.0, 1.0]])], np.eye(2))
    assert power == 0 and not bounds[0] < 1  # the plain bound is reported


def test_the_hull_of_every_box_enters_the_powers():
    """``A`` and ``B`` are nilpotent (``A^2 = B^2 = 0``), so each box alone would pass
    at ``k = 2``; but an orbit may alternate between the boxes and ``AB`` has norm 4:
    through the hull of both, no power is a contraction."""
    a, b = [[0.0, 2.0], [0.0, 0.0]], [[0.0, 0.0], [2.0, 0.0]]
    assert power_bounds([_mat(a)], np.eye(2))[0] == 2
    assert power_bounds([_mat(b)], np.eye(2))[0] == 2
    assert power_bounds([_mat(a), _mat(b)], np.eye(2))[0] == 0


def _boxes(dps):
    image = [dump_ball(flint.arb(0, 1e-3))] * 2
    return [{"box": [(-1.0, 1.0)] * 2, "image": image, "time": ["0x1p+0", "0x1p+0"],
             "dp": [[dump_ball(flint.arb(v)) for v in row] for row in dp]} for dp in dps]


def test_the_stored_claim_names_the_power():
    ok, worst, reason = _judge(_boxes([JORDAN]), [(-0.5, 0.5)] * 2, np.eye(2))
    assert ok and reason.endswith("the norm of D(P^3) below 1 on S: P^3 a contraction")
    assert worst < 1
    ok, _, reason = _judge(_boxes([[[1.0, 0.1], [0.0, 1.0]]]), [(-0.5, 0.5)] * 2,
                           np.eye(2))
    assert not ok and f"nor of D(P^k) for k <= {MAX_POWER}" in reason

