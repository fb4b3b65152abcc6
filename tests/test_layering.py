"""The architecture as a test: the imports of every library module, read with ``ast``.

Rules (the README's architecture section shows the same tree):

1. **Layers.** ``models`` <- ``verify`` <- ``learning`` <- ``reports``: a module imports only its own
   layer and the layers to its left.
2. **Rooms inside verify.** Each sub-package (room) of ``verify`` imports only the rooms named for
   it in ``VERIFY_ROOMS`` (and itself, and ``models``):

   ``status`` -> nothing; ``ltl`` -> status; ``automata`` -> ltl; ``mdp`` -> models;
   ``problem`` -> ltl, automata; ``evaluation`` (evaluation, exact certificate, randomised
   controllers) -> problem, mdp; ``solvers`` -> evaluation, problem, mdp, automata; ``storm``
   (induced MDP, stormpy bridge) -> problem, ltl.
   ``learning`` may use all of verify except ``storm``; nothing imports ``reports.commands``
   but the CLI; only ``reports.studies`` (sweeps, the seeds of reproduce) runs Dask.
3. **No cycles** between library modules.
4. **No private names across modules**: no ``from a import _b`` where ``a`` is another project
   module, and no import of a private module (``_name.py``) from outside its own package.
5. **Project imports at module level**: a function, method or ``if`` block may import an optional
   backend (stormpy, spot, numba, matplotlib, ...), never a project module, so the
   dependency graph is visible at the top of each file.
6. **Generic utilities at the top**: the modules of ``secplan`` itself (``secplan.files``,
   ``secplan.errors``) import no layer, so every layer may import them; the package's
   ``__init__`` (the short public API) names the layers' entry points lazily.
7. **The install lists every package**: each folder with an ``__init__.py`` is a package named in
   ``pyproject.toml``, and no generic top-level name (``models``, ``verify``, ...) is imported.
"""

from __future__ import annotations

import ast
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("models", "verify", "learning", "reports")
FOLDERS = {"secplan": ROOT / "src" / "secplan", **{f"secplan.{name}": ROOT / name for name in LAYERS}}

# room of verify -> rooms it may import (besides itself and models)
VERIFY_ROOMS: dict[str, set[str]] = {
    "status": set(),
    "ltl": {"status"},
    "automata": {"status", "ltl"},
    "mdp": {"status"},
    "problem": {"status", "ltl", "automata"},
    "evaluation": {"status", "problem", "mdp"},
    "solvers": {"status", "evaluation", "problem", "mdp", "automata", "ltl"},
    "storm": {"status", "problem", "ltl"},
}


@dataclass(frozen=True)
class Import:
    module: str  # the importing module
    target: str  # the imported module (resolved, absolute)
    names: tuple[str, ...]
    line: int
    nested: bool  # inside a function, class body or conditional block

    def where(self) -> str:
        return f"{self.module} line {self.line}"


def _module_files() -> dict[str, Path]:
    files: dict[str, Path] = {}
    for package, folder in FOLDERS.items():
        for path in sorted(folder.rglob("*.py")):
            rel = path.relative_to(folder).with_suffix("").parts
            if rel[-1] == "__init__":
                rel = rel[:-1]
            files[".".join((package, *rel))] = path
    return files


MODULES = _module_files()


def _is_package(module: str) -> bool:
    return MODULES[module].name == "__init__.py"


