"""Events that may fire in either order, crossed together (certify.region.cluster).

The cube of a window is checked from the guard table (the hopper's four lift-offs
reach flight in every order; an event with a reset, or a label a mode lacks, is
refused).  Far from level the hopper's legs touch down one by one and, on a small set,
lift off in a proven order too, so every event is a section of its own; that
enclosure is checked against float returns of random starts.  The refusal of the
level gait's lift-off window (its guards may jump) is tested on the command line
(tests/test_region_any_cli.py).
"""

from __future__ import annotations

import numpy as np
import pytest

flint = pytest.importorskip("flint")

from certify.region.certificate import box_record  # noqa: E402
from certify.region.cluster import cube  # noqa: E402
from certify.region.crossing import CrossingError  # noqa: E402
from certify.region.hybrid_map import (  # noqa: E402
    HybridRegion,
    enclose_hybrid_box,
    hybrid_loop,
)
from certify.region.hybrid_sampling import sample_enclosures  # noqa: E402
from certify.region.intervals import ball_of  # noqa: E402
from certify.region.spec import Settings  # noqa: E402
from certify.region.system_tapes import system_tapes  # noqa: E402
from symhop.models import load_model  # noqa: E402

SETTINGS = Settings(order=14, h0=0.02, tol=1e-15, backend="compiled")
LIFTOFFS = frozenset(f"liftoff:{leg}" for leg in ("l1", "l2", "r1", "r2"))


@pytest.fixture(scope="module")
def hopper():
    return load_model("hopper", {"controller": "symhop"})


def test_the_lift_off_cube_reaches_flight_in_every_order(hopper):
    tp = system_tapes(hybrid_loop(hopper))
    cb = cube(tp, "l1+l2+r1+r2", LIFTOFFS)
    assert len(cb) == 16 and cb[LIFTOFFS] == "flight"
    assert cb[frozenset({"liftoff:l1"})] == "l2+r1+r2"


def test_a_label_a_mode_does_not_have_is_refused(hopper):
    tp = system_tapes(hybrid_loop(hopper))
    with pytest.raises(CrossingError, match="has 0 events 'liftoff:l1'"):
        cube(tp, "flight", frozenset({"liftoff:l1"}))


def test_events_with_a_reset_are_not_crossed_together():
    tp = system_tapes(hybrid_loop(load_model("rimless_wheel")))
    mode = next(iter(tp.modes))
    label = next(ev.label for ev in tp.modes[mode].events if ev.reset is not None)
    with pytest.raises(CrossingError, match="has a reset"):
        cube(tp, mode, frozenset({label}))


@pytest.mark.slow  # bench/bench_region_far.py proves and samples tiles at (0.3, 0.3)
def test_a_far_drop_tile_returns_through_eight_sections(hopper):
    """The drop (0.3, 0.3) rad +-1e-6 from 3.5 m: the four touchdowns come one by one,
    and on a set this small the lift-offs, a microsecond apart, are ordered too: every
    event is a section of its own, no window (the chart's axes: basis I)."""
    centre = (3.5, 0.3, 0.3, 0.0, 0.0)
    spec = HybridRegion.of(hopper, centre, np.eye(5), settings=SETTINGS)
    assert not any(e.startswith("window:") for e in spec.events) and len(spec.events) == 10
    r = 1e-6
    box = [(0.0, 0.0), (-r, r), (-r, r), (0.0, 0.0), (0.0, 0.0)]
    res = enclose_hybrid_box(spec, [ball_of(a, b) for a, b in box])
    assert max(float(v.rad()) for v in res.image) < 1e-5
    chk = sample_enclosures(hopper, spec.centre, spec.basis, box_record(box, res), n=100)
    assert chk.failed == 0 and chk.inside == chk.n == 100
