"""``--rtol``/``--atol``: one definition for every command that runs the adaptive engine
(symhop/cli/tolerances.py): the same help, the same range, the same refusal."""

from __future__ import annotations

import pytest
from hostile_helpers import one_line_exit_2

from symhop.cli import build_parser

#: the commands that run the adaptive engine, as words before their options
COMMANDS = (("simulate",), ("sweep", "basin"))


def _action(words: tuple[str, ...], option: str):
    parser = build_parser(only=words[0])
    for word in words:
        sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
        parser = sub.choices[word]
    return next(a for a in parser._actions if option in a.option_strings)


@pytest.mark.parametrize("option", ["--rtol", "--atol"])
def test_every_engine_command_defines_the_tolerance_the_same_way(option):
    first, *others = (_action(words, option) for words in COMMANDS)
    assert "error target of each adaptive step, in [" in first.help
    for other in others:
        assert (other.help, other.type, other.default) == (first.help, first.type, None)


@pytest.mark.parametrize("words", COMMANDS, ids=" ".join)
@pytest.mark.parametrize("argv,match", [
    (["--rtol", "0"], "argument --rtol: must be in [1e-15, 0.1], got 0"),
    (["--atol", "1e300"], "argument --atol: must be in [1e-300, 1], got 1e300"),
])
def test_every_engine_command_refuses_a_tolerance_out_of_range(capsys, words, argv, match):
    err = one_line_exit_2(capsys, *words, *argv)
    assert match in err and err.startswith(f"symhop {' '.join(words)}: error: ")


@pytest.fixture
def fixed_step_model(tmp_path):
    path = tmp_path / "fixed.py"
    path.write_text("import dataclasses\n\nfrom symhop.models.registry import load_model\n\n\n"
                    "def build(**kw):\n"
                    "    return dataclasses.replace(load_model('hopper'), step=0.001)\n")
    return f"{path}:build"


@pytest.mark.parametrize("words", COMMANDS, ids=" ".join)
@pytest.mark.parametrize("option", ["--rtol", "--atol"])
def test_every_engine_command_refuses_a_tolerance_for_a_fixed_step_model(
        capsys, fixed_step_model, words, option):
    err = one_line_exit_2(capsys, *words, "--model", fixed_step_model, option, "1e-9")
    assert err.endswith(f"error: {option} sets the adaptive engine's error target, but model "
                        "'hopper' runs with its own fixed step 0.001 s (no error control): "
                        "drop one of them\n")


def test_simulate_refuses_a_tolerance_with_a_fixed_step(capsys):
    err = one_line_exit_2(capsys, "simulate", "--step", "0.01", "--rtol", "1e-6")
    assert "--rtol sets the adaptive engine's error target, but --step gives a fixed step" in err
