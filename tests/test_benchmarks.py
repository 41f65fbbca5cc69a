"""Every benchmark script still runs against the current library (tiny sizes; no timing asserted)."""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def run(script, *args, cwd=None):
    proc = subprocess.run([sys.executable, str(BENCH / script), *args], capture_output=True, text=True,
                          timeout=600, cwd=cwd)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-3000:]
    return proc.stdout


def test_bench_cost_writes_the_cost_table(tmp_path):
    out = tmp_path / "cost.csv"
    text = run("bench_cost.py", "--scales", "smoke,quick", "--pairs", "griddoorkey15:dqn,pointreach:sac",
               "--out", str(out))
    assert "note: griddoorkey15/dqn at quick: no row (paper-sized epochs come from the paper row" in text
    rows = list(csv.DictReader(out.open()))
    # GridDoorKey15's quick epochs are the paper's: no row of their own (derived from the paper row)
    assert [(r["task"], r["agent"], r["scale"]) for r in rows] == [
        ("griddoorkey15", "dqn", "smoke"), ("pointreach", "sac", "smoke"), ("pointreach", "sac", "quick")]
    assert all(float(r["seconds_per_run"]) > float(r["seconds_per_epoch"]) > 0 for r in rows)


@pytest.mark.parametrize("script,args", [
    ("bench_agents.py", ["--iters", "3"]),
    ("bench_batched.py", ["--sizes", "2", "--cycles", "1", "--warmup", "0", "--agents", "dqn"]),
    ("bench_griddoorkey.py", ["--sizes", "15", "--steps", "200", "--episodes", "2", "--resets", "5"]),
    ("bench_robot.py", ["--episodes", "1", "--steps", "20", "--tasks", "chestpush"]),
    ("bench_denormal.py", ["--runs", "2", "--steps", "3", "--reps", "1"]),
])
def test_benchmark_runs_at_a_tiny_size(script, args, tmp_path):
    assert run(script, *args, cwd=tmp_path).strip()


def test_quick_budget_finds_the_first_epoch_the_claims_report_can_tell(tmp_path):
    """Fig. 4a runs where AD jumps to 1 at epoch 4 and vanilla stays at 0: C1 and C2 support
    from epoch 4 (epochs 1-3 learned nothing); the cost uses the runs' own wall clock (2 s per
    epoch for a 3-run batch), and tasks without runs are costed with that k and that rate."""
    (tmp_path / "config").mkdir()
    for f in ("figures.yaml", "config.yaml"):
        shutil.copy(BENCH.parent / "config" / f, tmp_path / "config" / f)
    for key, jump in (("eta0-taunone", None), ("eta0.75-taunone", 4), ("eta0.75-tau0.3", 4)):
        for seed in (11, 22, 33):
            d = tmp_path / f"results/paper/runs/griddoorkey15-dqn/{key}/seed{seed}"
            d.mkdir(parents=True)
            rows = ["epoch,env_steps,grad_steps,wall_s,test_success"]
            rows += [f"{e},{e},{e},{2.0 * e},{1.0 if jump and e >= jump else 0.0}" for e in range(1, 11)]
            (d / "progress.csv").write_text("\n".join(rows) + "\n")
            (d / "run.json").write_text(json.dumps({"threads": 1, "batch": {"size": 3}}))
    out = run("bench_quick_budget.py", "--root", str(tmp_path), "--max-epochs", "10").splitlines()
    assert "fig4a griddoorkey15: C1 and C2 support from epoch 4 (9 committed runs)" in out
    assert "fig4b griddoorkey25: C1 and C2 support from epoch - (no committed runs)" in out
    assert "  griddoorkey15: 15 runs x 4 epochs x 0.7 core-s = 0.01 core-h" in out
    assert "  griddoorkey25: 55 runs x 4 epochs x 0.7 core-s = 0.04 core-h (floor: no runs of this task)" in out
    assert out[-1].startswith("grid runs of a quick DAG with paper-size epochs: 0.06 core-h, 2 min on 2 cores")
