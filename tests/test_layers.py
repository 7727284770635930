"""The layers, checked from the source without import-linter: which top-level package imports which.

common is the lower layer; sitl, autopilot and gcs import only common, never each other; qspse (the
`qspse` command) may import all. Every import statement counts, also one inside a function. The same
rules are import-linter's contracts in pyproject.toml (`lint-imports`)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).parents[1]
PACKAGES = ("common", "sitl", "autopilot", "gcs", "qspse")
ALLOWED = {
    "common": set(),
    "sitl": {"common"},
    "autopilot": {"common"},
    "gcs": {"common"},
    "qspse": {"common", "sitl", "autopilot", "gcs"},
}


def imported_packages(source: str) -> set[str]:
    """The top-level packages of ours that a module's import statements name (absolute imports only:
    a relative import stays inside its own package)."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        found.update(top for name in names if (top := name.split(".")[0]) in PACKAGES)
    return found


def package_graph(root: Path = ROOT) -> dict[str, dict[str, list[str]]]:
    """package -> {imported package -> the files of package that import it} (self-imports left out)."""
    graph: dict[str, dict[str, list[str]]] = {p: {} for p in PACKAGES}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            for other in imported_packages(path.read_text()) - {package}:
                graph[package].setdefault(other, []).append(str(path.relative_to(root)))
    return graph


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """A cycle in a directed graph as a list of nodes (first repeated at the end), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_no_import_cycle_between_top_level_packages():
    graph = package_graph()
    cycle = find_cycle({p: set(deps) for p, deps in graph.items()})
    assert cycle is None, "import cycle: " + " -> ".join(cycle or []) + f"\n{graph}"


def test_each_package_imports_only_the_layers_below_it():
    wrong = {
        f"{package} -> {other}": files
        for package, deps in package_graph().items()
        for other, files in deps.items()
        if other not in ALLOWED[package]
    }
    assert not wrong, wrong


def test_the_checks_themselves_find_what_they_look_for():
    assert imported_packages("import sitl.core\nfrom gcs import x\nfrom . import y\nimport numpy\n") == {"sitl", "gcs"}
    assert imported_packages("def f():\n    from autopilot.app import App\n") == {"autopilot"}
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"qspse": {"gcs", "common"}, "gcs": {"common"}, "common": set()}) is None
