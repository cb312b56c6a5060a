"""``symhop report``: regenerate ``reports/`` deterministically, whole or not at all.

The report is a list of sections; each is a module of this package with
``ORDER: int`` and ``build(out_dir: Path, progress) -> Section``; the modules are
discovered (adding a section is adding a file) and read in ``ORDER``.

Layout of the output folder: each section's full text is its own page
``<name>.md`` (long tables live there); ``README.md`` opens with the findings table
of every section (the paper's claims, their verdicts, a link to the evidence) and
then gives each section's summary in a few lines; ``index.json`` keeps the title,
summary, findings and files of every section, so ``--only`` rebuilds some sections
and keeps the others.

Sections and models (``symhop report --model M``): a section that runs on any model
defines ``build_model(out_dir, progress, spec) -> Section`` as well, and may define
``check_model(spec)``, raising for a model it cannot read (:mod:`.any_model`); its page
for model ``M`` is ``<name>-M.md``, next to the hopper's.  A section without it is about
the paper's hopper (or, with ``SCOPE``, says what else it is about) and refuses another
model in one line before anything is built.

The folder is built in a temporary sibling and renamed into place
(:func:`symhop.io.staged_directory`): an interrupted or failed run leaves the
previous report intact, and a rerun writes a complete one.
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import re
import shutil
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Callable

from ..io import staged_directory, write_text

if TYPE_CHECKING:
    from ..models.spec import ModelSpec

INDEX = "index.json"
#: what a section without ``build_model`` (and without its own ``SCOPE``) is about
HOPPER_ONLY = "hopper-specific (about the paper's hopper)"

__all__ = ["HOPPER_ONLY", "Finding", "Progress", "Section", "build_report", "model_sections",
           "read_index", "section_names", "table_problems"]


def section_names() -> tuple[str, ...]:
    """The section modules of this package, in reading order."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "build"):
            found.append((getattr(module, "ORDER", 100), info.name))
    return tuple(name for _, name in sorted(found))


@dataclass(frozen=True)
class Finding:
    """One row of the README's findings table.

    ``claim``: what the paper (or this project) claims, in a few words; ``verdict``:
    what the section found (``refuted``, ``holds``, ``not reproduced``, a figure...);
    ``evidence``: a link target inside ``reports/`` (``page.md#anchor`` or a file).
    """

    claim: str
    verdict: str
    evidence: str


@dataclass
class Section:
    """One report section: its title, its page (markdown), the files it wrote (relative),
    its summary for the README and its findings."""

    title: str
    markdown: str  # the full page, reports/<name>.md
    files: list[str] = field(default_factory=list)
    summary: str = ""  # a few lines for README.md, with the key figure
    findings: tuple[Finding, ...] = ()


Progress = Callable[[str], None]


def table_problems(markdown: str) -> list[str]:
    """Markdown table rows whose cell count differs from their header's (a stray ``|``)."""
    out, header = [], None
    for number, line in enumerate(markdown.splitlines(), 1):
        if not line.startswith("|"):
            header = None
            continue
        cells = len(re.findall(r"(?<!\\)\|", line))
        if header is None:
            header = cells
        elif cells != header:
            out.append(f"table row {number} has {cells - 1} cells, its header {header - 1}: "
                       f"{line[:60]}...")
    return out


def _stderr_progress(message: str) -> None:
    print(f"[report] {message}", file=sys.stderr, flush=True)


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"{__name__}.{name}")


def _copy_into(src: Path, dst: Path) -> None:
    """Copy the old report into the staging folder (kept for the sections not rebuilt)."""
    for entry in src.iterdir():
        if entry.is_dir():
            shutil.copytree(entry, dst / entry.name, symlinks=True)
        else:
            shutil.copy2(entry, dst / entry.name)


def read_index(out: Path) -> dict[str, dict]:
    """The sections recorded in ``out/index.json`` (empty if there is none)."""
    path = out / INDEX
    if not path.is_file():
        return {}
    return dict(json.loads(path.read_text())["sections"])


def model_sections(load: Callable[[str], ModuleType] = _load) -> tuple[str, ...]:
    """The sections that run on any model (they define ``build_model``)."""
    return tuple(n for n in section_names() if hasattr(load(n), "build_model"))


def _check_model(names: tuple[str, ...], spec: ModelSpec,
                 load: Callable[[str], ModuleType]) -> None:
    """A one-line ``ValueError`` for the first of ``names`` that cannot run on ``spec``."""
    for name in names:
        module = load(name)
        if not hasattr(module, "build_model"):
            raise ValueError(f"section {name!r} is {getattr(module, 'SCOPE', HOPPER_ONLY)}: "
                             f"it does not run on --model {spec.name}; the sections that "
                             f"do: {', '.join(model_sections(load))}")
        if hasattr(module, "check_model"):  # e.g. certificates: a polynomial model only
            module.check_model(spec)


def build_report(out_dir: str | os.PathLike[str] = "reports",
                 sections: tuple[str, ...] | None = None,
                 progress: Progress = _stderr_progress,
                 load: Callable[[str], ModuleType] = _load,
                 spec: ModelSpec | None = None) -> Path:
    """Build ``sections`` (default: all) into ``out_dir``; returns its ``README.md``.

    With a subset, the other sections of the existing report are kept as they are.
    ``load`` imports a section module by name (tests pass small fake sections).
    ``spec``: build the sections for this model instead of the hopper (default: every
    section that runs on any model), each under the key ``<name>-<model>``.
    """
    from .readme import readme

    everything = sections is None and spec is None
    names = (section_names() if spec is None else model_sections(load)) if sections is None \
        else sections
    if spec is not None and sections is None:  # all that apply: skip, and say, the rest
        kept = []
        for name in names:
            try:
                _check_model((name,), spec, load)
                kept.append(name)
            except ValueError as exc:
                progress(f"section {name} skipped: {exc}")
        names = tuple(kept)
    if spec is not None:
        _check_model(names, spec, load)  # before the slow part
    out = Path(out_dir)
    with staged_directory(out, overwrite=True) as stage:
        index: dict[str, dict] = {}
        if not everything and out.is_dir():
            _copy_into(out, stage)
            index = read_index(out)
        for i, name in enumerate(names, 1):
            progress(f"({i}/{len(names)}) {name} ...")
            start = time.perf_counter()
            module = load(name)
            section: Section = (module.build(stage, progress) if spec is None else
                                module.build_model(stage, progress, spec))
            progress(f"({i}/{len(names)}) {name} done in {time.perf_counter() - start:.1f} s")
            if spec is not None:
                name = f"{name}-{spec.name}"
            for problem in table_problems(section.markdown):
                progress(f"WARNING in section {name}: {problem}")
            write_text(stage / f"{name}.md",
                       f"# {section.title}\n\n{section.markdown.strip()}\n\n"
                       "[Back to the report](README.md)\n")
            record = {"order": getattr(module, "ORDER", 100), **asdict(section)}
            if spec is not None:  # the README says which model each section is about
                record["model"] = spec.name
                record["model_description"] = spec.description
            page = record.pop("markdown")
            if not section.summary:  # shown whole in the README until it has a summary
                record["page"] = page
            index[name] = record
        ordered = dict(sorted(index.items(), key=lambda kv: (kv[1]["order"], kv[0])))
        write_text(stage / INDEX, json.dumps({"sections": ordered}, indent=1) + "\n")
        write_text(stage / "README.md", readme(ordered))
    return out / "README.md"
