"""Every benchmark script still runs against the current library (tiny sizes; no timing asserted)."""

import csv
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
    run("bench_cost.py", "--scales", "smoke", "--pairs", "griddoorkey15:dqn,pointreach:sac", "--out", str(out))
    rows = list(csv.DictReader(out.open()))
    assert [(r["task"], r["agent"], r["scale"]) for r in rows] == [("griddoorkey15", "dqn", "smoke"),
                                                                   ("pointreach", "sac", "smoke")]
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
