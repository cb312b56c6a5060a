"""Trajectory.save writes through the one atomic writer (symhop.io): the file appears
whole with the user's umask mode, or the earlier file stays as it was."""

from __future__ import annotations

import csv
import os
import signal
import stat

import numpy as np
import pytest

from symhop import interrupt
from symhop.examples import bouncing_ball
from symhop.io import umask
from symhop.simulate import simulate


@pytest.fixture(scope="module")
def traj():
    return simulate(bouncing_ball(0.8), [1.0, 0.0], 2.0)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.fixture
def earlier(tmp_path):
    """A file ``run.npz`` holding ``b"earlier"``, alone in its folder."""
    path = tmp_path / "run.npz"
    path.write_bytes(b"earlier")
    return path


def _kept_alone(path) -> bool:
    """``path`` holds what :func:`earlier` wrote, and no temporary stands beside it."""
    return path.read_bytes() == b"earlier" and list(path.parent.iterdir()) == [path]


@pytest.mark.parametrize("name", ["run.npz", "run.csv", "RUN.NPZ"])
def test_a_saved_trajectory_reads_back_with_its_samples(traj, tmp_path, name):
    path = traj.save(tmp_path / "sub" / name)
    assert sorted(p.name for p in path.parent.iterdir()) == [name]
    if name.lower().endswith(".npz"):
        with np.load(path) as data:
            np.testing.assert_array_equal(data["t"], traj.t)
            np.testing.assert_array_equal(data["x"], traj.x)
            assert data["state_names"].tolist() == list(traj.system.state_names)
            assert len(data["event_times"]) == len(traj.events) > 0
    else:
        rows = list(csv.reader(path.read_text().splitlines()))
        assert rows[0] == ["t", *traj.system.state_names, "mode"]
        assert len(rows) == len(traj.t) + 1
        np.testing.assert_array_equal(np.array(rows[1:], float)[:, 0], traj.t)


def test_a_saved_trajectory_gets_the_umask_mode_not_the_private_temporary_one(traj,
                                                                               tmp_path):
    old = os.umask(0o027)
    try:
        assert umask() == 0o027
        assert _mode(traj.save(tmp_path / "run.npz")) == 0o640
        assert _mode(traj.save(tmp_path / "run.csv")) == 0o640
    finally:
        os.umask(old)


def test_a_failed_save_keeps_the_earlier_file_and_leaves_no_temporary(traj, earlier,
                                                                      monkeypatch):
    def half_then_fail(fh, **arrays):
        fh.write(b"half")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", half_then_fail)
    with pytest.raises(OSError, match="No space left"):
        traj.save(earlier)
    assert _kept_alone(earlier)


def test_an_interrupted_save_replaces_nothing(traj, earlier):
    with interrupt.handling():
        interrupt._received.append(signal.SIGINT)  # as the handler records a Ctrl-C
        with pytest.raises(KeyboardInterrupt):
            traj.save(earlier)
    assert _kept_alone(earlier)


def test_a_saved_trajectory_follows_a_symbolic_link(traj, tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("earlier")
    (tmp_path / "link.csv").symlink_to(real)
    traj.save(tmp_path / "link.csv")
    assert (tmp_path / "link.csv").is_symlink()
    assert real.read_text().startswith("t,")


def test_a_trajectory_refuses_a_file_type_it_cannot_write(traj, tmp_path):
    with pytest.raises(ValueError, match=r"must end in \.npz or \.csv, got 'run\.txt'"):
        traj.save(tmp_path / "run.txt")
    assert list(tmp_path.iterdir()) == []
