"""The C export computes what the Python model computes (gcc compiles it here)."""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import replace

import numpy as np
import pytest

from symhop.cli import main
from symhop.codegen import DEFAULT_CONTROLLER, export_hopper, silence_unused
from symhop.codegen.crosscheck import (
    compare_blocks,
    compare_closed_loop,
    make,
    parse_example,
    run_example,
)
from symhop.codegen.export import check_precision, check_prefix
from symhop.hopper import build_hopper, make_controller

pytestmark = pytest.mark.skipif(shutil.which("cc") is None or shutil.which("make") is None,
                                reason="needs a C compiler and make")
FAST = "-std=c99 -Wall -Wextra -Werror -O0"  # quicker builds where -O2 is tested elsewhere


@pytest.fixture(scope="module")
def ours(tmp_path_factory):
    hopper = build_hopper(controller=make_controller(DEFAULT_CONTROLLER))
    export = export_hopper(hopper, tmp_path_factory.mktemp("c_double"))
    make(export.out)  # the Makefile's flags: -std=c99 -Wall -Wextra -Werror -O2
    return hopper, export


def test_the_exported_default_is_the_projects_own_law(ours):
    # the C export's default must be the project's law, not the "none" fallback taken
    # when it is missing from the registry (a silently uncontrolled robot)
    hopper, export = ours
    assert DEFAULT_CONTROLLER == "symhop" and hopper.controller.name == "symhop"
    assert "--controller symhop" in (export.out / "main.c").read_text()


def test_generated_sources_use_no_heap_and_carry_the_flags(ours):
    _, export = ours
    sources = sorted(export.out.glob("*.[ch]"))
    assert len(sources) >= 16
    heap = re.compile(r"\b(malloc|calloc|realloc|free)\s*\(")
    for path in sources:
        assert not heap.search(path.read_text()), path.name
    assert "-std=c99 -Wall -Wextra -Werror -O2" in (export.out / "Makefile").read_text()
    header = (export.out / f"{export.prefix}.h").read_text()
    for word in ("arg", "res", "iw", "w"):
        define = re.search(rf"^#define {export.prefix.upper()}_SZ_{word.upper()} (\d+)$",
                           header, re.M)
        largest = max(getattr(b, f"sz_{word}") for b in export.blocks)
        assert define and int(define.group(1)) == max(1, largest), word


def test_every_block_matches_python_to_rounding_on_10000_states(ours):
    hopper, export = ours
    result = compare_blocks(hopper, export, n=10_000, seed=1)
    print(f"\ndouble, {result.n_states} states, {result.modes_covered} modes: "
          f"max mixed relative error per block {result.errors}")
    assert result.modes_covered == len(hopper.system.modes)
    assert set(result.errors) == {"control", "flow", "closedflow", "guards", "gdot", "domain",
                                  "energy"}
    # the C's tanh is sh_tanh (<= 1.5 ulp), the virtual machine's the C library's: the
    # blocks agree to rounding, and the flows up to the springs' gain k l / I ~ 1e4
    assert max(result.errors[k] for k in ("control", "guards", "domain", "energy")) <= 1e-14
    assert max(result.errors[k] for k in ("flow", "closedflow", "gdot")) <= 1e-11
    assert result.mode_select_mismatches == 0
    assert result.bag_mismatches == 0
    assert result.next_mismatches == 0


def test_float_export_error_is_measured_and_bounded(tmp_path):
    hopper = build_hopper(controller=make_controller(DEFAULT_CONTROLLER))
    export = export_hopper(hopper, tmp_path, precision="float")
    assert "#define casadi_real float" in (tmp_path / f"{export.prefix}_control.h").read_text()
    result = compare_blocks(hopper, export, n=10_000, seed=2, cflags=FAST)
    print(f"\nfloat: elementwise {result.errors}\nfloat: normwise {result.norm_errors}")
    # loose pins (about 10x the measured values; the report gives them): the leg
    # compressions z0 + u - z_i cancel, and stiff legs (k l / I ~ 8e3 s^-2) amplify
    # their float rounding in the angular accelerations
    assert 0 < result.max_error < 1e-2
    assert max(result.norm_errors.values()) < 5e-4
    assert result.errors["control"] < 1e-5 and result.errors["guards"] < 1e-5
    assert result.mode_select_mismatches <= 10  # domain boundaries move by float rounding
    assert result.next_mismatches == 0


