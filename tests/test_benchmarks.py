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
    ("bench_numerics.py", ["--sizes", "1", "--cycles", "1", "--warmup", "0", "--agents", "dqn"]),
    ("bench_griddoorkey.py", ["--sizes", "15", "--steps", "200", "--episodes", "2", "--resets", "5"]),
    ("bench_robot.py", ["--episodes", "1", "--steps", "20", "--tasks", "chestpush"]),
    ("bench_denormal.py", ["--runs", "2", "--steps", "3", "--reps", "1"]),
])
def test_benchmark_runs_at_a_tiny_size(script, args, tmp_path):
    assert run(script, *args, cwd=tmp_path).strip()


def test_quick_budget_finds_the_first_epoch_the_claims_report_can_tell(tmp_path):
    """Fig. 4a runs (5 seeds: with fewer the exact paired test cannot reach p <= 0.05) where AD
    jumps to 1 at epoch 4 and vanilla stays at 0: C1 and C2 support from epoch 4 (epochs 1-3
    learned nothing); the cost uses the runs' own wall clock (2 s per epoch for a 3-run batch),
    and tasks without runs are costed with that k and that rate."""
    (tmp_path / "config").mkdir()
    for f in ("figures.yaml", "config.yaml"):
        shutil.copy(BENCH.parent / "config" / f, tmp_path / "config" / f)
    for key, jump in (("eta0-taunone", None), ("eta0.75-taunone", 4), ("eta0.75-tau0.3", 4)):
        for seed in (11, 22, 33, 44, 55):
            d = tmp_path / f"results/paper/runs/griddoorkey15-dqn/{key}/seed{seed}"
            d.mkdir(parents=True)
            rows = ["epoch,env_steps,grad_steps,wall_s,test_success"]
            rows += [f"{e},{e},{e},{2.0 * e},{1.0 if jump and e >= jump else 0.0}" for e in range(1, 11)]
            (d / "progress.csv").write_text("\n".join(rows) + "\n")
            (d / "run.json").write_text(json.dumps({"threads": 1, "batch": {"size": 3}}))
    out = run("bench_quick_budget.py", "--root", str(tmp_path), "--max-epochs", "10").splitlines()
    assert "fig4a griddoorkey15: C1 and C2 support from epoch 4 (15 committed runs)" in out
    assert "fig4b griddoorkey25: C1 and C2 support from epoch - (no committed runs)" in out
    assert "  griddoorkey15: 15 runs x 4 epochs x 0.7 core-s = 0.01 core-h" in out
    assert "  griddoorkey25: 55 runs x 4 epochs x 0.7 core-s = 0.04 core-h (floor: no runs of this task)" in out
    assert out[-1].startswith("grid runs of a quick DAG with paper-size epochs: 0.06 core-h, 2 min on 2 cores")


