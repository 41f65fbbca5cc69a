"""Compute-cost table (rule cost): core-hours per task x agent, measured at the scale that
ran and estimated for every scale from config/cost_table.csv (the core engineer's
benchmark), with the projected paper-scale total.

Measured per run: the last ``wall_s`` of its progress.csv (the wall time of the batch it
was trained in) x threads / the batch's size (run.json ``batch.size``), i.e. the run's
share of the batch's core time; peak memory likewise from run.json where recorded.
"""


import sys
from pathlib import Path

import pandas as pd

from a2.runs.folder import read_info

sys.path.insert(0, str(Path(__file__).resolve().parent))
import figspec  # noqa: E402
from scriptlog import open_log  # noqa: E402


def measured(progress_files: list[tuple[str, str, str]], threads: int) -> pd.DataFrame:
    """(task, agent, progress.csv path) of finished runs -> per-run core seconds and memory."""
    rows = []
    for task, agent, path in progress_files:
        p = pd.read_csv(path)
        if p.empty or "wall_s" not in p:
            continue
        info = read_info(Path(path).parent)[0] or {}
        size = int((info.get("batch") or {}).get("size", 1))
        rss = (info.get("finished") or {}).get("peak_rss_mb_per_run", float("nan"))
        rows.append(dict(task=task, agent=agent, seconds=float(p["wall_s"].iloc[-1]) / size,
                         max_rss_mb=float(rss)))
    df = pd.DataFrame(rows, columns=["task", "agent", "seconds", "max_rss_mb"])
    df["core_hours"] = df["seconds"] * threads / 3600.0
    return df


def cost_tables(runs: list[figspec.Run], scale: str, bench: pd.DataFrame, table: dict,
                threads: int) -> tuple[pd.DataFrame, dict]:
    pairs = sorted({(r.task, r.agent) for r in runs})
    grid_count = pd.Series([(r.task, r.agent) for r in runs]).value_counts()
    rows = []
    for task, agent in pairs:
        n = int(grid_count[(task, agent)])
        m = bench[(bench.task == task) & (bench.agent == agent)]
        row = dict(task=task, agent=agent, runs_in_grid=n, measured_scale=scale, measured_runs=len(m),
                   measured_s_per_run=m.seconds.mean() if len(m) else float("nan"),
                   measured_core_hours=m.core_hours.sum() if len(m) else float("nan"),
                   measured_max_rss_mb=m.max_rss_mb.max() if len(m) else float("nan"))
        for s in figspec.SCALES:
            t = figspec.cost_row(table, task, agent, s) or {}  # paper-sized epochs: from the paper row
            sec = t.get("seconds_per_run", float("nan"))
            row[f"{s}_s_per_run_table"] = sec
            row[f"{s}_core_hours_table"] = sec * n * threads / 3600.0
        rows.append(row)
    df = pd.DataFrame(rows)
    totals = {"measured_core_hours": df.measured_core_hours.sum(min_count=1)}
    for s in figspec.SCALES:
        col = df[f"{s}_core_hours_table"]
        totals[f"{s}_core_hours_table"] = col.sum() if col.notna().all() else float("nan")
    return df, totals


def markdown(df: pd.DataFrame, totals: dict, scale: str, have_table: bool) -> str:
    def f(x, nd=2):
        return "-" if pd.isna(x) else f"{x:,.{nd}f}"

    out = [f"# Compute cost ({scale} scale measured; all scales estimated)", "",
           "Measured = each finished run's share of its batch's wall time x threads (progress.csv, run.json). "
           "Estimated = seconds_per_run from config/cost_table.csv x runs in the grid.", ""]
    if not have_table:
        out += ["config/cost_table.csv is missing: estimates are unavailable.", ""]
    out += ["| task | agent | runs | measured s/run | measured core-h | smoke core-h (est.) | "
            "quick core-h (est.) | paper core-h (est.) |", "|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        out.append(f"| {r.task} | {r.agent} | {r.runs_in_grid} | {f(r.measured_s_per_run, 1)} | "
                   f"{f(r.measured_core_hours, 3)} | {f(r.smoke_core_hours_table)} | "
                   f"{f(r.quick_core_hours_table)} | {f(r.paper_core_hours_table)} |")
    out.append(f"| **total** | | {int(df.runs_in_grid.sum())} | | {f(totals['measured_core_hours'], 3)} | "
               f"{f(totals['smoke_core_hours_table'])} | {f(totals['quick_core_hours_table'])} | "
               f"{f(totals['paper_core_hours_table'])} |")
    paper = totals["paper_core_hours_table"]
    n = int(df.runs_in_grid.sum())
    out += ["", f"Projected paper-scale total for these {n} runs: "
            + (f"{paper:,.0f} core-hours." if not pd.isna(paper) else "unavailable (cost table lacks paper rows).")]
    return "\n".join(out) + "\n"


def _main(smk) -> None:
    log = open_log(smk)
    threads = int(smk.params.threads)
    runs = [figspec.Run(*r) for r in smk.params.runs]
    done = [(r.task, r.agent, r.progress(smk.wildcards.scale)) for r in runs
            if Path(r.progress(smk.wildcards.scale)).exists()]
    bench = measured(done, threads)
    table = figspec.read_cost_table(smk.input.table[0]) if smk.input.table else {}
    df, totals = cost_tables(runs, smk.wildcards.scale, bench, table, threads)
    df.to_csv(smk.output.csv, index=False, float_format="%.6g")
    Path(smk.output.md).write_text(markdown(df, totals, smk.wildcards.scale, bool(table)))
    print(f"{len(bench)} finished runs measured; totals {totals}", file=log)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
