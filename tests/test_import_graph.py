"""The layers point down, and no module imports itself round a loop.

The layer order, bottom to top (a module imports only from its own layer or below, at module
level or inside a function):

0. infrastructure: ``surrogate.errors``, ``_atomic``, ``_paths``, ``_typedconfig``, ``_pybullet``,
   ``_plotting``, ``_compiler`` (the system C compiler), ``paper`` (the published
   constants), ``checks``;
1. ``crossing_table``: the table type, its schema, policy codes, I/O, validation, fallbacks;
2. ``control``: the vehicle's controller (speed loop, table lookup, anticipatory decision);
3. ``sim``: the crossing simulator, which calls the controller;
4. ``doe``: designs and campaigns;
5. ``surfaces``: response surfaces and classifiers;
6. ``optimise``: the optimal table;
7. ``export``: the table's files (CSV, JSON, C, integer C, DCM, A2L, MATLAB);
8. ``verify``: the closed-loop check, with the exported C in the loop;
9. ``report``: the HTML report;
10. ``stages``: one call per pipeline stage;
11. ``pipeline``: a study file to its run directory;
12. ``sensitivity``: sensitivity and calibration over the unpublished parameters;
13. ``cli``: the command line (and ``python -m surrogate``).

The command line imports the numerical libraries only when a subcommand needs them.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "surrogate"
HEAVY = ("pandas", "matplotlib", "cvxpy", "sklearn", "scipy")
LAYERS = (
    ("errors", "_atomic", "_paths", "_typedconfig", "_pybullet", "_plotting", "_compiler",
     "paper", "checks"),
    ("crossing_table",), ("control",), ("sim",), ("doe",), ("surfaces",), ("optimise",),
    ("export",), ("verify",), ("report",), ("stages",), ("pipeline",), ("sensitivity",),
    ("cli", "__main__"),
)
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def _imported_modules(path: Path, root: Path = PACKAGE.parent):
    """Every module an ``import`` statement of ``path`` names, as absolute names
    (``root`` holds the top-level package)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = path.relative_to(root).parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            yield node.lineno, module
            for alias in node.names:  # from surrogate import cli
                yield node.lineno, f"{module}.{alias.name}"


def _module_name(path: Path, root: Path = PACKAGE.parent) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules(root: Path = PACKAGE.parent) -> dict[str, Path]:
    return {_module_name(p, root): p for p in sorted((root / "surrogate").rglob("*.py"))}


def _resolve(target: str, mods) -> str | None:
    """The longest prefix of ``target`` that is a module (``a.b.c`` names a.b.c or a.b)."""
    parts = target.split(".")
    while parts and ".".join(parts) not in mods:
        parts.pop()
    return ".".join(parts) if parts else None


def _edges(root: Path = PACKAGE.parent):
    """(importer, line, imported module) for every import of a surrogate module.

    ``from package import submodule`` is an import of the submodule (the package's
    ``__init__`` has run by then), not of the package.
    """
    mods = _modules(root)
    for name, path in mods.items():
        by_line: dict[int, list[str]] = {}
        for line, target in _imported_modules(path, root):
            by_line.setdefault(line, []).append(target)
        for line, targets in by_line.items():
            found = {t: _resolve(t, mods) for t in targets}
            for target, module in found.items():
                if module is None:
                    continue
                submodules = [m for t, m in found.items() if t != target and m
                              and m.startswith(module + ".") and t.startswith(target + ".")]
                if module == target and submodules and all(
                        found[t] == t for t in targets if t.startswith(target + ".")):
                    continue
                yield name, line, module


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "surrogate":
        return None
    if len(parts) == 1:  # the lazy namespace: it imports only surrogate.errors
        return 0
    return RANK.get(parts[1])


def _upward(root: Path = PACKAGE.parent) -> list[str]:
    out = []
    for src, line, dst in _edges(root):
        a, b = _layer(src), _layer(dst)
        if a is None or b is None:
            out.append(f"{src} or {dst} has no layer")
        elif b > a:
            out.append(f"{src}:{line} imports {dst} (layer {b} above {a})")
    return sorted(set(out))


def _cycles(root: Path = PACKAGE.parent) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    graph: dict[str, set[str]] = {m: set() for m in _modules(root)}
    for src, _, dst in _edges(root):
        if src != dst:
            graph[src].add(dst)
    index, low, on, stack, out = {}, {}, set(), [], []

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

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _fake_tree(tmp_path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        f = tmp_path / "surrogate" / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    return tmp_path


def test_every_package_has_a_layer():
    tops = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()
            if (p.suffix == ".py" or (p / "__init__.py").exists()) and p.name != "__init__.py"}
    assert tops <= set(RANK), sorted(tops - set(RANK))


def test_no_module_imports_a_layer_above_it():
    assert not _upward(), _upward()


def test_no_import_cycle():
    assert not _cycles(), _cycles()


def test_the_checks_see_imports_inside_functions_and_cycles(tmp_path):
    root = _fake_tree(tmp_path, {
        "__init__.py": "",
        "sim/__init__.py": "",
        "sim/a.py": "def f():\n    from surrogate.optimise.b import g\n",
        "optimise/__init__.py": "",
        "optimise/b.py": "from . import c\n",
        "optimise/c.py": "def h():\n    from surrogate.optimise import b\n",
    })
    assert _upward(root) == ["surrogate.sim.a:2 imports surrogate.optimise.b (layer 6 above 3)"]
    assert _cycles(root) == [["surrogate.optimise.b", "surrogate.optimise.c"]]


def test_the_check_sees_every_way_of_importing_the_cli(tmp_path):
    sample = tmp_path / "surrogate" / "pipeline" / "sample.py"
    sample.parent.mkdir(parents=True)
    sample.write_text("import surrogate.cli\nfrom surrogate import cli\n"
                      "from ..cli import main\nfrom surrogate.cli.fit import format_table\n"
                      "def f():\n    from surrogate.cli import build_parser\n"
                      "import surrogate.clinic\nfrom . import runner\n")
    found = {(line, m) for line, m in _imported_modules(sample, tmp_path)
             if m == "surrogate.cli" or m.startswith("surrogate.cli.")}
    assert {line for line, _ in found} == {1, 2, 3, 4, 6}
    assert (3, "surrogate.cli") in found and (6, "surrogate.cli") in found


def _loaded_after(code: str) -> list[str]:
    probe = (f"import sys\n{code}\n"
             f"print('LOADED', *[m for m in {HEAVY!r} + ('surrogate.cli',) "
             "if m in sys.modules])")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.splitlines()[-1].split()
    assert last[0] == "LOADED"
    return last[1:]


def test_the_library_runs_without_the_cli():
    loaded = _loaded_after("import surrogate, surrogate.stages, surrogate.pipeline\n"
                           "surrogate.fit_dataset, surrogate.run_pipeline")
    assert "surrogate.cli" not in loaded


def test_help_imports_no_numerical_library():
    loaded = _loaded_after("from surrogate.cli import main\n"
                           "try:\n    main(['--help'])\nexcept SystemExit:\n    pass")
    assert loaded == ["surrogate.cli"]


def test_a_subcommand_help_still_shows_the_real_defaults():
    proc = subprocess.run([sys.executable, "-m", "surrogate", "optimise", "--help"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "default weighted_sum" in proc.stdout