def test_closed_loop_example_reproduces_python_apex_heights(ours):
    hopper, export = ours
    result = compare_closed_loop(hopper, export, height=2.0, theta0=0.3, phi0=0.1, t_end=4.0)
    print(f"\nC apex {result.c_apex}\nPy apex {result.py_apex}")
    assert result.c_status == result.py_status == "completed"
    assert result.c_events == result.py_events
    assert len(result.py_apex) >= 2
    assert result.max_apex_error <= 1e-12  # the same engine C on both sides


def test_paper_law_stops_zeno_in_c_as_in_python(tmp_path):
    hopper = build_hopper(controller=make_controller("paper"))
    export = export_hopper(hopper, tmp_path)
    result = compare_closed_loop(hopper, export, height=3.5, cflags=FAST)
    assert result.c_status == result.py_status == "zeno"
    assert result.c_events == result.py_events
    assert result.c_apex == result.py_apex == []


def test_a_wrong_dispatch_table_is_caught(ours, tmp_path):
    hopper, export = ours
    broken = tmp_path / "broken"
    shutil.copytree(export.out, broken)
    source = broken / f"{export.prefix}.c"
    text = source.read_text()
    a, b = f"{export.prefix}_control_m5", f"{export.prefix}_control_m6"
    assert text.count(a + ",") == 1
    source.write_text(text.replace(a + ",", "@,").replace(b + ",", a + ",").replace("@,", b + ","))
    moved = replace(export, out=broken)
    result = compare_blocks(hopper, moved, n=2000, seed=3)
    assert result.errors["control"] > 1e-3
    assert result.errors["flow"] == 0.0


