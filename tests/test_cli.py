"""The command line as a user meets it."""

import json

import numpy as np
import pytest
from cli_run import run

from symhop.cli import main


def test_simulate_json_has_the_documented_keys(capsys):
    code, out, _ = run(capsys, "simulate", "--height", "2", "--theta0", "0.3", "--phi0", "0.1",
                       "--t-end", "2", "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("status", "n_events", "modes_visited", "apex_heights", "final_state",
                "energy_drift"):
        assert key in data
    assert data["status"] == "completed" and data["energy_drift"] < 1e-10
    assert set(data["final_state"]) == {"z", "theta", "phi", "zdot", "thetadot", "phidot"}


@pytest.mark.parametrize("argv,match", [
    (["simulate", "--param", "M=-1"], "parameter 'M' = -1.0 is outside its accepted range"),
    (["simulate", "--param", "mass=1"], "unknown parameter 'mass'"),
    (["simulate", "--param", "M"], "--param expects NAME=VALUE"),
    (["simulate", "--height", "-2"], "argument --height: must be > 0"),
    (["simulate", "--controller", "pid"], "controller must be one of none, paper, symhop"),
    (["simulate", "--out", "traj.txt"], "--out must end in .npz or .csv"),
    (["simulate", "--t-end", "1", "--step", "2"], "--step must be in"),
])
def test_bad_options_get_one_line_and_exit_2(capsys, argv, match):
    with pytest.raises(SystemExit) as info:
        code = main(argv)
        raise SystemExit(code)
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


def test_out_and_plot_write_files(capsys, tmp_path):
    npz, csv, png = tmp_path / "t.npz", tmp_path / "t.csv", tmp_path / "t.png"
    for target in (npz, csv):
        code, _, _ = run(capsys, "simulate", "--height", "1.5", "--t-end", "1",
                         "--out", str(target))
        assert code == 0
    code, _, _ = run(capsys, "simulate", "--height", "1.5", "--t-end", "1", "--plot", str(png))
    data = np.load(npz)
    assert data["x"].shape[1] == 6 and data["t"][-1] == pytest.approx(1.0)
    assert csv.read_text().splitlines()[0].startswith("t,z,theta,phi")
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_params_lists_every_parameter_with_its_unit(capsys):
    from symhop.hopper import PARAM_NAMES

    code, out, _ = run(capsys, "params", "--json")

    def no_constant(name):
        raise AssertionError(f"{name} is not JSON")

    data = json.loads(out, parse_constant=no_constant)
    assert data["M"]["range"] == [0.0, None]
    assert code == 0 and list(data) == list(PARAM_NAMES)
    assert data["M"]["default"] == 2.6 and data["M"]["unit"] == "kg"
    code, out, _ = run(capsys, "params")
    assert out.splitlines()[0].startswith("M ")


# -- one error convention --------------------------------------------------------------

