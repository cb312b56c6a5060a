"""The hopper model: parameters, legs, modes, energy conservation."""

import casadi as ca
import numpy as np
import pytest

from symhop.hopper import (
    LEGS,
    PAPER_LABELS,
    SIGNS,
    HopperModel,
    HopperParams,
    ParameterError,
    all_contacts,
    build_hopper,
)


def test_sign_table_uses_each_pair_once_and_fixes_the_zr1_typo():
    assert sorted(SIGNS.values()) == [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    assert SIGNS["r1"] != SIGNS["l2"]


def test_sixteen_contact_modes_with_the_paper_labels():
    hopper = build_hopper()
    assert len(all_contacts()) == 16 and len(hopper.system.modes) == 16
    assert sorted(PAPER_LABELS.values()) == list(range(1, 9))
    labels = sorted(hopper.label(i) for i in range(16))
    assert labels == list(range(1, 17))
    assert hopper.label(hopper.system.mode_index("flight")) == 4
    assert hopper.label(hopper.system.mode_index("l1+l2+r1+r2")) == 1


@pytest.mark.parametrize("name,value,match", [
    ("M", 0.0, r"parameter 'M' = 0.0 is outside its accepted range \(0, inf\) \[kg\]"),
    ("k", float("nan"), "parameter 'k' = nan"),
    ("c_max", 0.6, "parameter 'c_max' = 0.6 must be below the rest length"),
])
def test_bad_parameters_name_themselves_and_their_range(name, value, match):
    with pytest.raises(ParameterError, match=match):
        HopperParams().with_overrides({name: value})


def test_unknown_parameter_is_rejected():
    with pytest.raises(ParameterError, match="unknown parameter 'mass'"):
        HopperParams().with_overrides({"mass": 1.0})


@pytest.mark.parametrize("kinematics", ["small", "exact"])
@pytest.mark.parametrize("contact", all_contacts(), ids=lambda c: "+".join(sorted(c)) or "flight")
def test_mechanical_energy_is_conserved_in_every_mode(kinematics, contact):
    """dE/dt = grad E . f vanishes identically for fixed actuators (u held constant)."""
    m = HopperModel(kinematics)
    e = m.energy(contact)
    rate = ca.Function("dE", [m.x, m.u, m.p], [ca.jtimes(e, m.x, m.flow(contact))])
    rng = np.random.default_rng(0)
    p = HopperParams().vector()
    for _ in range(20):
        x = rng.normal(size=6)
        u = rng.normal(scale=0.05, size=4)
        assert abs(float(rate(x, u, p))) <= 1e-9  # terms are O(1e3): exact up to rounding


def test_small_angle_leg_heights_are_the_papers():
    m = HopperModel("small")
    z, th, ph = m.s("z"), m.s("theta"), m.s("phi")
    l, d = m.par("l"), m.par("d")
    printed = {"l1": z - l * th - d * ph, "l2": z + l * th - d * ph, "r2": z + l * th + d * ph}
    rng = np.random.default_rng(1)
    for leg, expr in printed.items():
        diff = ca.Function("d", [m.x, m.p], [m.leg_height(leg) - expr])
        for _ in range(5):
            assert float(diff(rng.normal(size=6), HopperParams().vector())) == 0.0
    # r1 is the fourth sign pair, not the printed copy of l2
    r1 = ca.Function("r1", [m.x, m.p], [m.leg_height("r1") - (z - l * th + d * ph)])
    assert float(r1(rng.normal(size=6), HopperParams().vector())) == 0.0
    assert set(LEGS) == {"l1", "l2", "r1", "r2"}
