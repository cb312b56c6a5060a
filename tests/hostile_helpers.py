"""Helpers of the hostile-input tests (``tests/test_hostile*.py``)."""

from __future__ import annotations

from cli_run import run


def one_line_exit_2(capsys, *argv: str) -> str:
    try:
        code, _, err = run(capsys, *argv)
    except SystemExit as exc:  # argparse's own refusals
        code, err = int(exc.code or 0), capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert ".tmp-" not in err
    return err


class Terminal:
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
