"""Import hygiene of live_bt and the shipped plugins, read from the sources with ``ast`` (nothing is imported).

Imports belong at module top; one inside a function must say why (an optional heavy dependency such as
rclpy or matplotlib) in a comment on its line or the line before; the imports right below a commented one
share its comment. And no module may reach itself through top-level imports: a cycle means the shared
piece belongs in a module both sides can import.
"""

from __future__ import annotations

import ast
import io
import tokenize
from pathlib import Path

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
PACKAGES = [ROOT / "live_bt", *sorted(ROOT.glob("plugins/*/live_bt_*"))]


def _sources() -> dict[str, Path]:
    """Dotted module name -> file, for every module of live_bt and the plugin packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted(pkg.rglob("*.py")):
            parts = list(path.relative_to(pkg.parent).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _sources()


def _comment_lines(text: str) -> set[int]:
    tokens = tokenize.generate_tokens(io.StringIO(text).readline)
    return {tok.start[0] for tok in tokens if tok.type == tokenize.COMMENT}


def _nested_imports(tree: ast.Module) -> list[ast.Import | ast.ImportFrom]:
    """Import statements inside a function or class body (at any depth), in line order."""
    found: list[ast.Import | ast.ImportFrom] = []
    todo: list[tuple[ast.AST, bool]] = [(tree, False)]
    while todo:
        node, nested = todo.pop()
        if nested and isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        inner = nested or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
        todo += [(child, inner) for child in ast.iter_child_nodes(node)]
    return sorted(found, key=lambda n: n.lineno)


def uncommented_nested_imports(text: str) -> list[int]:
    """Lines of nested imports with no comment on their lines or the line before (and not right below one that has)."""
    nested = _nested_imports(ast.parse(text))
    if not nested:
        return []
    comments = _comment_lines(text)
    bad, excused_end = [], -1
    for node in nested:
        lines = set(range(node.lineno - 1, node.end_lineno + 1))
        if lines & comments or node.lineno == excused_end + 1:
            excused_end = node.end_lineno
        else:
            bad.append(node.lineno)
    return bad


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _top_level_imports(body: list[ast.stmt]) -> list[ast.Import | ast.ImportFrom]:
    """Imports that run when the module is imported: module level, in if/try blocks, not under TYPE_CHECKING."""
    out: list[ast.Import | ast.ImportFrom] = []
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.append(node)
        elif isinstance(node, ast.If):
            out += _top_level_imports(node.orelse if _is_type_checking(node.test) else node.body + node.orelse)
        elif isinstance(node, ast.Try):
            out += _top_level_imports(node.body + [s for h in node.handlers for s in h.body]
                                      + node.orelse + node.finalbody)
    return out


def _imported(module: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The dotted names an import statement in ``module`` names (the module and, for ``from``, its members)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
    if node.level:
        base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
        target = f"{base}.{node.module}" if node.module else base
    else:
        target = node.module or ""
    return [target] + [f"{target}.{a.name}" for a in node.names]


def import_graph() -> dict[str, set[str]]:
    """Module -> the first-party modules its top-level imports execute (packages on the way included).

    Importing ``a.b.c`` runs ``a`` and ``a.b`` first; those that contain the importing module are already
    being imported, so only the named target itself counts for them.
    """
    graph: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        deps: set[str] = set()
        for node in _top_level_imports(ast.parse(path.read_text(encoding="utf-8")).body):
            for name in _imported(module, node):
                parts = name.split(".")
                for i in range(1, len(parts) + 1):
                    dep = ".".join(parts[:i])
                    own_package = (module + ".").startswith(dep + ".")
                    if dep in MODULES and dep != module and (dep == name or not own_package):
                        deps.add(dep)
        graph[module] = deps
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_imports_inside_functions_say_why():
    bad = [f"{path.relative_to(ROOT)}:{line}" for path in MODULES.values()
           for line in uncommented_nested_imports(path.read_text(encoding="utf-8"))]
    assert not bad, ("imports inside functions belong at module top; an optional heavy dependency stays inside "
                     "with a comment saying why:\n  " + "\n  ".join(bad))


def test_no_import_cycles():
    graph = import_graph()
    found = cycles(graph)
    detail = ["  " + ", ".join(c) + "\n    " + "\n    ".join(f"{m} -> {sorted(graph[m] & set(c))}" for m in c)
              for c in found]
    assert not found, "import cycles among first-party modules:\n" + "\n".join(detail)


def test_the_checks_catch_what_they_look_for():
    text = ("import os\n\n"
            "def f():\n    import json\n    return json\n\n"
            "def g():\n    # optional, heavy\n    import numpy\n    import scipy\n\n    import yaml\n"
            "    import ast  # stdlib, but commented\n")
    assert uncommented_nested_imports(text) == [4, 12]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    graph = import_graph()
    assert "live_bt.errors" in graph["live_bt.located"]
    assert "live_bt.world" in graph["live_bt.mission.loader"]  # the package of world.loader runs first
