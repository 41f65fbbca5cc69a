"""Early learning at two control periods, side by side (the fidelity measurement of the
robot step, README "Differences from the original release").

Give two run roots trained with the same flags except ``--substeps`` (e.g. 20, ours, and
100, the 2021 release's), each holding ``eta<E>-tau<T>/seed<N>/progress.csv``. For every
run found in both, per epoch: the final-goal test rate and each guided rate by both
success rules (ours / the release's), and the wall time of that epoch (``wall_s`` is
cumulative in progress.csv). Whether learning
"differs qualitatively" stays a judgement; this prints the numbers it rests on.

    .venv/bin/python benchmarks/compare_control_period.py /work/meas/cp20 /work/meas/cp100
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from a2.runs.folder import read_info


def runs_in(root: Path) -> dict[str, Path]:
    """``eta<E>-tau<T>/seed<N>`` -> its progress file (finished, or still training)."""
    found = {}
    for pattern in ("*/seed*/progress.csv", "*/seed*/progress.partial.csv"):
        for path in sorted(root.glob(pattern)):
            found.setdefault(str(path.parent.relative_to(root)), path)
    return found


def substeps_of(run_dir: Path) -> int | str:
    info, _ = read_info(run_dir)
    return (info or {}).get("env", {}).get("n_substeps", "?")


def rate_columns(header: list[str]) -> list[str]:
    return ["test_success"] + sorted(c for c in header if c.startswith("demo_success_"))


def cell(row: dict[str, str], col: str) -> str:
    ours, release = row.get(col, ""), row.get("release_" + col, "")
    fmt = lambda v: f"{float(v):.3f}" if v else "-"  # noqa: E731
    return f"{fmt(ours)}/{fmt(release)}"


def epoch_wall(rows: list[dict[str, str]], e: int) -> float | None:
    """Seconds epoch ``e`` (0-based) took: the step of the cumulative ``wall_s``."""
    if e >= len(rows) or not rows[e].get("wall_s"):
        return None
    return float(rows[e]["wall_s"]) - (float(rows[e - 1]["wall_s"]) if e else 0.0)


def table(key: str, a: Path, b: Path) -> list[str]:
    """One run's epochs at both periods."""
    rows = [list(csv.DictReader(p.open())) for p in (a, b)]
    cols = rate_columns(list(rows[0][0]) if rows[0] else [])
    na, nb = substeps_of(a.parent), substeps_of(b.parent)
    lines = [f"{key}: substeps {na} | {nb}   (each rate: ours/release's)",
             "  epoch | " + " | ".join(cols) + " | wall_s"]
    for e in range(max(len(rows[0]), len(rows[1]))):
        parts = []
        for r in rows:
            row = r[e] if e < len(r) else {}
            wall = epoch_wall(r, e)
            parts.append(" ".join(cell(row, c) for c in cols) + (f" {wall:.0f}s" if wall is not None else " -"))
        lines.append(f"  {e + 1:>5} | " + "  ||  ".join(parts))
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
        print("\n".join(table(key, a[key], b[key])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
