"""How far the release's test-success rule is from ours on trained runs (docs/method.md section 9).

For each progress.csv given (runs trained by code that records both rules), per rate --
the final-goal test and each demonstration-guided test -- the largest difference over the
run's epochs between our rule (``test_success``, ``demo_success_i``) and the release's
(``release_test_success``, ``release_demo_success_i``), and the decision rule of the
fidelity measurement: where any rate of a task's runs differs by more than ``--margin``
(0.05), that task should follow the release's rule (``TaskSpec.success_rule``).

    .venv/bin/python benchmarks/compare_success_rules.py results/early/runs/chestpush-ddpg/*/seed11/progress.csv
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from a2.runs.folder import read_info


def rate_pairs(columns: list[str]) -> list[tuple[str, str]]:
    """(ours, release's) column pairs present in a progress.csv header."""
    pairs = [("test_success", "release_test_success")]
    pairs += [(c, "release_" + c) for c in columns if c.startswith("demo_success_")]
    return [(a, b) for a, b in pairs if a in columns and b in columns]


def differences(path: Path) -> dict[str, float]:
    """Largest |ours - release's| over the epochs, per rate of one run."""
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise SystemExit(f"{path}: no epochs")
    pairs = rate_pairs(list(rows[0]))
    if not pairs:
        raise SystemExit(f"{path}: no release_* columns; it was trained before both rules were recorded")
    return {a: max(abs(float(r[a]) - float(r[b])) for r in rows if r[a] and r[b]) for a, b in pairs}


def task_of(path: Path) -> str:
    """The run's task from its description (run.json, or run.partial.json while it trains)."""
    info, _ = read_info(path.parent)
    return str(info["task"]) if info and "task" in info else path.parent.parent.parent.name


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("progress", nargs="+", type=Path)
    ap.add_argument("--margin", type=float, default=0.05)
    args = ap.parse_args(argv)
    worst: dict[str, float] = {}
    for path in args.progress:
        diff = differences(path)
        task = task_of(path)
        worst[task] = max(worst.get(task, 0.0), *diff.values())
        print(f"{path}: " + ", ".join(f"{k} {v:.3f}" for k, v in diff.items()))
    for task, d in sorted(worst.items()):
        rule = "release" if d > args.margin else "last_step"
        print(f"{task}: largest difference {d:.3f} -> success_rule = {rule} (margin {args.margin})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
