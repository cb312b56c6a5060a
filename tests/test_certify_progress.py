"""``symhop certify`` counts the claims it decides on a progress bar at a terminal, with
or without its cache, and prints nothing more when stderr is not a terminal."""

from __future__ import annotations

import sys
import threading

import pytest
from cli_run import run
from hostile_helpers import Terminal

from symhop import progress


@pytest.mark.parametrize("cache", ["--no-cache", "--cache-dir"])
def test_certify_counts_its_claims_at_a_terminal_with_or_without_its_cache(
        capsys, monkeypatch, tmp_path, cache):
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    monkeypatch.setattr(progress, "DELAY", 0.0)
    where = [cache] if cache == "--no-cache" else [cache, str(tmp_path / "sos")]
    code, out, _ = run(capsys, "certify", "--model", "bouncing_ball", "--jobs", "1", *where)
    assert code == 0 and "certified 3, refuted 0" in out
    assert "symhop certify: claims decided: 3 claims" in term.text
    assert term.text.endswith("\r")  # the bar is cleared: the table is what stays


def test_certify_shows_no_progress_when_stderr_is_not_a_terminal(capsys, monkeypatch):
    monkeypatch.setattr(progress, "DELAY", 0.0)
    code, _, err = run(capsys, "certify", "--model", "bouncing_ball", "--jobs", "1",
                       "--no-cache")
    assert code == 0 and err == ""


def test_a_bar_starts_no_thread_so_the_worker_pools_may_still_fork(monkeypatch):
    monkeypatch.setattr(sys, "stderr", Terminal())
    monkeypatch.setattr(progress, "DELAY", 0.0)
    before = threading.active_count()
    with progress.bar(None, "claims", unit=" claims") as bar:
        bar.update()
        assert threading.active_count() == before
