"""The workflow's scripts are thin callers of a2.experiments (docs/architecture.md): each opens
its rule's log before anything else, stays short, and its rule lists every a2.experiments
module it runs as a ``code`` input, so that a change to the logic reruns the rule. No file of
the workflow reaches the library through sys.path."""

import ast
import re
from pathlib import Path

import pytest

from a2.experiments.sources import imported_modules, package_imports

REPO = Path(__file__).resolve().parents[2]
SCRIPTS = sorted((REPO / "workflow" / "scripts").glob("*.py"))
RULE_FILES = sorted((REPO / "workflow" / "rules").glob("*.smk"))


def script_rules() -> list[tuple[str, str, list[str]]]:
    """(rule, script file name, modules named by its experiment_code(...)) of every script rule."""
    out = []
    for path in RULE_FILES:
        for block in re.split(r"\n(?=rule \w+:)", path.read_text()):
            script = re.search(r'script:\s*"\.\./scripts/([\w.]+)"', block)
            if script:
                rule = re.match(r"rule (\w+):", block).group(1)
                code = re.search(r"code=experiment_code\(([^)]*)\)", block)
                names = re.findall(r'"(\w+)"', code.group(1)) if code else []
                out.append((rule, script.group(1), names))
    return out


def test_no_workflow_file_extends_sys_path():
    files = [REPO / "Snakefile", *RULE_FILES, *SCRIPTS]
    assert [str(f.relative_to(REPO)) for f in files if "sys.path" in f.read_text()] == []


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_a_script_opens_its_log_first_and_stays_short(script):
    """Before the log is open only the standard library and the log opener are imported, so an
    import error of the library (a missing extra, say) lands in the rule's log too."""
    body = [ast.unparse(node) for node in ast.parse(script.read_text()).body[1:]]  # after the docstring
    before = body[:body.index("log = open_log(smk)")]
    assert before[-2:] == ["from a2.experiments.scriptlog import open_log", "smk = snakemake"]
    assert all(line.startswith("from pathlib import") for line in before[:-2])
    assert len(script.read_text().splitlines()) <= 60


def test_every_script_rule_lists_the_modules_its_script_runs():
    rules = script_rules()
    assert {s for _, s, _ in rules} == {p.name for p in SCRIPTS}  # every script has its rule(s)
    for rule, script, names in rules:
        runs = set(package_imports(REPO / "workflow" / "scripts" / script)) - {"scriptlog"}
        assert runs and runs <= imported_modules(*names), (rule, script, sorted(runs), names)
