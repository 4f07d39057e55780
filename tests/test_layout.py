"""The package's layout, read from its source with `ast` (nothing is imported): modules and
functions of a readable size, imports that go one way through the subpackages, and no two
modules of one name."""

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "mjx_quad"
# The subpackages in import order: a module may import its own layer and those before it.
# "base" is the package's top-level modules (errors, upstream_workarounds and __init__);
# docs/DESIGN_CHOICES.md states the same order.
LAYERS = ("base", "sim", "learn", "run", "analysis", "interop")
ENTRY_POINTS = {"mjx_quad.train": "run"}  # the command line's entry, a thin module over run/
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 80


def shown(path: Path) -> str:
    """A path as the messages show it: from the repository's root where it lies inside."""
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def modules(folder: Path = PACKAGE) -> Iterator[tuple[str, Path]]:
    """(dotted name, path) of every module of the package (a package by its __init__)."""
    for path in sorted(folder.rglob("*.py")):
        parts = path.relative_to(folder.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def layer(module: str) -> str:
    """The layer of a dotted module name of the package."""
    if module in ENTRY_POINTS:
        return ENTRY_POINTS[module]
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS[1:] else "base"


def package_imports(path: Path, known: set[str]) -> Iterator[tuple[int, str]]:
    """(line, module) of every import of the package in a source file, at any depth (a lazy
    import inside a function counts): `from mjx_quad.x import y` is mjx_quad.x.y where that is
    a module, else mjx_quad.x."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}:{node.lineno}: a relative import"
            base = node.module or ""
            names = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        for name in names:
            if name == "mjx_quad" or name.startswith("mjx_quad."):
                yield node.lineno, name


def upward_imports(folder: Path = PACKAGE) -> list[str]:
    """Each import against the layers' order, as 'path:line: importer (layer) -> imported
    (layer)'."""
    known = {name for name, _ in modules(folder)}
    wrong = []
    for name, path in modules(folder):
        for line, imported in package_imports(path, known):
            if LAYERS.index(layer(imported)) > LAYERS.index(layer(name)):
                wrong.append(
                    f"{shown(path)}:{line}: {name} ({layer(name)}) -> "
                    f"{imported} ({layer(imported)})"
                )
    return wrong


def long_functions(path: Path) -> list[str]:
    """'path:line name (n lines)' of each function or method over MAX_FUNCTION_LINES."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            lines = node.end_lineno - node.lineno + 1
            if lines > MAX_FUNCTION_LINES:
                found.append(f"{shown(path)}:{node.lineno} {node.name} ({lines} lines)")
    return found


def shared_names(folders: list[Path]) -> dict[str, list[str]]:
    """Module names (a file's stem, a subpackage's folder) found more than once, with where."""
    seen: dict[str, list[str]] = {}
    for folder in folders:
        for path in sorted(folder.rglob("*.py")):
            if path.stem != "__init__":
                seen.setdefault(path.stem, []).append(shown(path))
            elif path.parent != folder:
                seen.setdefault(path.parent.name, []).append(shown(path.parent))
    return {name: places for name, places in seen.items() if len(places) > 1}


def test_no_module_is_over_400_lines():
    long = {
        shown(path): n
        for _, path in modules()
        if (n := len(path.read_text().splitlines())) > MAX_MODULE_LINES
    }
    assert long == {}


def test_no_function_is_over_80_lines():
    assert [f for _, path in modules() for f in long_functions(path)] == []


def test_imports_go_one_way_through_the_subpackages():
    assert upward_imports() == []


def test_every_module_belongs_to_a_layer():
    """A new subpackage is placed in LAYERS (and the docs), not left to count as the base."""
    folders = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert folders == set(LAYERS[1:])
    base = {name for name, _ in modules() if layer(name) == "base"}
    assert base == {"mjx_quad", "mjx_quad.errors", "mjx_quad.upstream_workarounds"}


def test_the_design_notes_state_the_same_order():
    text = (ROOT / "docs" / "DESIGN_CHOICES.md").read_text()
    chain = " → ".join(f"`{name}`" for name in LAYERS)
    assert chain in text


def test_no_two_modules_share_a_name():
    assert shared_names([PACKAGE, ROOT / "benchmarks"]) == {}


def test_evaluate_and_render_act_without_the_training_loops():
    """Everything evaluate and render import, directly or through other modules of the package
    (lazy imports too), leaves out the training loops and `make_train`."""
    known = {name for name, _ in modules()}
    paths = dict(modules())
    reached, todo = set(), ["mjx_quad.analysis.evaluate", "mjx_quad.analysis.render"]
    while todo:
        name = todo.pop()
        if name in reached or name not in paths:
            continue
        reached.add(name)
        parents = [".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)]
        todo += parents + [m for _, m in package_imports(paths[name], known)]
    training = {m for m in reached if re.match(r"mjx_quad\.learn\.(loops|make_train)\b", m)}
    assert training == set()
    assert "mjx_quad.learn.acting" in reached  # the policy function they act through


def test_the_agents_know_no_task():
    """The agents import nothing of the env or the loops: what they need of the task (the lean
    buffer's varying entry, the bandit networks' input scale) comes in as arguments."""
    known = {name for name, _ in modules()}
    allowed = ("mjx_quad.learn.agents", "mjx_quad.learn.masking", "mjx_quad.errors")
    imported = {
        m
        for name, path in modules()
        if name.startswith("mjx_quad.learn.agents")
        for _, m in package_imports(path, known)
    }
    assert {m for m in imported if not m.startswith(allowed)} == set()


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    """A throwaway `mjx_quad` of the given files (path -> source) under tmp_path."""
    for name, source in files.items():
        path = tmp_path / "mjx_quad" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source)
    return tmp_path / "mjx_quad"


@pytest.mark.parametrize(
    "source, wrong",
    [
        ("from mjx_quad.learn import agents\n", True),
        ("def f():\n    from mjx_quad.run.cli_config import x\n", True),  # lazy, still upward
        ("from mjx_quad import errors\nfrom mjx_quad.sim import robot\n", False),
    ],
)
def test_the_order_check_sees_an_upward_import(tmp_path, source, wrong):
    folder = _package(
        tmp_path,
        {
            "__init__.py": "",
            "errors.py": "",
            "sim/__init__.py": "",
            "sim/robot.py": "",
            "sim/env.py": source,
            "learn/__init__.py": "",
            "learn/agents.py": "",
            "run/__init__.py": "",
            "run/cli_config.py": "",
        },
    )
    assert bool(upward_imports(folder)) == wrong


def test_the_size_and_name_checks_see_a_breach(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(MAX_FUNCTION_LINES))
    path = tmp_path / "long.py"
    path.write_text(f"def f():\n{body}\n")
    assert len(long_functions(path)) == 1
    folder = _package(tmp_path, {"__init__.py": "", "a/__init__.py": "", "a/push_sweep.py": ""})
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "push_sweep.py").write_text("")
    assert list(shared_names([folder, tmp_path / "benchmarks"])) == ["push_sweep"]
