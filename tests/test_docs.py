"""The docs stay readable and true to the code: short pages, no talk of how the project
was made, links that resolve, and every ``symhop`` option they show exists."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted([ROOT / "README.md", *(ROOT / "docs").rglob("*.md")])
MAX_LINES = 300  # a page longer than this is split (a guide, a reference, a design note)

# The product speaks of itself: no "session N" nor "issue N", nor who ran what. (Written
# so that this file does not match the pattern it enforces: git grep runs it too.)
HISTORY = re.compile(r"sessions? [0-9]|issue [0-9]+|[(]issue|engine" r"ers|found by rev" r"iew",
                     re.I)
REPORT_GENERATOR = sorted((ROOT / "symhop" / "report").glob("*.py"))


def _name(path: Path) -> str:
    return str(path.relative_to(ROOT))


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_no_page_is_longer_than_a_reader_reads(page):
    lines = len(page.read_text().splitlines())
    assert lines <= MAX_LINES, f"{_name(page)} has {lines} lines (at most {MAX_LINES}): split it"


MAX_PARAGRAPH = 10  # lines of prose between blank lines; a longer one is broken up


def _paragraphs(text: str) -> list[tuple[int, int]]:
    """``(first line, length)`` of each prose paragraph: not code, a table, a list or a
    heading."""
    out, start, length, fenced = [], 0, 0, False
    for number, line in enumerate([*text.splitlines(), ""], 1):
        if line.lstrip().startswith("```"):
            fenced, length = not fenced, 0
            continue
        # indented lines continue a list item or are code; markers open a table, a
        # heading, a quote, a list item
        prose = (not fenced and line.strip() != "" and not line[0].isspace()
                 and not re.match(r"\||([#>*-]|[0-9]+\.) ", line + " "))
        if prose:
            start, length = (number, 0) if length == 0 else (start, length)
            length += 1
            continue
        if length:
            out.append((start, length))
        length = 0
    return out


def test_paragraphs_are_counted_as_a_reader_sees_them():
    text = "# Title\n\n" + "prose\n" * 3 + "- a list item\n  continued\n\n" + (
        "| a |\n|---|\n\n```\n" + "code\n" * 20 + "```\n\n" + "more prose\n" * 12)
    assert _paragraphs(text) == [(3, 3), (35, 12)]


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_no_paragraph_runs_on(page):
    long = [f"line {first}: {n} lines" for first, n in _paragraphs(page.read_text())
            if n > MAX_PARAGRAPH]
    assert not long, f"{_name(page)}: paragraphs over {MAX_PARAGRAPH} lines: {long}"


@pytest.mark.parametrize("path", PAGES + REPORT_GENERATOR, ids=_name)
def test_no_history_talk_in_the_docs_or_the_report_generator(path):
    hits = [f"{_name(path)}:{n}: {line.strip()[:80]}"
            for n, line in enumerate(path.read_text().splitlines(), 1) if HISTORY.search(line)]
    assert not hits, "say what the software is, not how it was made:\n" + "\n".join(hits)


def test_the_history_pattern_catches_what_it_is_for():
    for text in ("Diagnosis (sess" "ion 4)", "sess" "ions 2 and 3", "the targets of iss" "ue 12",
                 "(iss" "ue, part 2)", "while other engine" "ers ran their jobs",
                 "found by rev" "iew: a NaN state"):
        assert HISTORY.search(text), text
    for text in ('scope="session"', "a known issue", "the engine's error target"):
        assert not HISTORY.search(text), text


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_every_relative_link_resolves(page):
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
        if target.startswith(("http://", "https://", "mailto:")):
            continue
        assert (page.parent / target).exists(), f"{_name(page)}: broken link {target}"


@pytest.mark.parametrize("page", PAGES, ids=_name)
def test_every_file_the_docs_name_exists(page):
    """A path in code quotes (``certify/sos/...``, ``tests/test_x.py::test_y``) is a
    file or folder of this repository: a module that moves takes its docs along."""
    quoted = re.findall(r"`((?:symhop|certify|tests|bench|docs)/[\w/.-]*?)/?(?:::\w+)?`",
                        page.read_text())
    missing = sorted({path for path in quoted if not (ROOT / path).exists()})
    assert not missing, f"{_name(page)} names files that do not exist: {missing}"


# -- the commands the docs show ----------------------------------------------------------

def _snippets(text: str) -> list[str]:
    """Code the page shows: lines of fenced and indented blocks, and inline code."""
    out, fenced = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
        elif fenced or line.startswith("    "):
            out.append(line)
        else:
            out += re.findall(r"`([^`]+)`", line)
    return out


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _options_of(commands: dict[str, argparse.ArgumentParser], words: list[str]
                ) -> tuple[str, set[str]] | None:
    """The command ``words`` start with and its option strings (None: not a command)."""
    if not words or words[0] not in commands:
        return None
    parser, name = commands[words[0]], words[0]
    nested = _subcommands(parser)
    if nested and len(words) > 1 and words[1] in nested:
        parser, name = nested[words[1]], f"{name} {words[1]}"
    return name, set(parser._option_string_actions)


def test_every_symhop_option_the_docs_show_exists():
    from symhop.cli import build_parser

    commands = _subcommands(build_parser())
    unknown = []
    for page in PAGES:
        for snippet in _snippets(page.read_text()):
            for m in re.finditer(r"(?:^|[\s(/])symhop ([a-z][^#;&|]*)", snippet):
                found = _options_of(commands, m.group(1).split())
                if found is None:
                    continue
                name, options = found
                for option in re.findall(r"(?<![\w-])(--[a-z][\w-]*)", m.group(1)):
                    if option not in options:
                        unknown.append(f"{_name(page)}: symhop {name} {option}")
    assert not unknown, "options the CLI does not have:\n" + "\n".join(sorted(set(unknown)))
