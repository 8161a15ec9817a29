"""The house plan of imports, read from the source with ``ast`` (nothing is imported).

Every import of every project module counts, at module level and inside functions alike (an
import inside a function dodges a cycle at run time but is still an arrow between modules):

* no cycle between the project's modules;
* a method package (sph, dem, grid, analytic) imports only scenes/ of the project, never another
  method and never comparisons/;
* scenes/ imports nothing of the project but itself.
"""

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
METHOD_PACKAGES = ("sph", "dem", "grid", "analytic")


def _packages() -> list[str]:
    """The project's top-level packages, as pyproject.toml ships them."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return sorted({p.split(".")[0] for p in meta["tool"]["setuptools"]["packages"]})


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the project's packages."""
    out = {}
    for pkg in _packages():
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules ``name`` imports (``from pkg import sub`` counts as ``pkg.sub`` when
    sub is a module, else as ``pkg``)."""
    is_package = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module
            targets = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in modules else stem for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in modules:  # ``import a.b.c`` of a project module, or a foreign one
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _top(name: str) -> str:
    return name.split(".")[0]


def test_the_graph_sees_every_package_and_the_arrows_it_must():
    graph = _graph()
    assert {_top(m) for m in graph} >= {"scenes", "comparisons", *METHOD_PACKAGES}
    assert "comparisons.arch" in graph["comparisons.gates"]  # a module-level import
    assert "comparisons.methods" in graph["comparisons.runner"]
    assert "scenes.methods" in graph["scenes.scene"]


def test_no_import_cycle_between_the_projects_modules():
    assert _cycles(_graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_a_method_imports_only_scenes_of_the_project():
    bad = [
        (m, t)
        for m, targets in _graph().items()
        if _top(m) in METHOD_PACKAGES
        for t in targets
        if _top(t) != _top(m) and _top(t) != "scenes"
    ]
    assert bad == []


def test_scenes_imports_nothing_of_the_project_above_it():
    bad = [(m, t) for m, targets in _graph().items() if _top(m) == "scenes" for t in targets if _top(t) != "scenes"]
    assert bad == []
