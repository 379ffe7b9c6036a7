"""The layers point down: nothing outside surrogate/cli/ imports surrogate.cli, and the
command line imports the numerical libraries only when a subcommand needs them."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "surrogate"
HEAVY = ("pandas", "matplotlib", "cvxpy", "sklearn", "scipy")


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


def _is_cli(module: str) -> bool:
    return module == "surrogate.cli" or module.startswith("surrogate.cli.")


def test_the_check_sees_every_way_of_importing_the_cli(tmp_path):
    sample = tmp_path / "surrogate" / "pipeline" / "sample.py"
    sample.parent.mkdir(parents=True)
    sample.write_text("import surrogate.cli\nfrom surrogate import cli\n"
                      "from ..cli import main\nfrom surrogate.cli.fit import format_table\n"
                      "def f():\n    from surrogate.cli import build_parser\n"
                      "import surrogate.clinic\nfrom . import runner\n")
    found = {(line, m) for line, m in _imported_modules(sample, tmp_path) if _is_cli(m)}
    assert {line for line, _ in found} == {1, 2, 3, 4, 6}
    assert (3, "surrogate.cli") in found and (6, "surrogate.cli") in found


def test_nothing_outside_the_cli_imports_it():
    """``python -m surrogate`` (surrogate/__main__.py) is the command itself."""
    offenders = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if (PACKAGE / "cli") in path.parents or path == PACKAGE / "__main__.py":
            continue
        for line, module in _imported_modules(path):
            if _is_cli(module):
                offenders.append(f"{path.relative_to(PACKAGE.parent)}:{line} imports {module}")
    assert not offenders, offenders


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
