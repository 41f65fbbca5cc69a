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


def test_the_library_needs_no_workflow_package():
    """a2 itself (training, status, render, ceilings) imports none of the workflow's extras."""
    import ast

    extras = {_name(r).replace("-", "_") for r in tomllib.loads((REPO / "pyproject.toml").read_text())[
        "project"]["optional-dependencies"]["workflow"]} | {"yaml", "snakemake"}
    used = set()
    for path in (REPO / "a2").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                used.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                used.add(node.module.split(".")[0])
    assert sorted(used & extras) == []
