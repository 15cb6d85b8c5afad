"""The layers point down only: no module imports a layer above its own.

core <- theory <- engines <- measure <- fit <- (public API) <- analysis (the harness) <- cli

Every module of the installed package is parsed (``ast``, no import); an import counts wherever
it stands (module level, inside a function, under ``TYPE_CHECKING``), and so does a string that
names a project module (``importlib.import_module("...")``, the lazy re-export tables). The
modules are found from ``pyproject.toml``'s package list and folder map, the same places the
wheel takes them from; see docs/architecture.md.
"""

from __future__ import annotations

import ast
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "swingspring_mj"

# (layer, module prefixes), lowest first; a module belongs to the layer of its longest prefix.
# The package root is the public namespace: it re-exports core, engines and measure, so the
# library below it must not import it (that would make core depend on measure through it).
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    # _lazy and _version are helpers that import nothing of the project
    (
        "core",
        (
            "swingspring_mj.core",
            "swingspring_mj.models",
            "swingspring_mj._version",
            "swingspring_mj._lazy",
        ),
    ),
    ("theory", ("swingspring_mj.theory",)),
    ("engines", ("swingspring_mj._engines", "swingspring_mj._run_checks")),
    ("measure", ("swingspring_mj.measure",)),
    # the fit identifies a spring from a clip: it runs the model and measures it
    ("fit", ("swingspring_mj.fit",)),
    ("api", ("swingspring_mj",)),
    ("analysis", ("swingspring_mj.analysis",)),
    ("cli", ("swingspring_mj.cli", "swingspring_mj.__main__")),
]
RANK = {name: i for i, (name, _) in enumerate(LAYERS)}
# below, yet not needed: the measurement works on a Trajectory, whichever engine made it
SIDEWAYS_FORBIDDEN = {("measure", "engines")}
_MODULE_NAME = re.compile(r"swingspring_mj(\.\w+)+")


def layer_of(module: str) -> str:
    """The layer of a dotted module name of the project."""
    best, best_len = None, -1
    for name, prefixes in LAYERS:
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = name, len(prefix)
    assert best is not None, module
    return best


def package_dirs() -> dict[str, Path]:
    """Package name -> folder, as the wheel builds them (pyproject.toml).

    setuptools' rule: a package lies in the folder mapped to its longest listed ancestor (itself
    included), plus the rest of its dotted name (``swingspring_mj.analysis.movies`` ->
    ``analysis/movies``), else in the folder its dotted name spells.
    """
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folder_map: dict[str, str] = setuptools.get("package-dir", {})
    dirs = {}
    for pkg in setuptools["packages"]:
        parts = pkg.split(".")
        for n in range(len(parts), -1, -1):
            base = ".".join(parts[:n])
            if base in folder_map:
                dirs[pkg] = ROOT.joinpath(folder_map[base], *parts[n:])
                break
        else:
            dirs[pkg] = ROOT.joinpath(*parts)
    return dirs


def project_modules() -> dict[str, Path]:
    """Dotted module name -> source file, for every module the wheel ships."""
    modules = {}
    for pkg, folder in package_dirs().items():
        for path in sorted(folder.glob("*.py")):
            name = pkg if path.stem == "__init__" else f"{pkg}.{path.stem}"
            modules[name] = path
    return modules


@dataclass(frozen=True)
class Reference:
    module: str  # the project module referred to
    line: int
    how: str  # "import" or "string"


