"""pyproject.toml and environment.lock agree: the library's dependencies and every extra's are pinned."""

import re
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~\[ ;]", requirement, maxsplit=1)[0].lower().replace("_", "-")


def test_every_declared_dependency_is_pinned_in_the_lock():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    declared = list(project["dependencies"]) + [r for extra in project["optional-dependencies"].values() for r in extra]
    pinned = {m.group(1).lower().replace("_", "-")
              for m in re.finditer(r"^([A-Za-z0-9_.\-]+)==", (REPO / "environment.lock").read_text(), re.M)}
    assert sorted({_name(r) for r in declared} - pinned) == []
    assert set(project["optional-dependencies"]) == {"workflow", "test"}


def _top_level_imports(paths) -> set[str]:
    """The top-level names of every absolute import in ``paths`` (those inside functions too)."""
    import ast

    used = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                used.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                used.add(node.module.split(".")[0])
    return used


def _workflow_extra() -> set[str]:
    """Import names of the workflow extra (PyYAML imports as yaml)."""
    extra = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]["workflow"]
    return {_name(r).replace("-", "_") for r in extra} | {"yaml", "snakemake"}


def test_the_library_needs_no_workflow_package():
    """a2 itself (training, status, render, ceilings) imports none of the workflow's extras;
    only a2.experiments, the workflow's layer (docs/architecture.md), does."""
    library = [p for p in (REPO / "a2").rglob("*.py") if "experiments" not in p.relative_to(REPO / "a2").parts]
    assert sorted(_top_level_imports(library) & _workflow_extra()) == []


def test_the_experiments_layer_needs_only_declared_packages():
    """What a2.experiments imports beyond the standard library is a dependency of the package or
    of its workflow extra, so `pip install -e ".[workflow]"` is all it takes."""
    import sys

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    declared = {_name(r).replace("-", "_") for r in project["dependencies"]} | _workflow_extra() | {"a2"}
    used = _top_level_imports((REPO / "a2" / "experiments").rglob("*.py")) - set(sys.stdlib_module_names)
    assert sorted(used - declared) == []


def test_the_suite_runs_on_every_core_longest_test_first():
    """pytest spreads the suite over the cores (pytest-xdist, declared in the test extra), and
    the collection order starts with the end-to-end test, then the other slow ones: started
    last, the longest test would run alone at the end while the other workers idle."""
    import subprocess
    import sys

    ini = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "-n auto" in ini["addopts"] and "--dist worksteal" in ini["addopts"]
    out = subprocess.run([sys.executable, "-m", "pytest", "-n0", "-q", "--collect-only", "-m", "slow or not slow",
                          "tests/test_packaging.py", "tests/workflow/test_e2e.py", "tests/test_learning.py"],
                         cwd=REPO, capture_output=True, text=True, timeout=300)
    ids = [line for line in out.stdout.splitlines() if "::" in line]
    assert ids[0] == "tests/workflow/test_e2e.py::test_smoke_scale_runs_the_whole_dag", out.stdout[-2000:]
    learning = [i for i, name in enumerate(ids) if name.startswith("tests/test_learning.py")]  # all slow
    packaging = [i for i, name in enumerate(ids) if name.startswith("tests/test_packaging.py")]  # all fast
    assert learning and packaging and max(learning) < min(packaging)


def test_no_test_module_imports_from_a_conftest():
    """The suite has several conftest.py files, and `from conftest import ...` takes whichever
    was loaded last: `pytest tests/workflow/test_plan.py tests/experiments/test_estimates.py`
    then failed to import. Shared helpers live in modules with names of their own."""
    offenders = [str(p.relative_to(REPO)) for p in sorted((REPO / "tests").rglob("test_*.py"))
                 if re.search(r"^\s*(from conftest import|import conftest)\b", p.read_text(), re.M)]
    assert offenders == []
