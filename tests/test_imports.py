"""The package's modules import each other without a cycle, counting the imports inside
functions too (the package's own ``__init__``, the command line and ``TYPE_CHECKING`` blocks
aside: they import everything and nothing imports them back); at most 8 modules sit directly in
the package beside ``__init__``, the parts being packages; the learners import nothing of the
envs or of the run configs, and the run configs nothing of the envs (the registry names the
envs; what needs an env is looked up when asked)."""

import ast
from pathlib import Path

import novelty_pursuit

PACKAGE = Path(novelty_pursuit.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set[str], load_time: bool = False) -> set[str]:
    """The package's modules that ``path`` imports anywhere, at load time or inside a function,
    but for what a ``TYPE_CHECKING`` block imports (for annotations alone); with ``load_time``
    only those it imports when it is loaded."""
    tree = ast.parse(path.read_text())
    typing_only = {id(n) for node in ast.walk(tree)
                   if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test) for n in ast.walk(node)}
    found = set()
    for node in (tree.body if load_time else ast.walk(tree)):
        names = []
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        found |= {n for n in names if n in modules}
    return found


# they import every part and no part imports them
OUTSIDE = ("novelty_pursuit", "novelty_pursuit.cli")


def _graph(load_time: bool = False) -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    inside = {name for name in paths if name not in OUTSIDE and not name.startswith("novelty_pursuit.cli.")}
    return {name: _imports(paths[name], inside, load_time) - {name} for name in inside}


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
    assert "novelty_pursuit.run.driver" in graph and graph["novelty_pursuit.run.driver"]  # the walk sees real imports
    # and those inside functions: the report reads its runs' configs only when asked
    assert "novelty_pursuit.run.run_record" in graph["novelty_pursuit.report.plotting"]
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_the_parts_are_packages_with_at_most_8_modules_beside_them():
    top = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__")
    assert len(top) <= 8, top
    assert {"pursuit", "learners", "run", "grids", "report", "envs", "cli"} <= {p.parent.name for p in
                                                                               PACKAGE.glob("*/__init__.py")}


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
    graph = _graph(load_time=True)
    for learner in ("novelty_pursuit.learners.acer", "novelty_pursuit.learners.ddpg"):
        reached = _reached(graph, learner)
        assert "novelty_pursuit.learners.networks" in reached  # the walk follows the learner's own imports
        assert not {m for m in reached if m.startswith("novelty_pursuit.envs")}, learner
        assert "novelty_pursuit.config" not in reached, learner


def test_the_run_configs_and_the_registry_import_no_env():
    """When loaded: a config validates a maze file's layout by importing it when asked."""
    graph = _graph(load_time=True)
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


def test_the_tests_reach_the_package_through_its_public_names():
    private = []
    for path in Path(__file__).parent.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("novelty_pursuit"):
                private += [f"{path.name}: {node.module}.{a.name}" for a in node.names
                            if a.name.startswith("_") and not a.name.startswith("__")]
    assert not private, private