def references(source: str, module: str, is_package: bool) -> list[Reference]:
    """Every project module that ``source`` (the text of ``module``) imports or names."""
    out = []
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [Reference(a.name, node.lineno, "import") for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the importing package
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            out.append(Reference(target, node.lineno, "import"))
            # `from swingspring_mj import analysis` imports a sub-package
            out += [
                Reference(f"{target}.{a.name}", node.lineno, "import")
                for a in node.names
                if f"{target}.{a.name}" in _KNOWN
            ]
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            # a dotted name only: the bare "swingspring_mj" is also the distribution's name
            if _MODULE_NAME.fullmatch(node.value) and node.value in _KNOWN:
                out.append(Reference(node.value, node.lineno, "string"))
    return [r for r in out if r.module == PACKAGE or r.module.startswith(PACKAGE + ".")]


def violations(modules: dict[str, Path]) -> list[str]:
    """'module (layer) -> target (layer), file:line' for every reference that points up (or to
    a layer below that the module's layer has no business with)."""
    found = []
    for module, path in modules.items():
        own = layer_of(module)
        for ref in references(path.read_text(), module, path.stem == "__init__"):
            target = layer_of(ref.module)
            if RANK[target] > RANK[own] or (own, target) in SIDEWAYS_FORBIDDEN:
                where = path.relative_to(ROOT) if path.is_relative_to(ROOT) else path
                found.append(
                    f"{module} ({own}) -> {ref.module} ({target}), {where}:{ref.line} [{ref.how}]"
                )
    return found


_KNOWN = set(project_modules())


def test_every_package_folder_is_shipped():
    # a sub-package missing from pyproject.toml's list would be left out of the wheel (and of
    # this test): every folder with an __init__.py under the shipped folders must be listed
    listed = {folder.resolve() for folder in package_dirs().values()}
    for folder in {f.resolve() for f in package_dirs().values()}:
        for init in folder.rglob("__init__.py"):
            assert init.parent.resolve() in listed, f"{init.parent} is not in pyproject.toml"


def test_every_module_has_a_layer():
    modules = project_modules()
    assert len(modules) > 40
    for name in modules:
        assert layer_of(name) in RANK


def test_layers_point_down_only():
    found = violations(project_modules())
    assert not found, "imports that point up a layer:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "module, source, upward",
    [
        ("swingspring_mj.core._x", "def f():\n    from swingspring_mj.cli import main\n", True),
        ("swingspring_mj.core._x", "from ..theory import _modulation\n", True),
        ("swingspring_mj.core._x", "from swingspring_mj import simulate\n", True),
        ("swingspring_mj.theory._x", "import swingspring_mj._engines\n", True),
        ("swingspring_mj.measure._x", "from swingspring_mj import analysis\n", True),
        ("swingspring_mj.measure._x", "from swingspring_mj._engines import simulate\n", True),
        ("swingspring_mj.analysis.x", "from swingspring_mj._engines import simulate\n", False),
        (
            "swingspring_mj.measure._x",
            "import importlib\nimportlib.import_module('swingspring_mj.analysis.sweep')\n",
            True,
        ),
        ("swingspring_mj.analysis.x", "from swingspring_mj.cli._common import dumps\n", True),
        ("swingspring_mj.cli.x", "from swingspring_mj.analysis import sweep\n", False),
        ("swingspring_mj.measure._x", "from swingspring_mj.core._params import P\n", False),
        ("swingspring_mj.core._x", "from . import _params\n", False),
    ],
)
def test_the_check_sees_an_upward_import(tmp_path, module, source, upward):
    path = tmp_path / "x.py"
    path.write_text(source)
    assert bool(violations({module: path})) is upward


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the project modules it imports (anywhere in it, inside functions too), without
    its own ancestor packages (importing a module imports them first: that is no cycle)."""
    graph: dict[str, set[str]] = {}
    for module, path in modules.items():
        refs = references(path.read_text(), module, path.stem == "__init__")
        graph[module] = {
            r.module
            for r in refs
            if r.module in modules and r.module != module and not module.startswith(r.module + ".")
        }
    return graph


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles of ``graph``: one path ``a -> b -> ... -> a`` per strongly connected
    component of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return components


def test_no_import_cycle_anywhere():
    cycles = import_cycles(import_graph(project_modules()))
    assert not cycles, "modules that import each other (in a circle):\n" + "\n".join(
        " <-> ".join(c) for c in cycles
    )


def test_the_cycle_check_sees_a_cycle_hidden_in_a_function(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("from swingspring_mj.core._b import f\n")
    b.write_text("def f():\n    from swingspring_mj.core._a import g\n")
    modules = {"swingspring_mj.core._a": a, "swingspring_mj.core._b": b}
    global _KNOWN
    known, _KNOWN = _KNOWN, _KNOWN | set(modules)
    try:
        assert import_cycles(import_graph(modules)) == [sorted(modules)]
        b.write_text("def f():\n    pass\n")
        assert import_cycles(import_graph(modules)) == []
    finally:
        _KNOWN = known
