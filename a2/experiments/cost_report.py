"""Compute-cost table (rule tabulate_cost): core-hours per task x agent, measured at the scale
that ran and estimated for every scale from config/cost_table.csv (``estimates``), with the
projected paper-scale total.

Measured per run: each epoch's ``wall_s`` of its progress.csv (the wall time of the batch it
was trained in) x threads / that batch's size (run.json ``batch_history``), i.e. the run's
share of its batches' core time (``a2.runs.provenance.core_seconds``, at the threads the run
recorded); peak memory likewise from run.json where recorded. Divided by the run's epochs it
is the measured core-seconds per run-epoch, printed beside the cost table's solo seconds per
paper epoch: their ratio is what batching and the machine made of the table's estimate.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import pandas as pd

from a2.experiments.estimates import CostTable, cost_row, read_cost_table
from a2.experiments.grid import SCALES
from a2.runs.key import RunKey
from a2.runs.folder import read_info
from a2.runs.provenance import core_seconds


def measured(progress_files: list[tuple[str, str, str]], threads: int) -> pd.DataFrame:
    """(task, agent, progress.csv path) of finished runs -> per-run core seconds and memory.

    A run is charged the torch threads its run.json records (what it really occupied);
    ``threads``, the workflow's setting, only stands in for a run that recorded none."""
    rows = []
    for task, agent, path in progress_files:
        p = pd.read_csv(path)
        if p.empty or "wall_s" not in p:
            continue
        info = read_info(Path(path).parent)[0] or {}
        rss = (info.get("finished") or {}).get("peak_rss_mb_per_run", float("nan"))
        seconds = core_seconds({"threads": threads, **info}, [float(w) for w in p["wall_s"]])
        rows.append(dict(task=task, agent=agent, seconds=seconds, epochs=len(p), max_rss_mb=float(rss)))
    df = pd.DataFrame(rows, columns=["task", "agent", "seconds", "epochs", "max_rss_mb"])
    df["core_hours"] = df["seconds"] / 3600.0
    return df


def _pair_row(task: str, agent: str, n: int, m: pd.DataFrame, scale: str, table: CostTable,
              threads: int) -> dict[str, Any]:
    """One task x agent: its runs in the grid, what its finished runs ``m`` measured, and the
    table's estimate at every scale (paper-sized epochs derived from the paper row)."""
    row = dict(task=task, agent=agent, runs_in_grid=n, measured_scale=scale, measured_runs=len(m),
               measured_s_per_run=m.seconds.mean() if len(m) else float("nan"),
               measured_s_per_run_epoch=m.seconds.sum() / m.epochs.sum() if len(m) else float("nan"),
               paper_s_per_epoch_table=(cost_row(table, task, agent, "paper") or {}).get(
                   "seconds_per_epoch", float("nan")),
               measured_core_hours=m.core_hours.sum() if len(m) else float("nan"),
               measured_max_rss_mb=m.max_rss_mb.max() if len(m) else float("nan"))
    for s in SCALES:
        t = cost_row(table, task, agent, s) or {}
        sec = t.get("seconds_per_run", float("nan"))
        row[f"{s}_s_per_run_table"] = sec
        row[f"{s}_core_hours_table"] = sec * n * threads / 3600.0
    return row


def cost_tables(runs: list[RunKey], scale: str, bench: pd.DataFrame, table: CostTable,
                threads: int) -> tuple[pd.DataFrame, dict[str, float]]:
    """(one row per task x agent of the grid, the totals: measured and per scale's estimate;
    a scale's total is NaN when the table lacks any of its pairs)."""
    pairs = sorted({(r.task, r.agent) for r in runs})
    grid_count = pd.Series([(r.task, r.agent) for r in runs]).value_counts()
    rows = [_pair_row(task, agent, int(grid_count[(task, agent)]),
                      bench[(bench.task == task) & (bench.agent == agent)], scale, table, threads)
            for task, agent in pairs]
    df = pd.DataFrame(rows)
    totals = {"measured_core_hours": df.measured_core_hours.sum(min_count=1)}
    for s in SCALES:
        col = df[f"{s}_core_hours_table"]
        totals[f"{s}_core_hours_table"] = col.sum() if col.notna().all() else float("nan")
    return df, totals


def _number(x: float, nd: int = 2) -> str:
    """A table cell: thousands separated, ``nd`` decimals; '-' for an unknown number."""
    return "-" if pd.isna(x) else f"{x:,.{nd}f}"


def markdown(df: pd.DataFrame, totals: dict[str, float], scale: str, have_table: bool) -> str:
    """cost.md: the table, its totals and the projected paper-scale total."""
    f = _number
    out = [f"# Compute cost ({scale} scale measured; all scales estimated)", "",
           "Measured = each finished run's share of its batch's wall time x threads (progress.csv, run.json). "
           "Estimated = seconds_per_run from config/cost_table.csv x runs in the grid.", ""]
    if not have_table:
        out += ["config/cost_table.csv is missing: estimates are unavailable.", ""]
    out += ["Per run-epoch: the measured core-seconds (batch shares) against the table's seconds per "
            "paper epoch of a solo run.", ""]
    out += ["| task | agent | runs | measured runs | measured s/run | measured core-s per run-epoch | "
            "table s per paper epoch (solo) | measured core-h | smoke core-h (est.) | quick core-h (est.) | "
            "paper core-h (est.) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        out.append(f"| {r.task} | {r.agent} | {r.runs_in_grid} | {r.measured_runs} | "
                   f"{f(r.measured_s_per_run, 1)} | {f(r.measured_s_per_run_epoch, 1)} | "
                   f"{f(r.paper_s_per_epoch_table, 1)} | {f(r.measured_core_hours, 3)} | "
                   f"{f(r.smoke_core_hours_table)} | {f(r.quick_core_hours_table)} | {f(r.paper_core_hours_table)} |")
    out.append(f"| **total** | | {int(df.runs_in_grid.sum())} | {int(df.measured_runs.sum())} | | | | "
               f"{f(totals['measured_core_hours'], 3)} | {f(totals['smoke_core_hours_table'])} | "
               f"{f(totals['quick_core_hours_table'])} | {f(totals['paper_core_hours_table'])} |")
    paper = totals["paper_core_hours_table"]
    n = int(df.runs_in_grid.sum())
    out += ["", f"Projected paper-scale total for these {n} runs: "
            + (f"{paper:,.0f} core-hours." if not pd.isna(paper) else "unavailable (cost table lacks paper rows).")]
    return "\n".join(out) + "\n"


@dataclass
class CostReport:
    """What rule tabulate_cost writes (cost.csv, cost.md) and logs."""

    table: pd.DataFrame
    totals: dict[str, float]
    markdown: str
    measured_runs: int


def cost_report(runs: Iterable[RunKey], scale: str, cost_table: str | Path | None, threads: int) -> CostReport:
    """The cost report of the grid ``runs`` at ``scale`` (run folders relative to the working
    directory): its finished runs measured, every scale estimated from ``cost_table`` (None:
    no table, no estimates)."""
    runs = list(runs)
    done = [(r.task, r.agent, r.progress(scale)) for r in runs if Path(r.progress(scale)).exists()]
    bench = measured(done, threads)
    table = read_cost_table(cost_table) if cost_table else {}
    df, totals = cost_tables(runs, scale, bench, table, threads)
    return CostReport(df, totals, markdown(df, totals, scale, bool(table)), len(bench))
