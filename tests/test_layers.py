"""The layer rule of docs/architecture.md: every import of every module of a2/ (those inside
functions too) goes to its own layer or to one its layer may use."""

import ast
from pathlib import Path

A2 = Path(__file__).resolve().parents[1] / "a2"

LAYERS = {
    "base": ("a2.errors", "a2.files"),
    "core": ("a2.config", "a2.nets", "a2.normalizer", "a2.explore", "a2.buffer", "a2.demo", "a2.agents",
             "a2.episode", "a2.loop"),
    "envs": ("a2.envs",),
    "runs": ("a2.runs",),
    "commands": ("a2.cli", "a2.render", "a2.__main__"),
}
MAY_USE = {"base": set(), "core": {"base"}, "envs": {"base"}, "runs": {"base"},
           "commands": set(LAYERS) - {"commands"}}


def layer_of(module: str) -> str | None:
    for layer, prefixes in LAYERS.items():
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return layer
    return None


def modules():
    for path in sorted(A2.rglob("*.py")):
        parts = path.relative_to(A2.parent).with_suffix("").parts
        yield ".".join(parts[:-1] if parts[-1] == "__init__" else parts), path


def a2_imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return {m for m in found if m == "a2" or m.startswith("a2.")}


def test_every_module_has_a_layer():
    assert [m for m, _ in modules() if m != "a2" and layer_of(m) is None] == []


def test_imports_run_one_way_between_layers():
    bad = []
    for module, path in modules():
        mine = layer_of(module)
        for dep in a2_imports(path):
            theirs = layer_of(dep)
            if mine is not None and theirs is not None and theirs != mine and theirs not in MAY_USE[mine]:
                bad.append(f"{module} ({mine}) imports {dep} ({theirs})")
    assert bad == []


def test_the_rule_sees_an_upward_import(tmp_path):
    """The check itself: an import from the commands layer inside a core function is found."""
    bad = tmp_path / "m.py"
    bad.write_text("def f():\n    from a2.cli.train import identity\n")
    assert a2_imports(bad) == {"a2.cli.train"} and "commands" not in MAY_USE[layer_of("a2.loop")]
