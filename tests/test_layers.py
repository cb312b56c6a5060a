"""The layers point down and the import graph has no cycle (read from the source, not run).

Layers, lowest first (docs/architecture.md draws them):

0. core: the hybrid-system data, the supervisor, the engine and simulator, file I/O,
   the verdict vocabulary;
1. models: the hopper, the model zoo, the small examples, and what is built from a
   model alone (its C export, its figures);
2. checks: ``certify/`` and the paper's experiments (``symhop.experiments`` judges the
   paper's figures against the model);
3. application: the command line and the report (they may import everything, but the
   report does not import the command line).

A module imports only modules of its own layer or below, also inside functions (a lazy
import is still a dependency).  Every module must be given a layer here, so a new
module is placed on purpose.

The checks know hybrid systems, not one model: no module of ``certify/`` imports
``symhop.hopper`` or names the hopper in its code (an identifier, an imported name, a
string that is not a docstring); what a check needs of a model comes through the model
protocol in ``symhop/models/``.  Docstrings and comments may name it as an example.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("symhop", "certify")

CORE, MODELS, CHECKS, APPLICATION = 0, 1, 2, 3
NAMES = {CORE: "core", MODELS: "models", CHECKS: "checks", APPLICATION: "application"}

# the longest matching prefix decides
LAYERS: dict[str, int] = {
    "symhop": CORE,  # the package itself: re-exports the core (hybrid, devs, simulate)
    "symhop.hybrid": CORE,
    "symhop.devs": CORE,
    "symhop.simulate": CORE,
    "symhop.kernel": CORE,
    "symhop.engine": CORE,
    "symhop.io": CORE,
    "symhop.verdict": CORE,
    "symhop.validate": CORE,
    "symhop.reference": CORE,
    "symhop.hopper": MODELS,
    "symhop.models": MODELS,
    "symhop.examples": MODELS,  # small example systems; the bouncing ball is the zoo's
    "symhop.codegen": MODELS,
    "symhop.plots": MODELS,
    "certify": CHECKS,
    "symhop.experiments": CHECKS,
    "symhop.cli": APPLICATION,
    "symhop.report": APPLICATION,
}
# imports that the layer order allows but the design does not (same layer)
FORBIDDEN: tuple[tuple[str, str], ...] = (
    ("symhop.report", "symhop.cli"),  # a report section calls the library, not a command
)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


MODULES = _modules()


def _target(name: str) -> str | None:
    """The module of ours that ``import name`` loads (``a.b.func`` -> ``a.b``)."""
    while name not in MODULES:
        if "." not in name:
            return None
        name = name.rsplit(".", 1)[0]
    return name


def _imports(module: str, source: str, is_package: bool,
             typing: bool = False) -> list[tuple[str, bool]]:
    """(imported module, at module level) for every import of ours in ``source``, the
    text of ``module``; imports under ``if TYPE_CHECKING:`` are left out (never run)
    unless ``typing``."""
    tree = ast.parse(source, module)
    typing_only: set[int] = set()
    for node in ast.walk(tree):
        if not typing and isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    top = {id(n) for n in tree.body}
    package = module if is_package else module.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(up + ([node.module] if node.module else []))
            names = [f"{base}.{a.name}" for a in node.names]
        for name in names:
            target = _target(name)
            if target is not None and target != module:
                found.append((target, id(node) in top))
    return found


GRAPH = {m: _imports(m, p.read_text(), p.name == "__init__.py") for m, p in MODULES.items()}


def layer_of(module: str) -> int | None:
    best = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len,
               default=None)
    return None if best is None else LAYERS[best]


def test_every_module_has_a_layer():
    assert not [m for m in MODULES if layer_of(m) is None], "add them to LAYERS"


@pytest.mark.parametrize("layer", [CORE, MODELS, CHECKS, APPLICATION], ids=NAMES.get)
def test_a_layer_imports_only_its_own_and_lower_layers(layer):
    upward = sorted(f"{m} ({NAMES[layer]}) imports {t} ({NAMES[layer_of(t)]})"
                    for m, deps in GRAPH.items() if layer_of(m) == layer
                    for t, _ in deps if (layer_of(t) or 0) > layer)
    assert not upward, "\n".join(upward)


def test_the_report_does_not_import_the_command_line():
    bad = sorted(f"{m} imports {t}" for m, deps in GRAPH.items() for t, _ in deps
                 for low, high in FORBIDDEN
                 if (m == low or m.startswith(low + ".")) and (t == high
                                                               or t.startswith(high + ".")))
    assert not bad, "\n".join(bad)


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_has_no_cycle_not_even_through_lazy_imports():
    edges: dict[str, set[str]] = defaultdict(set)
    for m, deps in GRAPH.items():
        edges[m].update(t for t, _ in deps)
    cycles = _cycles(edges)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_models_and_checks_have_no_cycle_not_even_through_type_annotations():
    """A module pair that needs each other only for a type hint is still one design
    unit cut in two: the model layer and the checks have none (the shared piece lives
    in a module both import)."""
    edges: dict[str, set[str]] = defaultdict(set)
    for m, p in MODULES.items():
        if m.startswith(("symhop.models", "certify")):
            edges[m].update(t for t, _ in _imports(m, p.read_text(), p.name == "__init__.py",
                                                   typing=True)
                            if t.startswith(("symhop.models", "certify")))
    cycles = _cycles(edges)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles(defaultdict(set, {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}})) \
        == [["a", "b", "c"]]


def test_the_import_reader_resolves_relative_lazy_and_typing_only_imports():
    source = """
