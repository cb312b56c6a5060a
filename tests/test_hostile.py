"""Hostile and careless input, as a new user gives it: signals at any moment, outputs
that cannot be written, inputs that are not files, builders that exit, absurd settings.

Each test pins one promise of the command line (``symhop.cli``): exit 130 and one line
for Ctrl-C with every earlier output unchanged; exit 2 and one line, naming the option
or file, for bad input, with nothing written.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest
from cli_run import run
from signal_tries import SYMHOP, tries

from symhop import interrupt, io, progress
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
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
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

def _one_line_exit_2(capsys, *argv: str) -> str:
    try:
        code, _, err = run(capsys, *argv)
    except SystemExit as exc:  # argparse's own refusals
        code, err = int(exc.code or 0), capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert ".tmp-" not in err
    return err


def test_an_unusable_plot_writes_no_trajectory(capsys, tmp_path):
    (tmp_path / "afile").write_text("mine")
    err = _one_line_exit_2(capsys, "simulate", "--t-end", "0.1", "--out",
                           str(tmp_path / "o.npz"), "--plot", str(tmp_path / "afile" / "p.png"))
    assert f"--plot {tmp_path / 'afile' / 'p.png'}: {tmp_path / 'afile'} is a file" in err
    assert sorted(os.listdir(tmp_path)) == ["afile"]


def test_an_output_that_is_a_folder_is_refused_before_any_work(capsys, tmp_path):
    (tmp_path / "o.npz").mkdir()
    err = _one_line_exit_2(capsys, "simulate", "--out", str(tmp_path / "o.npz"))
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
    err = _one_line_exit_2(capsys, "simulate", "--out", str(tmp_path / "o.npz"), "--plot",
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
    err = _one_line_exit_2(capsys, "codegen", "--prefix", prefix, "--out",
                           str(tmp_path / "c"))
    assert f"--prefix: prefix {prefix!r} collides with the export's own files" in err
    assert os.listdir(tmp_path) == []


def test_codegen_into_a_folder_under_a_file_is_refused(capsys, tmp_path):
    (tmp_path / "afile").write_text("mine")
    err = _one_line_exit_2(capsys, "codegen", "--out", str(tmp_path / "afile" / "c"))
    assert "is a file, not a folder" in err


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
            "larger than 256 MiB": big, "a folder": folder}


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
    with pytest.raises(io.InputFileError, match="is not UTF-8 text"):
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


@pytest.mark.parametrize("kind,what", [("folder", "is a folder, not a file"),
                                       ("fifo", "is a FIFO (named pipe), not a file")])
def test_a_model_file_that_is_not_a_file_says_what_it_is(capsys, tmp_path, kind, what):
    path = tmp_path / "model.py"
    if kind == "folder":
        path.mkdir()
    else:
        os.mkfifo(path)
    err = _one_line_exit_2(capsys, "simulate", "--model", f"{path}:build")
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
    err = _one_line_exit_2(capsys, "simulate", "--model", f"{path}:build")
    assert match in err and "exits.py" in err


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
    err = _one_line_exit_2(capsys, "simulate", *argv)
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


class _Terminal:
    """A stderr that says it is a terminal and keeps what is written."""

    def __init__(self) -> None:
        self.text = ""

    def isatty(self) -> bool:
        return True

    def write(self, s: str) -> int:
        self.text += s
        return len(s)

    def flush(self) -> None:
        pass


def test_progress_shows_only_at_a_terminal_and_after_the_delay(monkeypatch):
    term = _Terminal()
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

    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    seen: list[float] = []
    monkeypatch.setattr(progress, "engine_tick", seen.append)
    spec = load_model("van_der_pol")
    with interrupt.handling(), progress.engine_time(200.0, "simulate"):
        simulate(spec.system, np.asarray(spec.initial_state()), 200.0)
    assert seen and seen == sorted(seen) and 0 <= seen[0] < seen[-1] <= 200.0


def test_without_the_command_line_the_engine_is_not_polled():
    # a library user's Ctrl-C stays Python's: no C callback could swallow it
    assert not interrupt.active()
    assert main(["params"]) == 0 and not interrupt.active()


def test_interrupt_handling_restores_the_previous_handlers():
    before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM),
              sys.unraisablehook)
    with interrupt.handling():
        assert interrupt.active()
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM),
            sys.unraisablehook) == before

