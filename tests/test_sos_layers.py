"""The SOS checks know hybrid systems, not the hopper: what they need of a model comes
through the model protocol (symhop/models/claims.py, symhop/models/lyapunov.py)."""

from __future__ import annotations

from test_layers import GRAPH, MODULES, _cycles


def _sos(module: str) -> bool:
    return module == "certify.sos" or module.startswith("certify.sos.")


def test_no_sos_module_imports_the_hopper():
    bad = sorted(f"{m} imports {t}" for m, deps in GRAPH.items() if _sos(m) for t, _ in deps
                 if t.startswith(("symhop.hopper", "symhop.models.hopper")))
    assert not bad, "\n".join(bad)


def test_no_sos_folder_holds_more_than_twelve_modules():
    folders: dict[str, int] = {}
    for m, path in MODULES.items():
        if _sos(m) and path.name != "__init__.py":
            folders[str(path.parent)] = folders.get(str(path.parent), 0) + 1
    assert folders and max(folders.values()) <= 12, folders


def test_every_sos_package_says_what_it_owns():
    for m, path in MODULES.items():
        if _sos(m) and path.name == "__init__.py":
            text = path.read_text()
            assert text.startswith('"""') and len(text.split('"""')[1]) > 120, m


def test_the_sos_imports_have_no_cycle_not_even_typing_only():
    import ast
    from collections import defaultdict

    from test_layers import _target

    edges: dict[str, set[str]] = defaultdict(set)
    for m, path in MODULES.items():
        if not _sos(m):
            continue
        package = m if path.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    base = ".".join(up + ([node.module] if node.module else []))
                for a in node.names:
                    t = _target(f"{base}.{a.name}")
                    if t is not None and t != m and _sos(t):
                        edges[m].add(t)
    assert not _cycles(edges)