def _exit(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's own exits (--version, usage errors)
        return exc.code


def test_version_prints_the_package_version(capsys):
    from importlib.metadata import version

    assert _exit(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"symhop {version('symhop')}"


@pytest.mark.parametrize("argv,match", [
    (["--bogus"], "unrecognized arguments: --bogus"),
    ([], "a command is required: one of certify, codegen"),
    (["simulate", "--param", "M=3", "--param", "M=4"], "--param M given twice"),
    (["simulate", "--t-end", "1", "--step", "2"], "--step must be in [1e-07, 1] s"),
])
def test_usage_errors_say_what_is_wrong_on_one_line(capsys, argv, match):
    assert _exit(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1 and "Traceback" not in err


def test_negative_numbers_are_option_values(capsys):
    code, out, err = run(capsys, "simulate", "--zdot0", "-1e6", "--theta0", "-.1",
                         "--t-end", "0.01", "--json")
    assert code == 0, err
    assert json.loads(out)["status"] == "constraint"  # thrown into the floor at 1e6 m/s


def test_a_run_shorter_than_the_default_step_is_not_blamed_on_step(capsys):
    code, out, err = run(capsys, "simulate", "--t-end", "1e-9", "--json")
    assert code == 0 and "--step" not in err
    data = json.loads(out)
    assert data["t_final"] == pytest.approx(1e-9) and data["step"] is None  # adaptive


def test_the_json_records_every_parameter_of_the_run(capsys):
    from symhop.hopper import PARAM_NAMES

    code, out, _ = run(capsys, "simulate", "--param", "M=3", "--t-end", "0.01", "--json")
    params = json.loads(out)["params"]
    assert code == 0 and list(params) == list(PARAM_NAMES)
    assert params["M"] == 3.0 and params["k"] == 1100.0


@pytest.mark.parametrize("where,match", [
    ("proc", "--out /proc/x.npz: cannot write in /proc"),
    ("file", "is a file, not a folder"),
])
def test_unwritable_outputs_name_the_users_path(capsys, tmp_path, where, match):
    target = "/proc/x.npz"
    if where == "file":
        (tmp_path / "afile").write_text("mine")
        target = str(tmp_path / "afile" / "run.npz")
    code, _, err = run(capsys, "simulate", "--t-end", "0.01", "--out", target)
    assert code == 2 and match in err and err.count("\n") == 1
    assert ".tmp-" not in err and "File exists" not in err
    if where == "file":
        assert (tmp_path / "afile").read_text() == "mine"


def test_output_files_get_the_users_umask(capsys, tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        for name in ("t.npz", "t.csv"):
            code, _, _ = run(capsys, "simulate", "--t-end", "0.01", "--out",
                             str(tmp_path / name))
            assert code == 0
            assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644
    finally:
        os.umask(old)


# -- Ctrl-C ------------------------------------------------------------------------------

def test_sigterm_is_one_line_exit_143_and_cleans_up(capsys, monkeypatch, tmp_path):
    import importlib
    import os
    import signal

    cmd = importlib.import_module("symhop.simulate")  # what the command calls when it runs

    def terminated(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)  # a real signal, to main()'s handler
        raise AssertionError("SIGTERM was not delivered")

    before = signal.getsignal(signal.SIGTERM)
    monkeypatch.setattr(cmd, "simulate", terminated)
    code, _, err = run(capsys, "simulate", "--out", str(tmp_path / "x.npz"))
    assert code == 143 and err == "symhop simulate: terminated; files already in place are " \
                                  "unchanged\n"
    assert signal.getsignal(signal.SIGTERM) == before and os.listdir(tmp_path) == []


def test_a_forked_worker_dies_of_sigterm_quietly():
    # a fork pool's worker inherits main()'s handler and the pool ends it with SIGTERM
    # when it closes: it printed a _Terminated traceback (symhop certify did)
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent("""
        import os, signal, time
        from symhop.cli import _sigterm_handler
        signal.signal(signal.SIGTERM, _sigterm_handler(os.getpid()))
        child = os.fork()
        if child == 0:
            time.sleep(30)
            os._exit(0)
        time.sleep(0.3)
        os.kill(child, signal.SIGTERM)
        _, status = os.waitpid(child, 0)
        print(os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGTERM)
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert (done.stdout, done.stderr) == ("True\n", "")


def test_an_interrupt_is_one_line_and_exit_130(capsys, monkeypatch):
    import importlib

    # the command imports the simulator when it runs: patch it where it lives
    engine = importlib.import_module("symhop.simulate")

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(engine, "simulate", interrupted)
    code, out, err = run(capsys, "simulate", "--t-end", "0.01")
    assert code == 130 and out == ""
    assert err == "symhop simulate: interrupted; files already in place are unchanged\n"


def test_a_real_sigint_leaves_the_previous_output_intact(tmp_path, sig="SIGINT", code=130,
                                                         word="interrupted"):
    import os
    import subprocess
    import sys

    out = tmp_path / "run.npz"
    out.write_bytes(b"previous")
    # The process sends itself a real signal once the run has started (no race with a
    # sleep: the integration may be fast or slow on a loaded machine).
    script = ("import os, signal, sys\n"
              "import importlib\n"
              "cmd = importlib.import_module('symhop.simulate')  # what the command calls\n"
              "def interrupted(*a, **k):\n"
              f"    os.kill(os.getpid(), signal.{sig})\n"
              "    raise AssertionError('the signal was not delivered')\n"
              "cmd.simulate = interrupted\n"
              "from symhop.cli import main\n"
              "raise SystemExit(main(sys.argv[1:]))\n")
    proc = subprocess.run([sys.executable, "-c", script, "simulate", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == code, proc.stderr
    assert proc.stderr == f"symhop simulate: {word}; files already in place are unchanged\n"
    assert out.read_bytes() == b"previous" and os.listdir(tmp_path) == ["run.npz"]


@pytest.mark.parametrize("level", ["0/1", "-1/2", "1/0", "abc"])
def test_certify_level_must_be_a_positive_rational(capsys, level):
    assert _exit(["certify", f"--level={level}"]) == 2
    err = capsys.readouterr().err
    assert "argument --level:" in err and err.count("\n") == 1


def test_orbit_exits_1_when_newton_does_not_converge(capsys, monkeypatch):
    import importlib
    import types

    cmd = importlib.import_module("certify.orbit.model")  # where the command imports from

    nan = float("nan")
    message = "no convergence in 30 Newton steps (|P(y) - y| = 1.0e-02)"
    full = types.SimpleNamespace(converged=False, message=message)
    fake = types.SimpleNamespace(
        controller="none", seconds=0.1, full=full, subsystems=(), fd_error=nan,
        step_error=nan, certificate=None,
        as_dict=lambda: {"full": {"converged": False, "message": message}})
    monkeypatch.setattr(cmd, "analyse_model", lambda *a, **k: fake)
    monkeypatch.setattr(cmd, "cycle_events", lambda *a, **k: [])
    monkeypatch.setattr(cmd, "format_fixed_point", lambda fp, title: [f"{title}: {fp.message}"])
    code, out, _ = run(capsys, "orbit", "--no-fd")
    assert code == 1 and "NOT CONVERGED" in out.splitlines()[-1] and message in out
    code, out, _ = run(capsys, "orbit", "--no-fd", "--json")
    assert code == 1 and json.loads(out)["full"]["converged"] is False


# -- validity of a run -------------------------------------------------------------------

@pytest.mark.parametrize("argv,kind", [
    (["--theta0", "0.7"], "small_angle"),
    (["--kinematics", "exact", "--theta0", "3.14"], "turned_over"),
])
def test_a_run_outside_its_models_range_is_flagged(capsys, argv, kind):
    code, out, _ = run(capsys, "simulate", "--t-end", "0.01", "--json", *argv)
    data = json.loads(out)
    assert code == 0 and data["status"] == "completed"
    assert [w["kind"] for w in data["warnings"]] == [kind]
    code, out, _ = run(capsys, "simulate", "--t-end", "0.01", *argv)
    assert "1 validity warning(s)" in out.splitlines()[0] and "WARNING: " in out


def test_a_run_inside_its_models_range_has_no_warnings(capsys):
    code, out, _ = run(capsys, "simulate", "--t-end", "0.01", "--theta0", "0.5", "--json")
    assert code == 0 and json.loads(out)["warnings"] == []


def test_validity_thresholds_are_the_documented_ones():
    from symhop.hopper import build_hopper
    from symhop.hopper.validity import SMALL_ANGLE_LIMIT, validity_warnings

    t = np.array([0.0, 1.0, 2.0])
    x = np.zeros((3, 6))
    x[:, 2] = [0.0, SMALL_ANGLE_LIMIT, -12.0]  # roll: on the limit at t = 1, far out at 2
    (w,) = validity_warnings(build_hopper(), t, x)
    assert (w.kind, w.time, w.value) == ("small_angle", 2.0, 12.0)
    # with the run's located crossing of the limit, that is the time reported
    (w,) = validity_warnings(build_hopper(), t, x, [("small_angle:phi-", 1.5)])
    assert w.time == 1.5
    x[:, 2] = [0.0, 1.5, 1.6]  # exact: cos(phi) < 0 only past pi/2
    exact = build_hopper(kinematics="exact")
    assert validity_warnings(exact, t[:2], x[:2]) == ()
    x[:, 1] = [0.0, 1.0, 1.0]
    (w,) = validity_warnings(exact, t, x)
    assert w.kind == "turned_over" and w.time == 2.0


# -- correct summaries -------------------------------------------------------------------

def _fake_basin(monkeypatch, converged):
    """A 3x3 basin whose cells converge where ``converged(theta0, phi0)`` (no simulation)."""
    import certify.orbit.basin as basin
    from symhop.models import load_model

    def tasks(fn, items, **kwargs):
        return [{"outcome": "converged" if converged(dict(t.start)["theta0"],
                                                      dict(t.start)["phi0"]) else "low_hop",
                 "hops": 1, "distance": 0.0, "seconds": 0.0} for t in items]

    monkeypatch.setattr(basin, "run_tasks", tasks)
    return basin.basin_map(load_model("hopper"), np.zeros(6), n=3, extent=1.0,
                           progress=False)


def test_the_basin_summary_counts_what_converged(monkeypatch):
    only_upright = _fake_basin(monkeypatch, lambda th, ph: th == 0 and ph == 0)
    assert only_upright.radius_estimate() == 0.0
    assert only_upright.summary().startswith("1 of 9 cells converged (11.1%); every sampled "
                                             "start with max(|theta0|, |phi0|) <= 0.000")
    none = _fake_basin(monkeypatch, lambda th, ph: False)
    assert none.radius_estimate() is None and "nearest to the centre did not" in none.summary()
    every = _fake_basin(monkeypatch, lambda th, ph: True)
    assert every.radius_estimate() == 1.0 and every.summary().startswith("9 of 9")


def test_the_basin_json_outcome_is_indexed_phi_then_theta(monkeypatch):
    data = _fake_basin(monkeypatch, lambda th, ph: th > 0.5 and ph == 0).as_dict()
    assert data["axes"] == ["phi0", "theta0"]
    phi, theta = data["values"]["phi0"], data["values"]["theta0"]
    cells = [(phi[i], theta[j]) for i, row in enumerate(data["outcome"])
             for j, o in enumerate(row) if o == "converged"]
    assert cells == [(0.0, 1.0)]
