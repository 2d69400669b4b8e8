"""The agents layer asks bodies and tasks what it needs and its modules import each other one
way: no module of ``crawl_agents`` imports, directly or through others, a module that
imports it, counting the imports inside functions (which would otherwise hide a cycle).

Anyone can check the import graph by hand the same way: ``import_graph()`` below reads
every ``import`` statement of ``agents/`` with ``ast``.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "agents"


def module_name(path: Path) -> str:
    parts = path.relative_to(AGENTS).with_suffix("").parts
    parts = parts[:-1] if parts[-1] == "__init__" else parts
    return ".".join(("crawl_agents", *parts))


def import_graph() -> dict[str, set[str]]:
    """``{module: the crawl_agents modules it imports}``, every import statement counted."""
    modules = {module_name(path): path for path in AGENTS.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        imported = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module:
                imported.add(node.module)
                imported.update(f"{node.module}.{alias.name}" for alias in node.names)
        graph[name] = {other for other in imported if other in modules and other != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of ``graph`` as a list of modules, or None."""
    state: dict[str, str] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = "open"
        for other in sorted(graph[node]):
            if state.get(other) == "open":
                return [*path[path.index(other) :], other] if other in path else [node, other]
            if other not in state:
                cycle = visit(other, [*path, other])
                if cycle:
                    return cycle
        state[node] = "done"
        return None

    for start in sorted(graph):
        if start not in state:
            cycle = visit(start, [start])
            if cycle:
                return cycle
    return None


def test_the_import_graph_is_read_from_every_module():
    graph = import_graph()
    assert "crawl_agents.families.worm_wave" in graph["crawl_agents.families"]
    assert "crawl_agents.optimum_cache" in graph["crawl_agents.evaluate"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_no_module_of_the_agents_layer_imports_itself_through_others():
    assert find_cycle(import_graph()) is None


def test_agents_never_branch_on_a_body_or_a_task_by_name():
    """The issue's check: ``grep -rn '== "worm"\\|== "sheet"\\|"crawl_env/Worm-v0"' agents``
    finds only the documented default id; and nothing asks ``body_of``/``task_of``."""
    pattern = re.compile(r'== "worm"|== "sheet"|"crawl_env/Worm-v0"|body_of\(|task_of\(')
    found = [
        f"{path.relative_to(ROOT)}: {line.strip()}"
        for path in sorted(AGENTS.rglob("*.py"))
        for line in path.read_text().splitlines()
        if pattern.search(line)
    ]
    assert found == ['agents/config.py: DEFAULT_ENV_ID = "crawl_env/Worm-v0"']


def test_the_physics_and_env_tests_import_no_agents():
    """Tests follow the layers: what runs ``crawl_agents`` is tested in ``tests/agents``."""
    found = [
        str(path.relative_to(ROOT))
        for folder in ("physics", "bodies", "tasks")
        for path in sorted((ROOT / "tests" / folder).rglob("*.py"))
        if re.search(r"^\s*(from|import) crawl_agents", path.read_text(), re.MULTILINE)
    ]
    assert found == []
