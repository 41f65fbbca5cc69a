"""The source files a workflow rule's results depend on beyond its own script.

Snakemake reruns a job when its script's code changes, but the scripts are thin callers: the
logic lives in this package, which Snakemake does not see. So each rule lists the modules its
script runs, found here by reading their imports, as inputs: editing ``plot`` redraws the
figures (as editing the plotting script did when the logic was in it), and no list of
modules is kept by hand to go stale.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
PREFIX = "a2.experiments"


def package_imports(path: Path) -> list[str]:
    """The modules of this package that the Python file ``path`` imports itself (at any depth of
    its code): a module of the package, or a workflow script."""
    found = []
    for node in ast.walk(ast.parse(Path(path).read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module == PREFIX:
            found += [a.name for a in node.names]  # `from a2.experiments import claims_spec`
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").startswith(PREFIX + "."):
            found.append(node.module.split(".")[2])
        elif isinstance(node, ast.Import):
            found += [a.name.split(".")[2] for a in node.names if a.name.startswith(PREFIX + ".")]
    return [m for m in found if (PACKAGE / f"{m}.py").exists()]  # CHECKOUT and such are no modules


def imported_modules(*modules: str) -> set[str]:
    """``modules`` and every module of this package they import, directly or through another."""
    seen: set[str] = set()
    todo = list(modules)
    while todo:
        module = todo.pop()
        if module not in seen:
            seen.add(module)
            todo += package_imports(PACKAGE / f"{module}.py")
    return seen


def sources(*modules: str) -> list[str]:
    """Absolute paths of ``modules`` and of what they import, sorted: a rule's code inputs."""
    return sorted(str(PACKAGE / f"{m}.py") for m in imported_modules(*modules))
