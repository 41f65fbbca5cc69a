"""Early learning at two control periods, side by side (the fidelity measurement of the
robot step, README "Differences from the original release").

Give two run roots trained with the same flags except ``--substeps`` (e.g. 20, this artifact's
first, and 100, the 2021 release's and today's default), each holding ``eta<E>-tau<T>/seed<N>/`` run folders (``a2 train
--run``). For every run in both (their identities must agree but for the task options),
per epoch: the final-goal test rate and each guided rate by both success rules (ours /
the release's), and the wall time of that epoch (``wall_s`` is cumulative, and in a batch
it is the batch's time, so each side's batch size is printed). Whether learning "differs
qualitatively" stays a judgement; this prints the numbers it rests on.

    .venv/bin/python benchmarks/compare_control_period.py /work/meas/cp20 /work/meas/cp100
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from a2.runs.folder import read_info
from a2.runs.layout import PROGRESS, PROGRESS_PARTIAL


def runs_in(root: Path) -> dict[str, Path]:
    """``eta<E>-tau<T>/seed<N>`` -> its run folder (finished, or still training)."""
    found = {}
    for name in (PROGRESS, PROGRESS_PARTIAL):
        for path in sorted(root.glob(f"*/seed*/{name}")):
            found.setdefault(str(path.parent.relative_to(root)), path.parent)
    return found


def progress_of(run_dir: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Header and rows of the run's progress file (the finished one if there is one)."""
    path = run_dir / PROGRESS if (run_dir / PROGRESS).exists() else run_dir / PROGRESS_PARTIAL
    with path.open() as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


def described(run_dir: Path) -> tuple[dict, str]:
    """The run's identity without its task options, and how it was trained (substeps, batch)."""
    info, _ = read_info(run_dir)
    info = info or {}
    ident = {k: v for k, v in info.get("identity", {}).items() if k != "task_options"}
    how = f"substeps {info.get('env', {}).get('n_substeps', '?')}, batch of {info.get('batch', {}).get('size', '?')}"
    return ident, how


def rate(value: str) -> str:
    return f"{float(value):.3f}" if value else "-"


def epoch_wall(rows: list[dict[str, str]], e: int) -> float | None:
    """Seconds epoch ``e`` (0-based) took: the step of the cumulative ``wall_s``."""
    if e >= len(rows) or not rows[e].get("wall_s"):
        return None
    return float(rows[e]["wall_s"]) - (float(rows[e - 1]["wall_s"]) if e else 0.0)


def side(rows: list[dict[str, str]], e: int, cols: list[str]) -> str:
    """One epoch of one root: each rate as ours/release's, then the epoch's wall time."""
    row = rows[e] if e < len(rows) else {}
    wall = epoch_wall(rows, e)
    cells = [f"{rate(row.get(c, ''))}/{rate(row.get('release_' + c, ''))}" for c in cols]
    return " ".join(cells) + (f" {wall:.0f}s" if wall is not None else " -")


def table(key: str, a: Path, b: Path) -> list[str]:
    """One run's epochs at both periods."""
    (head_a, rows_a), (head_b, rows_b) = progress_of(a), progress_of(b)
    demos = sorted({c for c in head_a + head_b if c.startswith("demo_success_")})
    cols = ["test_success", *demos]
    block = " ".join(cols) + " wall_s"
    lines = [f"{key}: {described(a)[1]} | {described(b)[1]}   (each rate: ours/release's)",
             f"  epoch | {block}  ||  {block}"]
    for e in range(max(len(rows_a), len(rows_b))):
        lines.append(f"  {e + 1:>5} | {side(rows_a, e, cols)}  ||  {side(rows_b, e, cols)}")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root_a", type=Path)
    ap.add_argument("root_b", type=Path)
    args = ap.parse_args(argv)
    a, b = runs_in(args.root_a), runs_in(args.root_b)
    common = sorted(set(a) & set(b))
    if not common:
        raise SystemExit(f"no run is in both {args.root_a} and {args.root_b} (eta<E>-tau<T>/seed<N>)")
    for key in common:
        if described(a[key])[0] != described(b[key])[0]:
            raise SystemExit(f"{key}: the two runs differ in more than the task options "
                             "(compare run.json's identity); train both with the same flags but --substeps")
        print("\n".join(table(key, a[key], b[key])))
    for key in sorted(set(a) ^ set(b)):
        print(f"{key}: only in {args.root_a if key in a else args.root_b}, not compared")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
