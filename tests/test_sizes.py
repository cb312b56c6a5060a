"""Modules stay short enough to read in one sitting, functions short enough to hold in
the head: no module over 400 lines, no function over 80 (docstring included), in the
packages, the benchmarks and the tests (read from the source with ``ast``).

Generated code is not Python here (the C export is written at run time), so nothing is
skipped as generated.  :data:`EXEMPT` names only the modules that are
still being split; an entry that is no longer too long fails the test, so the list
shrinks as the work lands.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("symhop", "certify", "bench", "tests")
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80

#: "path" (a module) or "path::function" -> why it is still allowed
EXEMPT: dict[str, str] = {
}


def offenders(root: Path = ROOT) -> dict[str, int]:
    """``{"path": lines}`` of every module and ``{"path::name": lines}`` of every
    function (methods too) over the limits."""
    found: dict[str, int] = {}
    for folder in FOLDERS:
        for path in sorted((root / folder).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            text = path.read_text(encoding="utf-8")
            if len(text.splitlines()) > MAX_MODULE_LINES:
                found[rel] = len(text.splitlines())
            for node in ast.walk(ast.parse(text, rel)):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    n = (node.end_lineno or node.lineno) - node.lineno + 1
                    if n > MAX_FUNCTION_LINES:
                        found[f"{rel}::{node.name}"] = n
    return found


def test_no_module_or_function_is_over_the_limits():
    over = {k: n for k, n in offenders().items() if k not in EXEMPT}
    assert not over, "too long (lines): " + ", ".join(f"{k} ({n})" for k, n in over.items())


def test_every_exemption_is_still_needed():
    found = offenders()
    stale = [k for k in EXEMPT if k not in found]
    assert not stale, f"no longer too long, remove from EXEMPT: {', '.join(stale)}"


def test_the_checker_finds_a_long_function_and_a_long_module(tmp_path):
    (tmp_path / "symhop").mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    (tmp_path / "symhop" / "long.py").write_text(
        "def f():\n" + body + "\n" + "\n" * MAX_MODULE_LINES)
    assert offenders(tmp_path) == {"symhop/long.py": MAX_MODULE_LINES + MAX_FUNCTION_LINES + 1,
                                   "symhop/long.py::f": MAX_FUNCTION_LINES + 1}