from typing import TYPE_CHECKING
from . import model
from ..io import write_text
import symhop.hybrid as h
if TYPE_CHECKING:
    from symhop.cli import main
def f():
    from .analysis import apexes
"""
    found = _imports("symhop.hopper.system", source, is_package=False)
    assert sorted(found) == [("symhop.hopper.analysis", False), ("symhop.hopper.model", True),
                             ("symhop.hybrid", True), ("symhop.io", True)]
    typed = _imports("symhop.hopper.system", source, is_package=False, typing=True)
    assert sorted(set(typed) - set(found)) == [("symhop.cli", False)]


# -- the checks name no model ---------------------------------------------------------

MODEL = "hopper"
#: modules of certify/ that still name the hopper in code, each with why (the list only
#: shrinks: a module that no longer needs its entry fails the test below)
KNOWN_MODEL_NAMES: dict[str, str] = {}


def _docstring_ids(tree: ast.AST) -> set[int]:
    """The string constants that are docstrings (of a module, class or function) or bare
    string statements (attribute docstrings)."""
    return {id(node.value) for node in ast.walk(tree)
            if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str)}


def model_names_in_code(source: str, name: str = MODEL) -> list[tuple[int, str]]:
    """``(line, text)`` of every identifier, attribute, imported module or name, argument
    and non-docstring string constant of ``source`` that contains ``name`` (any case);
    comments are not code and are not read."""
    tree = ast.parse(source)
    docs = _docstring_ids(tree)
    found = []
    for node in ast.walk(tree):
        texts: list[str] = []
        if isinstance(node, ast.Name):
            texts = [node.id]
        elif isinstance(node, ast.Attribute):
            texts = [node.attr]
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            texts = [node.name]
        elif isinstance(node, ast.arg):
            texts = [node.arg]
        elif isinstance(node, ast.alias):
            texts = [node.name, node.asname or ""]
        elif isinstance(node, ast.ImportFrom):
            texts = [node.module or ""]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docs:
            texts = [node.value]
        found += [(getattr(node, "lineno", 0), t) for t in texts if name in t.lower()]
    return sorted(found)


CHECKS_NAMING_THE_MODEL = {m: model_names_in_code(p.read_text()) for m, p in MODULES.items()
                           if m == "certify" or m.startswith("certify.")}


def test_no_check_imports_the_hopper():
    bad = sorted(f"{m} imports {t}" for m, deps in GRAPH.items()
                 if (m == "certify" or m.startswith("certify.")) and m not in KNOWN_MODEL_NAMES
                 for t, _ in deps if t == "symhop.hopper" or t.startswith("symhop.hopper."))
    assert not bad, "the model layer supplies it (symhop/models/):\n" + "\n".join(bad)


def test_no_check_names_the_hopper_in_its_code():
    bad = sorted(f"{m}:{line}: {text[:60]!r}" for m, hits in CHECKS_NAMING_THE_MODEL.items()
                 if m not in KNOWN_MODEL_NAMES for line, text in hits)
    assert not bad, ("a check names the hopper; supply what it needs through the model "
                     "protocol (symhop/models/):\n" + "\n".join(bad))


def test_the_known_exceptions_still_need_their_entry():
    stale = sorted(m for m in KNOWN_MODEL_NAMES if not CHECKS_NAMING_THE_MODEL.get(m))
    assert not stale, f"remove from KNOWN_MODEL_NAMES: {stale}"


def test_the_model_name_reader_skips_docstrings_and_comments():
    source = '''"""The hopper, as an example."""
import symhop.hopper.model as m  # the hopper
from symhop.models import hopper_claims
class A:
    """A hopper's."""
    kind = "hopper-region"
    def f(self, hopper_x):
        return m.HopperModel
'''
    found = model_names_in_code(source)
    assert [t for _, t in found] == ["symhop.hopper.model", "hopper_claims", "hopper-region",
                                     "hopper_x", "HopperModel"]
    assert model_names_in_code('"""hopper"""\n# hopper\nx = 1\n') == []
