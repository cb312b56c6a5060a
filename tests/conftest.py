"""Fixtures shared by the test modules (built once per session: they are immutable)."""

from __future__ import annotations

import itertools

import pytest

from symhop.hopper import Hopper, build_hopper


@pytest.fixture(scope="session")
def free_hopper() -> Hopper:
    """The uncontrolled hopper (``u = 0``) at the default parameters, small-angle legs."""
    return build_hopper()


_CACHES = itertools.count()


@pytest.fixture(autouse=True)
def _own_sos_cache(tmp_path_factory: pytest.TempPathFactory,
                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test gets an empty claim cache (certify/sos/cache.py), never the user's: a
    verdict cached by one test must not answer another's claim (a test that breaks the
    solver on purpose would otherwise be answered from the cache).  Created on first use."""
    folder = tmp_path_factory.getbasetemp() / "sos-cache" / str(next(_CACHES))
    monkeypatch.setenv("SYMHOP_SOS_CACHE", str(folder))


@pytest.fixture(scope="session")
def wave_chart():
    """``(model, problem, result)``: a certificate of chains in waves, cheap to build:
    the review's lift model (``bench/region_review/lift_model.py``), its core
    ``S = +-1e-4`` in ``z`` and the chart box ``[-2e-4, 2e-4] x [-1e-4, 1e-4]`` (it reaches
    2.4 S from the core) in 4 x 4 tiles.  Callers copy before they edit."""
    pytest.importorskip("flint")
    from pathlib import Path

    import numpy as np

    from certify.orbit.model import analyse_model
    from certify.region import certify_region
    from certify.region.chain import ChainPlan, chart_hull
    from certify.region.hybrid_map import HybridRegion
    from symhop.models import load_model

    chart = ((-2e-4, -1e-4), (2e-4, 1e-4))
    path = Path(__file__).resolve().parents[1] / "bench" / "region_review" / "lift_model.py"
    model = load_model(f"{path}:build")
    fp = analyse_model(model, check_fd=False, check_step=False, certify=False).full
    spec = HybridRegion.at_cycle(model, fp, "arb", "variational")
    lo, hi = chart_hull(spec.basis, *chart)
    plan = ChainPlan(lo, hi, (4, 4), max_links=24, min_side=1 / 4, shrink=1.0, chart=chart)
    res = certify_region(spec, [-1e-4] * 2, [1e-4] * 2, [1, 1], np.eye(2), workers=1,
                         progress=False, drops=plan)
    assert res.certified and res.drops_ok, res.chains
    return model, spec, res
