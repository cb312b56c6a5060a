"""Hostile input, as a new user gives it: inputs that are not files or are huge, model
files that exit, absurd settings; and summaries and progress that stay readable.

Each refusal is exit 2 and one line naming the option or file (``symhop.cli``).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time

import pytest
from cli_run import run
from hostile_helpers import Terminal, one_line_exit_2
from signal_tries import SYMHOP

from symhop import interrupt, io, progress

# -- bounded inputs -------------------------------------------------------------------------

@pytest.fixture
def hostile_files(tmp_path):
    """A FIFO, a link to /dev/zero, a sparse 2 GB file and a folder."""
    fifo = tmp_path / "cert.fifo"
    os.mkfifo(fifo)
    zero = tmp_path / "zero.json"
    zero.symlink_to("/dev/zero")
    big = tmp_path / "big.json"
    with open(big, "wb") as fh:
        fh.truncate(2 * 2**30)
    folder = tmp_path / "folder.json"
    folder.mkdir()
    return {"a FIFO (named pipe)": fifo, "a character device": zero,
            "larger than 256 MiB": big, "a directory": folder}


def test_the_shared_reader_refuses_what_is_not_a_small_regular_file(hostile_files):
    for what, path in hostile_files.items():
        start = time.monotonic()
        with pytest.raises(io.InputFileError, match=re.escape(f"certificate {path} is {what}")):
            io.read_bounded(path, "certificate")
        assert time.monotonic() - start < 1.0


def test_the_shared_reader_can_refuse_links_as_the_sos_cache_does(tmp_path):
    (tmp_path / "real.json").write_text("{}")
    (tmp_path / "link.json").symlink_to(tmp_path / "real.json")
    assert io.read_bounded(tmp_path / "link.json") == b"{}"
    with pytest.raises(io.InputFileError, match="is a symbolic link, not followed"):
        io.read_bounded(tmp_path / "link.json", follow=False)


def test_checking_an_output_leaves_nothing_behind(tmp_path):
    io.check_output(tmp_path / "new" / "deeper" / "x.npz", "--out")
    io.check_output_folder(tmp_path / "c", "--out")
    assert os.listdir(tmp_path) == []


def test_the_shared_reader_reads_a_file_and_says_when_it_is_missing(tmp_path):
    (tmp_path / "a.json").write_text("{}")
    assert io.read_text_bounded(tmp_path / "a.json") == "{}"
    with pytest.raises(io.InputFileError, match="does not exist"):
        io.read_bounded(tmp_path / "missing.json")
    (tmp_path / "bin").write_bytes(b"\xff\xfe")
    with pytest.raises(io.InputFileError, match="cannot read .*: not UTF-8 text"):
        io.read_text_bounded(tmp_path / "bin")


def test_verify_on_a_fifo_a_device_and_a_huge_file_is_one_line_within_a_second(
        capsys, hostile_files):
    for what, path in hostile_files.items():
        start = time.monotonic()
        code, out, err = run(capsys, "verify", str(path))
        assert time.monotonic() - start < 1.0, what
        assert code == 2 and out == "" and err.count("\n") == 1, err
        assert err == f"symhop verify: error: certificate {path} is {what}" + (
            ", the most symhop reads (2048 MiB)\n" if what.startswith("larger") else
            ", not a file\n")


def test_verify_on_a_fifo_does_not_block_as_a_process(hostile_files):
    done = subprocess.run([SYMHOP, "verify", str(hostile_files["a FIFO (named pipe)"])],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stderr.count("\n") == 1


@pytest.mark.parametrize("kind,what", [("folder", "is a directory, not a file"),
                                       ("fifo", "is a FIFO (named pipe), not a file")])
def test_a_model_file_that_is_not_a_file_says_what_it_is(capsys, tmp_path, kind, what):
    path = tmp_path / "model.py"
    if kind == "folder":
        path.mkdir()
    else:
        os.mkfifo(path)
    err = one_line_exit_2(capsys, "simulate", "--model", f"{path}:build")
    assert f"--model: model file '{path}' {what}" in err


# -- a user's code that exits -------------------------------------------------------------

@pytest.mark.parametrize("body,match", [
    ("import sys\ndef build(**kw):\n    sys.exit(0)\n", "build failed: it called sys.exit(0)"),
    ("def build(**kw):\n    raise SystemExit\n", "build failed: it called sys.exit(None)"),
    ("raise SystemExit(0)\n", "failed: it called sys.exit(0)"),
])
def test_a_model_that_exits_is_an_error_naming_the_file(capsys, tmp_path, body, match):
    path = tmp_path / "exits.py"
    path.write_text(body)
    err = one_line_exit_2(capsys, "simulate", "--model", f"{path}:build")
    assert match in err and "exits.py" in err


def test_certify_checks_its_certificate_path_before_any_work(capsys, tmp_path, monkeypatch):
    """An unusable ``--out`` is refused before extraction or any solve starts."""
    from certify.sos.decide import run as sos_run

    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setattr(sos_run, "Run", None)  # any use of the solver path would fail
    err = one_line_exit_2(capsys, "certify", "--model", "bouncing_ball",
                          "--out", str(blocker / "c.json"))
    assert "--out" in err and "is a file, not a folder" in err


# -- absurd settings ------------------------------------------------------------------------

@pytest.mark.parametrize("argv,match", [
    (["--atol", "1e300"], "argument --atol: must be in [1e-300, 1], got 1e300"),
    (["--rtol", "0"], "argument --rtol: must be in [1e-15, 0.1], got 0"),
    (["--rtol", "1e-300"], "argument --rtol: must be in [1e-15, 0.1]"),
    (["--step", "1e-300"], "--step must be in [5e-07, 5] s for --t-end 5 (at most "
                           "10,000,000 steps), got 1e-300"),
    (["--step", "0"], "argument --step: must be > 0, got 0"),
])
def test_absurd_tolerances_and_steps_are_refused_with_the_range(capsys, argv, match):
    err = one_line_exit_2(capsys, "simulate", *argv)
    assert match in err


# -- readable summaries, progress -----------------------------------------------------------

def test_a_long_list_is_summarised_by_count_and_last_values():
    from symhop.cli.common import listing

    assert listing([], ".1f") == "none"
    assert listing([1.0, 2.0], ".1f") == "1.0, 2.0"
    text = listing([float(i) for i in range(33_000)], ".1f")
    assert text == ("33,000 values: 0.0, 1.0, 2.0, ..., 32995.0, 32996.0, 32997.0, 32998.0, "
                    "32999.0 (every one in --json)")


def test_simulate_prints_a_count_for_many_apexes(capsys):
    code, out, _ = run(capsys, "simulate", "--t-end", "100")
    line = next(ln for ln in out.splitlines() if ln.startswith("apex heights"))
    assert code == 0 and "values:" in line and "(every one in --json)" in line
    assert len(line) < 200


def test_progress_shows_only_at_a_terminal_and_after_the_delay(monkeypatch):
    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    with progress.working("quick"):
        pass
    assert term.text == ""
    monkeypatch.setattr(progress, "DELAY", 0.0)
    with progress.working("compiling the engine"):
        time.sleep(1.2)
    assert "compiling the engine ... 1 s" in term.text


def test_the_engine_reports_its_time_to_a_progress_bar(monkeypatch):
    import numpy as np

    from symhop.models.registry import load_model
    from symhop.simulate import simulate

    term = Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    seen: list[float] = []
    monkeypatch.setattr(progress, "engine_tick", seen.append)
    spec = load_model("van_der_pol")
    with interrupt.handling(), progress.engine_time(200.0, "simulate"):
        simulate(spec.system, np.asarray(spec.initial_state()), 200.0)
    assert seen and seen == sorted(seen) and 0 <= seen[0] < seen[-1] <= 200.0