def test_example_prints_the_python_command_and_rejects_bad_parameters(ours):
    _, export = ours
    text = run_example(export, "--t-end", "0.2")
    status, apex, events = parse_example(text)
    assert status == "completed" and apex == [] and events == 0
    assert f"compare: symhop simulate --controller {DEFAULT_CONTROLLER}" in text
    proc = subprocess.run([str(export.out / export.example), "--param", "M=-1"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "parameter 'M' = -1 is outside its accepted range (0, inf]" in proc.stderr
    proc = subprocess.run([str(export.out / export.example), "--param", "mass=1"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "unknown parameter 'mass'" in proc.stderr


@pytest.mark.parametrize("argv,match", [
    (["--rtol", "0"], "--rtol must be in [1e-15, 0.1], got 0"),
    (["--atol", "1e300"], "--atol must be in [1e-300, 1], got 1e300"),
    (["--step", "0"], "--step must be > 0 [s], got 0"),
    (["--step", "1e-300"], "--step must be in [5e-07, 5] s for --t-end 5"),
    (["--t-end", "1", "--step", "2"], "--step must be in [1e-07, 1] s for --t-end 1"),
])
def test_example_refuses_the_settings_symhop_simulate_refuses(ours, argv, match):
    _, export = ours
    proc = subprocess.run([str(export.out / export.example), *argv], capture_output=True,
                          text=True)
    assert proc.returncode == 2 and proc.stdout == "" and match in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_silence_unused_casts_only_the_unused_parameters():
    source = ("static int f(const double** arg, double** res, int* iw, double* w, int mem) {\n"
              "  res[0][0] = arg[0][0];\n  return 0;\n}\n"
              "void g(void) {\n}\n")
    out = silence_unused(source)
    assert "  (void)iw; (void)w; (void)mem;\n" in out
    assert "(void)arg" not in out and "(void)res" not in out
    assert out.count("(void)") == source.count("(void)") + 3


@pytest.mark.parametrize("check,value,match", [
    (check_prefix, "1hopper", "prefix must be a C identifier"),
    (check_prefix, "hopper-x", "prefix must be a C identifier"),
    (check_prefix, "sh", "collides with the export's own files"),
    (check_prefix, "sh_engine", "collides with the export's own files"),
    (check_prefix, "casadi_f0", "collides with the export's own files"),
    (check_prefix, "main", "collides with the export's own files"),
    (check_precision, "half", "precision must be one of double, float"),
])
def test_bad_names_are_rejected(check, value, match):
    with pytest.raises(ValueError, match=match):
        check(value)


def test_cli_writes_the_folder_and_says_how_to_run_it(tmp_path, capsys):
    code = main(["codegen", "--controller", "none", "--out", str(tmp_path / "c")])
    out, _ = capsys.readouterr()
    assert code == 0
    assert f"make -C {tmp_path / 'c'} && {tmp_path / 'c'}/closed_loop" in out
    names = {p.name for p in (tmp_path / "c").iterdir()}
    assert {"Makefile", "main.c", "hopper_none_small.h", "hopper_none_small.c",
            "hopper_none_small_control.c", "hopper_none_small_engine.c",
            "sh_engine.c", "sh_engine.h", "sh_tableau.h"} <= names
    table = (tmp_path / "c" / "hopper_none_small.c").read_text()
    assert np.all([f"hopper_none_small_control_m{i}" in table for i in range(16)])


def test_cli_bad_prefix_is_one_line_exit_2(tmp_path, capsys):
    code = main(["codegen", "--prefix", "9x", "--out", str(tmp_path)])
    _, err = capsys.readouterr()
    assert code == 2 and "prefix must be a C identifier" in err


def test_the_manifest_lists_every_written_file_and_what_make_builds(ours):
    from symhop.codegen.folder import owned_files

    _, export = ours
    owned = owned_files(export.out)
    assert owned is not None
    assert {p.name for p in export.files} <= owned
    harness = {"check.c", "check"}  # the cross-check's own program, not the export's
    built = {p.name for p in export.out.iterdir()} - {p.name for p in export.files} - harness
    assert built and built <= owned  # objects and the example binary of `make`
    assert export.example in owned and "main.o" in owned


def _c_mode_select(export, system, x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``P_mode_select`` of the C export for each row of ``x`` at parameters ``p``."""
    from symhop.codegen import c_harness
    from symhop.codegen.crosscheck import _harness
    from symhop.codegen.tables import labels_of

    exe = _harness(export, "check", c_harness.CHECK)
    n = len(x)
    records = np.zeros(n, dtype=[("m", "<i4"), ("x", "<f8", system.nx), ("u", "<f8", system.nu)])
    records["x"] = x
    proc = subprocess.run([str(exe)], input=np.int32(n).tobytes() + p.astype(float).tobytes()
                          + records.tobytes(), capture_output=True)
    assert proc.returncode == 0
    data = np.frombuffer(proc.stdout, dtype="<f8")
    per = (data.size - len(system.modes) * len(labels_of(system))) // n
    return data[:n * per].reshape(n, per)[:, per - 2].astype(int)  # "extra": select, bag


def test_mode_select_fast_path_refuses_non_finite_and_huge_inputs(ours):
    """Hostile inputs: a NaN state, an infinite u_max or gain, and a finite but huge
    case where rounding ate the u_eps margin; the fast path must not return a mode
    whose domain fails (the scan returns -1 for all of them)."""
    from symhop.codegen.crosscheck import _python_select

    hopper, export = ours
    system = hopper.system
    names = list(system.param_names)
    base = system.params.copy()
    x = np.array([[np.nan, 0.0, 0.0, 0.0, 0.0, 0.0], [0.45, np.nan, 0.0, 0.0, 0.0, 0.0],
                  [0.45, 0.0, 0.0, np.nan, 0.0, 0.0]])
    assert (_c_mode_select(export, system, x, base) == -1).all()
    for name in ("u_max", "K_E"):
        p = base.copy()
        p[names.index(name)] = np.inf
        got = _c_mode_select(export, system, np.array([[0.45, 0.0, 0.0, 0.0, 0.0, 0.0]]), p)
        assert got[0] == _python_select(hopper, np.array([[0.45, 0, 0, 0, 0, 0.0]]), p)[0]
    p = base.copy()
    for name, value in (("z0", 6.0857), ("u_max", 1.73e19), ("u_eps", 1.0009e-12)):
        p[names.index(name)] = value
    huge = np.array([[-1.79e10, 0.0, 0.0, 0.0, 1.73e21, -1.73e21]])
    assert _c_mode_select(export, system, huge, p)[0] == _python_select(hopper, huge, p)[0]
