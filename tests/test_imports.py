"""The package's modules import each other without a cycle (train.py <-> evaluate.py was one),
counting the imports a module makes when it is loaded, not those inside functions; and the
learners import nothing of the envs or of the run configs, and the run configs nothing of the
envs (the registry names the envs; what needs an env is looked up when asked)."""

import ast
from pathlib import Path

import novelty_pursuit

PACKAGE = Path(novelty_pursuit.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _load_time_imports(path: Path, modules: set[str]) -> set[str]:
    found = set()
    for node in ast.parse(path.read_text()).body:  # module level only
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        found |= {n for n in names if n in modules}
    return found


def _graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {name: _load_time_imports(path, set(paths)) - {name} for name, path in paths.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the current path, 2 done

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path + [node, nxt]
            if nxt not in state:
                found = visit(nxt, path + [node])
                if found:
                    return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node, [])
            if found:
                return found
    return None


def test_the_package_has_no_import_cycle():
    graph = _graph()
    assert "novelty_pursuit.train" in graph and graph["novelty_pursuit.train"]  # the walk sees real imports
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_the_walk_finds_a_cycle_when_there_is_one():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) is not None
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None



def _reached(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for nxt in graph[todo.pop()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    return seen


def test_the_learners_import_nothing_of_the_envs_or_the_run_configs():
    graph = _graph()
    for learner in ("novelty_pursuit.learners.acer", "novelty_pursuit.learners.ddpg"):
        reached = _reached(graph, learner)
        assert "novelty_pursuit.networks" in reached  # the walk follows the learner's own imports
        assert not {m for m in reached if m.startswith("novelty_pursuit.envs")}, learner
        assert "novelty_pursuit.config" not in reached, learner


def test_the_run_configs_and_the_registry_import_no_env():
    graph = _graph()
    for module in ("novelty_pursuit.config", "novelty_pursuit.registry"):
        reached = _reached(graph, module)
        assert not {m for m in reached if m.startswith("novelty_pursuit.envs")}, module
    assert "novelty_pursuit.registry" in _reached(graph, "novelty_pursuit.config")


def test_no_module_imports_another_s_private_name():
    private = []
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("novelty_pursuit"):
                private += [f"{_module_name(path)}: {node.module}.{a.name}" for a in node.names
                            if a.name.startswith("_") and not a.name.startswith("__")]
    assert not private, private
