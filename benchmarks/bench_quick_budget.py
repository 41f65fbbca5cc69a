"""How many paper epochs the grid panels need before the claims report tells AD from vanilla,
and what training every grid panel that far would cost (why `quick` trains only Fig. 4a's
GridDoorKey15 runs at paper-size epochs, 12 of them).

Reads the committed paper-scale runs (``results/paper/runs``, through the workflow's own
aggregation), cuts every curve after its first k epochs and evaluates the claims report's
C1 (AUC of AD minus vanilla) and C2 (final success of AD minus vanilla) checks on the cut
curves with the report's own rules (config/claims.yaml; config/config.yaml: final_epochs, min_effect).
For each Fig. 4 grid panel it prints the first k at which both checks support, then the cost
of training every grid run of the figure declaration for that many epochs: the runs of a
task x k x the median core-seconds per run-epoch that the committed runs of that task spent
in their first k epochs (wall_s x threads / batch size, as ``a2 status`` counts). A task
without committed runs is costed with the largest k found and the slowest measured task,
as a floor (larger grids have longer episodes). The robot runs of the DAG come on top.

    .venv/bin/python benchmarks/bench_quick_budget.py [--root .] [--max-epochs 30] [--budget-min 60 --cores 2]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from a2.experiments import claims, claims_spec, stats
from a2.experiments import tidy as aggregate
from a2.experiments.spec import load

REPO = Path(__file__).resolve().parents[1]


def first_supported_epoch(spec, tidy: pd.DataFrame, panel_id: str, cfg: dict, max_epochs: int) -> int | None:
    """Smallest k for which C1 and C2 both support on panel_id when curves stop at epoch k."""
    wanted = [c for c in claims_spec.load(spec)[0] if c.id in ("C1", "C2")]
    rules = claims.Rules(float(cfg["min_effect"]), float(cfg["equivalence_margin"]))
    for k in range(1, max_epochs + 1):
        cut = tidy[tidy["epoch"] <= k]
        if cut.empty:
            return None
        results = claims.evaluate(wanted, stats.per_seed(cut, int(cfg["final_epochs"])), rules)
        verdicts = [r.verdict for c in results for r in c.checks if r.spec.key == f"{c.spec.id}.{panel_id}"]
        if verdicts and all(v == claims.SUPPORTS for v in verdicts):
            return k
    return None


def run_epoch_seconds(root: Path, task: str, agent: str, epochs: int) -> float | None:
    """Median core-seconds per run-epoch over the first ``epochs`` epochs of the committed runs."""
    shares = []
    for prog in sorted((root / "results" / "paper" / "runs" / f"{task}-{agent}").glob("*/seed*/progress.csv")):
        info = json.loads((prog.parent / "run.json").read_text())
        wall = pd.read_csv(prog)["wall_s"].to_numpy(dtype=float)[:epochs]
        per_epoch = np.diff(wall, prepend=0.0)
        shares.extend(per_epoch * float(info.get("threads", 1)) / int(info.get("batch", {}).get("size", 1)))
    return float(np.median(shares)) if shares else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, default=REPO, help="repository whose results/paper/runs are read")
    ap.add_argument("--max-epochs", type=int, default=30, help="largest cut tried")
    ap.add_argument("--budget-min", type=float, default=60.0, help="wall-clock budget of the quick DAG")
    ap.add_argument("--cores", type=int, default=2, help="cores (Snakemake jobs of one thread) it may use")
    a = ap.parse_args()
    spec = load(a.root / "config" / "figures.yaml")
    cfg = yaml.safe_load((a.root / "config" / "config.yaml").read_text())
    seeds = [int(s) for s in cfg["seeds"]]
    grid = [p for p in spec.panels if p.kind == "grid"]
    need: dict[str, int | None] = {}
    for p in [p for p in grid if p.study == "general"]:
        tidy, _ = aggregate.aggregate_panel(spec, p.id, "paper", seeds, allow_partial=True, root=a.root)
        k = first_supported_epoch(spec, tidy, p.id, cfg, a.max_epochs) if len(tidy) else None
        need[p.task] = k
        seen = f"{tidy.groupby(['variant', 'seed']).ngroups} committed runs" if len(tidy) else "no committed runs"
        print(f"{p.id} {p.task}: C1 and C2 support from epoch {k if k else '-'} ({seen})")
    known = [k for k in need.values() if k]
    if not known:
        print("no grid panel separates within the committed epochs; nothing to cost")
        return
    runs = spec.runs(seeds, grid)
    total, slowest = 0.0, 0.0
    for task in sorted({r.task for r in runs}, key=lambda t: (len(t), t)):
        n, k = sum(r.task == task for r in runs), need.get(task) or max(known)
        sec = run_epoch_seconds(a.root, task, "dqn", k)
        floor = " (floor: no runs of this task)" if sec is None else ""
        sec = slowest if sec is None else sec
        slowest = max(slowest, sec)
        total += n * k * sec
        print(f"  {task}: {n} runs x {k} epochs x {sec:.1f} core-s = {n * k * sec / 3600:.2f} core-h{floor}")
    wall = total / a.cores / 60
    print(f"grid runs of a quick DAG with paper-size epochs: {total / 3600:.2f} core-h, {wall:.0f} min on "
          f"{a.cores} cores, against a budget of {a.budget_min:.0f} min ({wall / a.budget_min:.1f}x), "
          "robot runs not counted")


if __name__ == "__main__":
    main()
