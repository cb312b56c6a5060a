"""Hostile and careless use, as a new user meets it: signals at any moment, outputs that
cannot be written (inputs and settings: ``test_hostile_inputs.py``).

Each test pins one promise of the command line (``symhop.cli``): exit 130 and one line
for Ctrl-C with every earlier output unchanged; exit 2 and one line, naming the option
or file, for bad input, with nothing written.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from cli_run import run
from hostile_helpers import one_line_exit_2
from signal_tries import SYMHOP, foreground, tries

from symhop import interrupt, io
from symhop.cli import main

# -- Ctrl-C at random moments --------------------------------------------------------------

SIGNAL_CASES = [
    pytest.param(["codegen", "--out", "cg"], "cg", id="codegen over an earlier export"),
    pytest.param(["simulate", "--controller", "symhop", "--t-end", "100", "--out", "o.npz"],
                 "o.npz", id="simulate over an earlier file"),
]


@pytest.mark.parametrize("argv,output", SIGNAL_CASES)
def test_sigint_at_random_moments_exits_130_and_keeps_the_earlier_output(tmp_path, argv,
                                                                         output):
    subprocess.run([SYMHOP, *argv], cwd=tmp_path, capture_output=True, check=True)
    window, done, _ = tries(argv, tmp_path / output, tmp_path, n=12, seed=7)
    bad = [t for t in done if not t.ok]
    assert len(done) == 12 and not bad, (window, bad)
    assert all(t.stderr.startswith(f"symhop {argv[0]}: interrupted; ") for t in done)


def test_sigint_stops_a_long_engine_run_at_once(tmp_path):
    # a run of ~200 s: the engine polls Ctrl-C every few hundred steps (it went on to
    # the end of its C call before)
    proc = subprocess.Popen([SYMHOP, "simulate", "--controller", "symhop", "--t-end", "1e6"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=foreground)
    time.sleep(2.0)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError("the engine run did not stop on SIGINT") from None
    assert proc.returncode == 130
    assert err == "symhop simulate: interrupted; files already in place are unchanged\n"


def test_a_recorded_interrupt_stops_the_engine_and_raises():
    import numpy as np

    from symhop.models.registry import load_model
    from symhop.simulate import simulate

    spec = load_model("bouncing_ball")
    with interrupt.handling():
        interrupt._received.append(signal.SIGINT)  # as the handler records a Ctrl-C
        with pytest.raises(KeyboardInterrupt):
            simulate(spec.system, np.asarray(spec.initial_state()), 100.0)
    assert interrupt.received() is None and not interrupt.active()  # forgotten after


def test_a_swallowed_interrupt_still_exits_130_and_writes_nothing(capsys, tmp_path,
                                                                    monkeypatch):
    # CasADi's dispatch (and any `except Exception` that catches too much) may eat the
    # KeyboardInterrupt: the recorded signal ends the command at its next output
    import importlib

    cmd = importlib.import_module("symhop.simulate")
    real = cmd.simulate

    def swallowed(*args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)
        except KeyboardInterrupt:
            pass  # swallowed, as CasADi does
        return real(*args, **kwargs)

    monkeypatch.setattr(cmd, "simulate", swallowed)
    target = tmp_path / "o.npz"
    target.write_bytes(b"earlier")
    code, _, err = run(capsys, "simulate", "--t-end", "0.5", "--out", str(target))
    assert code == 130
    assert err == "symhop simulate: interrupted; files already in place are unchanged\n"
    assert target.read_bytes() == b"earlier" and os.listdir(tmp_path) == ["o.npz"]


def test_an_interrupt_after_the_output_was_renamed_says_so(capsys, tmp_path, monkeypatch):
    from symhop.cli import simulate as cli_simulate

    real = cli_simulate.listing

    def late(*args, **kwargs):  # called after the outputs are in place
        os.kill(os.getpid(), signal.SIGINT)
        return real(*args, **kwargs)

    monkeypatch.setattr(cli_simulate, "listing", late)
    target = tmp_path / "o.npz"
    code, _, err = run(capsys, "simulate", "--t-end", "0.5", "--out", str(target))
    assert code == 130 and target.exists()
    assert err == (f"symhop simulate: interrupted; it had written {target}; other files "
                   "already in place are unchanged\n")


# -- validate, then write -------------------------------------------------------------------

def test_an_unusable_plot_writes_no_trajectory(capsys, tmp_path):
    (tmp_path / "afile").write_text("mine")
    err = one_line_exit_2(capsys, "simulate", "--t-end", "0.1", "--out",
                           str(tmp_path / "o.npz"), "--plot", str(tmp_path / "afile" / "p.png"))
    assert f"--plot {tmp_path / 'afile' / 'p.png'}: {tmp_path / 'afile'} is a file" in err
    assert sorted(os.listdir(tmp_path)) == ["afile"]


def test_an_output_that_is_a_folder_is_refused_before_any_work(capsys, tmp_path):
    (tmp_path / "o.npz").mkdir()
    err = one_line_exit_2(capsys, "simulate", "--out", str(tmp_path / "o.npz"))
    assert "is a folder; give a file name" in err


def test_an_unwritable_folder_is_refused_before_any_work(capsys, tmp_path, monkeypatch):
    # root can write anywhere chmod allows, so the refusal is provoked where the probe
    # creates its file: what a read-only mount or a full quota does
    import tempfile

    real = tempfile.mkstemp

    def refused(*args, **kwargs):
        if str(kwargs.get("dir", "")) == str(tmp_path / "ro"):
            raise PermissionError(13, "Permission denied")
        return real(*args, **kwargs)

    (tmp_path / "ro").mkdir()
    monkeypatch.setattr(tempfile, "mkstemp", refused)
    err = one_line_exit_2(capsys, "simulate", "--out", str(tmp_path / "o.npz"), "--plot",
                           str(tmp_path / "ro" / "p.png"))
    assert f"--plot {tmp_path / 'ro' / 'p.png'}: cannot write in {tmp_path / 'ro'}" in err
    assert sorted(os.listdir(tmp_path)) == ["ro"] and os.listdir(tmp_path / "ro") == []


def test_two_options_naming_one_file_are_refused(capsys, tmp_path):
    from symhop.cli.common import check_outputs

    path = str(tmp_path / "x.png")
    with pytest.raises(Exception, match="--out and --plot name the same path"):
        check_outputs(files={"--out": path, "--plot": path})


def test_outputs_are_written_together_or_not_at_all(tmp_path):
    first, second = tmp_path / "a.txt", tmp_path / "b.txt"
    first.write_text("earlier")
    with pytest.raises(RuntimeError):
        with io.atomic_paths([first, second]) as (ta, tb):
            ta.write_text("new")
            raise RuntimeError("the second output failed")
    assert first.read_text() == "earlier" and sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_a_writers_error_names_the_users_path_not_the_temporary_file(tmp_path):
    target = tmp_path / "x.npz"
    with pytest.raises(OSError) as info:
        with io.atomic_path(target) as tmp:
            raise OSError(f"disk full while writing {tmp}")
    assert str(info.value) == f"disk full while writing {target}"
    assert os.listdir(tmp_path) == []


def test_a_symlinked_output_file_is_followed(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("earlier")
    (tmp_path / "link.txt").symlink_to(real)
    io.write_text(tmp_path / "link.txt", "new")
    assert (tmp_path / "link.txt").is_symlink() and real.read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["link.txt", "real.txt"]


def test_a_symlinked_output_folder_is_followed_never_replaced(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "old.txt").write_text("old")
    (tmp_path / "link").symlink_to(real)
    with io.staged_directory(tmp_path / "link", overwrite=True) as stage:
        (stage / "new.txt").write_text("new")
    assert (tmp_path / "link").is_symlink() and os.readlink(tmp_path / "link") == str(real)
    assert os.listdir(real) == ["new.txt"]
    assert sorted(os.listdir(tmp_path)) == ["link", "real"]  # no stray .tmp-old-*


def test_codegen_into_a_symlinked_earlier_export(capsys, tmp_path):
    real = tmp_path / "cg"
    assert run(capsys, "codegen", "--controller", "none", "--out", str(real))[0] == 0
    (real / "mine.txt").write_text("the user's")
    (tmp_path / "link").symlink_to(real)
    code, out, _ = run(capsys, "codegen", "--controller", "none", "--out",
                       str(tmp_path / "link"))
    assert code == 0 and "into" in out
    assert (tmp_path / "link").is_symlink() and (real / "mine.txt").read_text() == "the user's"
    assert (real / "sh_engine.c").exists()
    assert sorted(os.listdir(tmp_path)) == ["cg", "link"]


@pytest.mark.parametrize("prefix", ["sh", "sh_x", "SH", "casadi", "casadi_f", "main"])
def test_codegen_refuses_prefixes_of_the_engines_own_names(capsys, tmp_path, prefix):
    err = one_line_exit_2(capsys, "codegen", "--prefix", prefix, "--out",
                           str(tmp_path / "c"))
    assert f"--prefix: prefix {prefix!r} collides with the export's own files" in err
    assert os.listdir(tmp_path) == []


def test_codegen_into_a_folder_under_a_file_is_refused(capsys, tmp_path):
    (tmp_path / "afile").write_text("mine")
    err = one_line_exit_2(capsys, "codegen", "--out", str(tmp_path / "afile" / "c"))
    assert "is a file, not a folder" in err


def test_without_the_command_line_the_engine_is_not_polled():
    # a library user's Ctrl-C stays Python's: no C callback could swallow it
    assert not interrupt.active()
    assert main(["params"]) == 0 and not interrupt.active()


def test_an_ignored_sigint_stays_ignored():
    # a background job of a script inherits SIGINT ignored: symhop keeps it so
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupt.handling():
            assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) != signal.SIG_DFL
    finally:
        signal.signal(signal.SIGINT, previous)


def test_interrupt_handling_restores_the_previous_handlers():
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM),
              sys.unraisablehook)
    with interrupt.handling():
        assert interrupt.active()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM),
            sys.unraisablehook) == before