def load_bench_gpu():
    """benchmarks/bench_gpu.py as a module (its functions, without running it), with torch on one
    thread as its main sets it (several threads on a busy box make the small kernels crawl)."""
    import importlib.util

    import torch

    torch.set_num_threads(1)

    if "bench_gpu" not in sys.modules:
        spec = importlib.util.spec_from_file_location("bench_gpu", BENCH / "bench_gpu.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules["bench_gpu"] = mod  # registered before running it, as an import does
        spec.loader.exec_module(mod)
    return sys.modules["bench_gpu"]


GPU_TINY = ["--device", "cpu", "--sizes", "1,2", "--steps", "2", "--warmup", "1", "--check-runs", "2",
            "--check-steps", "2", "--contention-procs", "2", "--contention-runs", "1", "--contention-steps", "2",
            "--epoch-cycles", "1", "--epoch-grad-steps", "2", "--epoch-runs", "2"]


def test_bench_gpu_runs_every_part_at_a_tiny_size_on_the_cpu(tmp_path):
    """CPU against CPU must agree bit for bit; every part reports, and the projection is recomputed
    from the JSON file alone (as on the development machine after a GPU run)."""
    out = run("bench_gpu.py", *GPU_TINY, "--json", str(tmp_path / "gpu.json"), cwd=tmp_path)
    assert "verdict: every agent agrees with the CPU" in out
    got = json.loads((tmp_path / "gpu.json").read_text())
    assert [(r["agent"], r["ok"], r["max_weight_gap"], r["max_loss_gap"]) for r in got["agreement"]] == [
        ("dqn", True, 0.0, 0.0), ("ddpg", True, 0.0, 0.0), ("sac", True, 0.0, 0.0)]
    assert all(r["f64_update_gap"] > 0 for r in got["agreement"])  # the float64 twin really is another computation
    assert sorted((r["agent"], r["runs"]) for r in got["throughput"]) == sorted(
        (a, R) for a in ("dqn", "ddpg", "sac") for R in (1, 2))
    assert set(got["contention"]["s_per_update"]) == {"dqn", "ddpg", "sac"}
    assert got["epoch"]["runs"] == 2 and not got["epoch"]["paper_sized"] and got["epoch"]["epoch_s"] > 0
    variant, solo = got["projection"]["groupings"]
    assert (variant["grouping"], solo["grouping"], solo["batch_sizes"]) == ("variant", "none", [1])
    assert variant["runs"] == solo["runs"] > 0 and "cpu, shared" in variant["scenarios"]
    bench = load_bench_gpu()
    assert bench.main(["--project-from", str(tmp_path / "gpu.json"), "--json", str(tmp_path / "again.json")]) == 0
    assert json.loads((tmp_path / "again.json").read_text())["projection"] == got["projection"]


TF32_MARGINS = """
import importlib.util, json, sys
import numpy as np, torch
torch.set_num_threads(1)
spec = importlib.util.spec_from_file_location("bench_gpu", sys.argv[1])
bench = importlib.util.module_from_spec(spec); spec.loader.exec_module(bench)
out = {}
for name in ("dqn", "ddpg", "sac"):
    cpu, f64, rough = (bench.build_agent(name, 1, "cpu") for _ in range(3))
    bench.to_float64(f64)
    start = bench.weights(cpu)
    batches = [bench.replay_batch(cpu, 100 + i) for i in range(2)]
    noise = np.random.default_rng(0)
    blurred = [{k: (v * (1 + 2**-11 * noise.standard_normal(v.shape))).astype(np.float32)
                if k in ("obs", "next_obs", "goal") else v for k, v in b.items()} for b in batches]
    l_cpu, l_64 = bench.take_steps(cpu, batches, False), bench.take_steps(f64, batches, True)
    l_rough = bench.take_steps(rough, blurred, False)
    w = bench.weights(cpu)
    out[name] = {"update": bench.update_gap(w, bench.weights(rough), start) / (10 * bench.update_gap(w, bench.weights(f64), start)),
                 "loss": bench.loss_gap(l_cpu, l_rough, True) / (10 * bench.loss_gap(l_cpu, l_64, True))}
print(json.dumps(out))
"""


def test_bench_gpu_tolerance_fails_tf32_sized_errors():
    """The device tolerance (10x the float32-float64 gap, bench_gpu's --factor 10) rejects what
    TF32 products would do: inputs rounded at 2^-11 move the update and the losses by more than
    twice the tolerance. Measured as bench_gpu runs, on the CPU's native paths (it is not an
    a2 command, so the numerics are not pinned for it; MKL's SSE2 branch widens the float32
    gap, and with it the tolerance), in a process of its own."""
    import os

    from a2 import numerics

    env = {k: v for k, v in os.environ.items() if k not in numerics.PINNED}
    got = subprocess.run([sys.executable, "-c", TF32_MARGINS, str(BENCH / "bench_gpu.py")], env=env,
                         capture_output=True, text=True, timeout=600)
    assert got.returncode == 0, got.stderr[-3000:]
    for name, margin in json.loads(got.stdout.strip().splitlines()[-1]).items():
        assert margin["update"] > 2 and margin["loss"] > 2, (name, margin)


def test_bench_gpu_sizes_and_cpu_work_cover_the_paper():
    """The written-out network input sizes are the envs' own, and benchmarks/cpu_work.csv has a row
    for every task x agent pair the projection needs."""
    from a2.envs import make

    bench = load_bench_gpu()
    for task, dims in (("griddoorkey15", bench.GRID_DIMS), ("chestpush", bench.ROBOT_DIMS)):
        env = make(task)
        sp = env.unwrapped.observation_space
        act = env.action_space.n if task.startswith("grid") else env.action_space.shape[0]
        assert (sp["observation"].shape[0], sp["desired_goal"].shape[0], act) == dims
        env.close()
    assert set(bench.read_cpu_work(bench.CPU_WORK)) >= set(bench.PAIRS)


def test_bench_gpu_measures_cpu_work(tmp_path):
    bench = load_bench_gpu()
    out = tmp_path / "work.csv"
    assert bench.main(["--cpu-work", "--pairs", "griddoorkey15:dqn", "--cpu-work-file", str(out)]) == 0
    assert list(bench.read_cpu_work(out)) == [("griddoorkey15", "dqn")]
    assert bench.read_cpu_work(out)[("griddoorkey15", "dqn")] > 0


def test_bench_gpu_without_cuda_exits_2_naming_the_fix(capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has a CUDA GPU")
    with pytest.raises(SystemExit) as e:
        load_bench_gpu().main(["--device", "cuda"])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and len(err.splitlines()) == 1
    assert "sees no CUDA GPU" in err and "--device cpu" in err


def test_bench_control_period_measures_both_periods(tmp_path):
    out = tmp_path / "period.json"
    text = run("bench_control_period.py", "--tasks", "chestpush", "--substeps", "20", "100",
               "--episodes", "1", "--json", str(out))
    rows = json.loads(out.read_text())
    assert [(r["task"], r["substeps"]) for r in rows] == [("chestpush", 20), ("chestpush", 100)]
    assert [r["control_period_s"] for r in rows] == pytest.approx([0.04, 0.2])
    assert all(r["solver_success"] == 1.0 and r["lead_max_cm"] >= r["lead_mean_cm"] > 0 for r in rows)
    # scored by the figures' rule for the task, with ours beside it
    assert {r["success_rule"] for r in rows} == {"release"} and all("solver_success_last_step" in r for r in rows)
    assert "chestpush: a step at 100 substeps costs" in text


def test_compare_success_rules_applies_the_decision_rule(tmp_path):
    def run_folder(name, ours, release):
        d = tmp_path / name
        d.mkdir()
        (d / "run.json").write_text(json.dumps({"task": name}))
        (d / "progress.csv").write_text(
            "epoch,test_success,demo_success_0,release_test_success,release_demo_success_0\n"
            + "".join(f"{e + 1},{o},{o},{o},{r}\n" for e, (o, r) in enumerate(zip(ours, release))))
        return str(d / "progress.csv")

    text = run("compare_success_rules.py", run_folder("near", [0.1, 0.5], [0.1, 0.53]),
               run_folder("far", [0.1, 0.5], [0.3, 0.5]))
    assert "near: largest difference 0.030 -> success_rule = last_step" in text
    assert "far: largest difference 0.200 -> success_rule = release" in text


def test_compare_control_period_sets_each_runs_epochs_side_by_side(tmp_path):
    def run_folder(root, substeps, rows, key="eta0.75-taunone/seed11", seed=11):
        d = tmp_path / root / key
        d.mkdir(parents=True)
        (d / "run.json").write_text(json.dumps({
            "identity": {"task": "chestpush", "seed": seed, **({"task_options": {"n_substeps": 100}}
                                                             if substeps == 100 else {})},
            "env": {"n_substeps": substeps}, "batch": {"size": 2}}))
        (d / "progress.csv").write_text(
            "epoch,wall_s,test_success,demo_success_0,release_test_success,release_demo_success_0\n"
            + "".join(f"{e + 1},{w},{t},{g},{t},{r}\n" for e, (w, t, g, r) in enumerate(rows)))

    run_folder("p20", 20, [(100, 0.0, 0.1, 0.2), (250, 0.1, 0.5, 0.9)])
    run_folder("p100", 100, [(300, 0.0, 0.0, 0.0)])
    run_folder("p100", 100, [(300, 0.0, 0.0, 0.0)], key="eta0-taunone/seed11")
    text = run("compare_control_period.py", str(tmp_path / "p20"), str(tmp_path / "p100"))
    lines = text.splitlines()
    assert lines[0] == ("eta0.75-taunone/seed11: substeps 20, batch of 2 | substeps 100, batch of 2   "
                        "(each rate: ours/release's)")
    assert lines[1] == "  epoch | test_success demo_success_0 wall_s  ||  test_success demo_success_0 wall_s"
    assert lines[2] == "      1 | 0.000/0.000 0.100/0.200 100s  ||  0.000/0.000 0.000/0.000 300s"
    assert lines[3] == "      2 | 0.100/0.100 0.500/0.900 150s  ||  -/- -/- -"
    assert lines[4] == f"eta0-taunone/seed11: only in {tmp_path / 'p100'}, not compared"

    run_folder("q100", 100, [(300, 0.0, 0.0, 0.0)], seed=22, key="eta0.75-taunone/seed11")
    proc = subprocess.run([sys.executable, str(BENCH / "compare_control_period.py"), str(tmp_path / "p20"),
                           str(tmp_path / "q100")], capture_output=True, text=True)
    assert proc.returncode == 1 and "differ in more than the task options" in proc.stderr