def _resolve(module: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if _is_package(module) else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


def _imports(module: str) -> list[Import]:
    tree = ast.parse(MODULES[module].read_text(), filename=str(MODULES[module]))
    found: list[Import] = []

    def visit(node: ast.AST, nested: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = nested or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.If,
                                                 ast.Try, ast.With, ast.For, ast.While))
            # `if TYPE_CHECKING:` blocks are declarations, not run-time imports
            if isinstance(child, ast.If) and ast.unparse(child.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                continue
            if isinstance(child, ast.Import):
                for alias in child.names:
                    found.append(Import(module, alias.name, (), child.lineno, nested))
            elif isinstance(child, ast.ImportFrom):
                target = _resolve(module, child)
                names = tuple(a.name for a in child.names)
                # `from package import submodule` imports the submodule
                subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
                if subs:
                    found.extend(Import(module, s, (), child.lineno, nested) for s in subs)
                    rest = tuple(n for n in names if f"{target}.{n}" not in MODULES)
                    if rest:
                        found.append(Import(module, target, rest, child.lineno, nested))
                else:
                    found.append(Import(module, target, names, child.lineno, nested))
            visit(child, inner)

    visit(tree, False)
    return found


IMPORTS = {m: _imports(m) for m in MODULES}
PROJECT = [imp for imps in IMPORTS.values() for imp in imps if imp.target.split(".")[0] == "secplan"]


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _room(module: str) -> str | None:
    """The room of a verify module: its sub-package, or its own name for a top-level module."""
    parts = module.split(".")
    if len(parts) < 3 or parts[1] != "verify":
        return None
    return parts[2]


def test_the_scan_sees_the_library():
    assert len(MODULES) > 60 and len(PROJECT) > 150
    assert {"secplan.verify.problem.product", "secplan.verify.evaluation.evaluate", "secplan.learning.kernel",
            "secplan.reports.studies.executor", "secplan.learning.extraction.attractor"} <= set(MODULES)


def test_layers_point_one_way():
    bad = []
    for imp in PROJECT:
        src, dst = _layer(imp.module), _layer(imp.target)
        if src is None or dst is None:
            continue
        if src in LAYERS and dst in LAYERS and LAYERS.index(dst) > LAYERS.index(src):
            bad.append(f"{imp.where()}: {imp.target} is above {src}")
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_verify_rooms_import_only_what_their_rule_allows():
    assert set(VERIFY_ROOMS) | {None} >= {_room(m) for m in MODULES if _layer(m) == "verify"}
    bad = []
    for imp in PROJECT:
        src, dst = _room(imp.module), _room(imp.target)
        if src is None or dst is None or src == dst:
            continue
        if dst not in VERIFY_ROOMS[src]:
            bad.append(f"{imp.where()}: verify.{src} may not import verify.{dst} ({imp.target})")
    assert not bad, "\n".join(bad)


def test_learning_does_not_use_storm_and_only_the_cli_uses_commands():
    bad = [f"{i.where()}: {i.target}" for i in PROJECT
           if (_layer(i.module) == "learning" and _room(i.target) == "storm")
           or (i.target.startswith("secplan.reports.commands") and not i.module.startswith("secplan.reports.c"))]
    assert not bad, "\n".join(bad)


def test_only_studies_run_dask():
    bad = [f"{i.where()}: {i.target}" for imps in IMPORTS.values() for i in imps
           if i.target.split(".")[0] in ("dask", "distributed") and not i.module.startswith("secplan.reports.studies.")]
    assert not bad, "Dask outside reports.studies:\n" + "\n".join(bad)


def test_generic_utilities_import_no_layer():
    top = [m for m in MODULES if m.count(".") == 1 and _layer(m) not in (*LAYERS, "__main__")]
    assert {"secplan.files", "secplan.errors"} <= set(top)
    bad = [f"{i.where()}: {i.target}" for i in PROJECT if i.module in top and _layer(i.target) in LAYERS]
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for imp in PROJECT:
        if imp.target in MODULES and imp.target != imp.module:
            graph[imp.module].add(imp.target)
    # a package's __init__ re-exporting its own modules is not a cycle of the design; drop those edges
    for m in MODULES:
        if _is_package(m):
            graph[m] = {t for t in graph[m] if not t.startswith(m + ".")}
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                return stack[stack.index(v):] + [v]
            if v not in state and (cycle := dfs(v)):
                return cycle
        stack.pop()
        state[u] = 2
        return None

    for m in sorted(MODULES):
        if m not in state and (cycle := dfs(m)):
            pytest.fail("import cycle: " + " -> ".join(cycle))


def test_no_private_names_across_modules():
    bad = []
    for imp in PROJECT:
        own_package = imp.module if _is_package(imp.module) else imp.module.rpartition(".")[0]
        private_module = any(p.startswith("_") and p != "__init__" for p in imp.target.split("."))
        if private_module and not imp.target.startswith(own_package + "."):
            bad.append(f"{imp.where()}: private module {imp.target}")
        if imp.target != imp.module:
            bad += [f"{imp.where()}: {imp.target}.{n}" for n in imp.names if n.startswith("_") and n != "__version__"]
    assert not bad, "private imports across modules:\n" + "\n".join(bad)


def test_project_modules_are_imported_at_module_level():
    bad = [f"{i.where()}: {i.target}" for i in PROJECT if i.nested]
    assert not bad, "function-level imports of project modules:\n" + "\n".join(bad)


def test_no_generic_top_level_names():
    bad = [f"{i.where()}: {i.target}" for imps in IMPORTS.values() for i in imps
           if i.target.split(".")[0] in LAYERS]
    assert not bad, "\n".join(bad)


def test_pyproject_lists_every_package_folder():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    packages = {m for m in MODULES if _is_package(m)}
    assert set(config["packages"]) == packages
    assert {k: (ROOT / v).resolve() for k, v in config["package-dir"].items()} == {k: v.resolve() for k, v in FOLDERS.items()}


def test_no_library_module_is_over_700_lines():
    """A module past 700 lines is cut where it falls apart (one algorithm per module), not squeezed."""
    lines = {m: len(path.read_text().splitlines()) for m, path in MODULES.items()}
    bad = [f"{m}: {n} lines" for m, n in sorted(lines.items()) if n > 700]
    assert not bad, "modules over 700 lines:\n" + "\n".join(bad)
