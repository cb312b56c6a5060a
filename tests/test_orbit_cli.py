"""The orbit and sweep commands: answers, exit codes, limits; and the layer rule of the
orbit checks (no hopper module)."""

import json

import pytest

from symhop.cli import main


def test_orbit_cli_json_reports_both_uncontrolled_answers(capsys):
    assert main(["orbit", "--controller", "none", "--json", "--no-fd"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["full"]["verdict"] == "fails" and data["full"]["stability"] == "unstable"
    assert max(data["full"]["multiplier_moduli"]) > 10
    vertical = data["subsystems"]["vertical"]
    assert vertical["verdict"] == "undecided"
    assert vertical["stability"] == "neutral"
    assert vertical["multiplier_moduli"][0] == pytest.approx(1.0, abs=1e-10)
    assert data["lyapunov"] is None


@pytest.mark.parametrize("argv,match", [
    (["sweep", "param", "--name", "k", "--values", "1:2"], "expected a,b,c or LO:HI:N"),
    (["sweep", "basin", "--n", "0"], "must be >= 1"),
])
def test_sweep_cli_bad_options(capsys, argv, match):
    with pytest.raises(SystemExit):
        main(argv)
    assert match in capsys.readouterr().err


def test_sweep_cli_plot_suffix_is_checked(capsys):
    assert main(["sweep", "basin", "--plot", "x.pdf"]) == 2
    assert "--plot must end in .png" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["orbit", "--controller", "paper"],  # the paper's law has no gait
    ["orbit", "--model", "rimless_wheel", "--param", "gamma=0.02"],  # no rolling gait
    ["sweep", "basin", "--controller", "paper", "--n", "3"],  # found before any cell runs
])
def test_no_cycle_is_an_answer_exit_1_with_one_line(capsys, argv):
    import time

    start = time.perf_counter()
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 1 and err == "" and out.count("\n") == 1 and out.startswith("NO CYCLE")
    assert time.perf_counter() - start < 60


@pytest.mark.parametrize("argv,match", [
    (["sweep", "param", "--name", "k", "--values", "0:1:100000000"],
     "at most 10000 values per sweep, got 100000000"),
    (["sweep", "basin", "--n", "100000"], "--n: at most 500 per axis"),
    (["sweep", "basin", "--model", "van_der_pol"], "defines no family of starting states"),
])
def test_sweep_sizes_are_limited_before_any_work(capsys, argv, match):
    import time

    start = time.perf_counter()
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own refusal
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and match in err and err.count("\n") == 1
    assert time.perf_counter() - start < 10


def test_the_orbit_checks_import_no_hopper_module():
    """What an orbit analysis needs of a model comes through the model protocol
    (symhop.models.spec): no module of certify/orbit imports the hopper's code."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "certify" / "orbit"
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            found += [f"{path.name}: {n}" for n in names
                      if n.startswith(("symhop.hopper", "symhop.models.hopper"))]
    assert found == []
