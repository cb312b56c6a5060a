"""Compile directories in the cache: a build killed mid-compile leaves its directory, and
a later build on the host removes it once it is an hour old, never a live build's or
another host's."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

from symhop.engine.library import build_dir

KILLED = """
import os, pathlib, signal
from symhop.engine.library import build_dir
d = build_dir()
pathlib.Path(d.name, "fields.c").write_text("x" * 1000)
print(d.name, flush=True)
os.kill(os.getpid(), signal.SIGKILL)  # as gcc's parent killed by SIGKILL or SIGTERM
"""


def test_a_killed_builds_directory_is_removed_by_the_next_build(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMHOP_CACHE", str(tmp_path))
    run = subprocess.run([sys.executable, "-c", KILLED], capture_output=True, text=True)
    assert run.returncode == -9, run.stderr
    left = Path(run.stdout.split()[0])
    assert left.parent == tmp_path
    assert (left / "fields.c").exists()  # what SIGKILL leaves behind
    with build_dir():  # not yet: under an hour old
        assert left.exists()
    os.utime(left, (time.time() - 7200,) * 2)
    other_host = tmp_path / ".build-elsewhere-999999999-abc"  # its pid: likely dead
    other_host.mkdir()
    odd = tmp_path / f"{left.name.rsplit('-', 2)[0]}-99999999999999999999-x"  # not a pid
    odd.mkdir()
    live = build_dir()  # this process: alive
    for d in (other_host, odd, Path(live.name)):
        os.utime(d, (time.time() - 7200,) * 2)
    try:
        with build_dir():
            assert not left.exists()
            assert other_host.exists() and odd.exists() and Path(live.name).exists()
    finally:
        live.cleanup()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([other_host.name, odd.name])


def test_a_host_name_is_a_literal_file_name(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMHOP_CACHE", str(tmp_path))
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # a pid whose process has ended
    for name in ("a/b", "host[1]", "*", "vm-7.lan"):
        monkeypatch.setattr(socket, "gethostname", lambda name=name: name)
        with build_dir() as d:
            made = Path(d)
            assert made.parent == tmp_path and made.name.split("-")[2] == str(os.getpid())
        stale = made.with_name(f"{made.name.split('-')[0]}-{made.name.split('-')[1]}-"
                               f"{gone.pid}-x")
        stale.mkdir()
        os.utime(stale, (time.time() - 7200,) * 2)
        with build_dir():
            assert not stale.exists(), name
