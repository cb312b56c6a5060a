"""The exact PSD test (characteristic polynomial, certify/sos/exact/gram.py) agrees with LDL^T."""

from __future__ import annotations

from fractions import Fraction as F

import numpy as np
import pytest

from certify.sos.exact.gram import _ldl_psd_fractions, ldl_psd


def _random_matrix(rng: np.random.Generator, n: int, rank: int, shift: F) -> list[list[F]]:
    """``B B^T + shift I`` with rational ``B`` (n x rank); zero rows sprinkled in."""
    b = [[F(int(rng.integers(-9, 10)), int(rng.integers(1, 8))) for _ in range(rank)]
         for _ in range(n)]
    zero = {int(i) for i in rng.integers(0, n, size=int(rng.integers(0, 2)))} if n else set()
    q = [[sum((b[i][k] * b[j][k] for k in range(rank)), F(0)) for j in range(n)]
         for i in range(n)]
    for i in range(n):
        q[i][i] += shift
        if i in zero and shift == 0:
            for j in range(n):
                q[i][j] = q[j][i] = F(0)
    return q


@pytest.mark.parametrize("seed", range(40))
def test_charpoly_test_gives_the_rational_ldl_verdict_and_message(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(0, 9))
    rank = int(rng.integers(0, n + 1)) if n else 0
    shift = [F(0), F(1, 1000), F(-1, 10**6), F(-3, 7)][seed % 4]
    q = _random_matrix(rng, n, rank, shift)
    if seed % 5 == 0 and n > 1:  # an off-diagonal perturbation: often indefinite
        q[0][1] += F(1, 3)
        q[1][0] = q[0][1]
    for strict in (False, True):
        assert ldl_psd(q, strict) == _ldl_psd_fractions(q, strict)


def test_known_cases() -> None:
    assert ldl_psd([[F(2), F(4)], [F(4), F(8)]]) == (True, "")
    assert not ldl_psd([[F(2), F(4)], [F(4), F(8) - F(1, 10**30)]])[0]
    assert ldl_psd([[F(0), F(1)], [F(1), F(0)]]) == (
        False, "zero pivot at 0 with nonzero entry (0,1): not PSD")
    assert ldl_psd([]) == (True, "")
    assert ldl_psd([[F(0)]], strict=True)[0] is False
