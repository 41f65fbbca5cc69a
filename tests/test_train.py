"""``a2 train``: flag errors, outputs, finished reruns, determinism and resume after SIGKILL."""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from a2.cli import main

BASE = ["--task", "pointreach", "--agent", "ddpg", "--eta", "0.5", "--tau", "0.3", "--seed", "11",
        "--scale", "smoke"]
WALL = {"wall_s"}


def read(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k not in WALL} for r in csv.DictReader(f)]


def cli(*args):
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    return subprocess.Popen([sys.executable, "-m", "a2", "train", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.mark.parametrize("flags,msg", [
    (["--task", "griddoorkey15", "--agent", "ddpg"], "use --agent dqn for grid tasks"),
    (["--task", "chestpush", "--agent", "dqn"], "use --agent ddpg or --agent sac"),
    (["--task", "nope", "--agent", "dqn"], "unknown --task"),
    (["--task", "chestpush", "--agent", "ppo"], "unknown --agent"),
    (["--task", "chestpush", "--agent", "sac", "--eta", "1.5"], "--eta must be in [0, 1]"),
    (["--task", "chestpush", "--agent", "sac", "--tau", "0"], "--tau must be in (0, 1]"),
    (["--task", "chestpush", "--agent", "sac", "--tau", "1.2"], "--tau must be in (0, 1]"),
    (["--task", "chestpush", "--agent", "sac", "--scale", "huge"], "unknown --scale"),
    (["--task", "chestpush", "--agent", "sac", "--device", "tpu"], "unknown --device"),
    (["--task", "chestpush", "--agent", "sac", "--threads", "0"], "--threads"),
    (["--task", "chestpush", "--agent", "sac", "--seed", "-1"], "seed must be in [0, 4294967295]"),
    (["--task", "chestpush", "--agent", "sac", "--seed", str(2**32)], "seed must be in [0, 4294967295]"),
    (["--task", "chestpush", "--agent", "sac", "--seeds", "11,x"], "seed must be a whole number"),
    (["--task", "chestpush", "--agent", "sac", "--seeds", "11,11"], "asked for twice"),
    (["--task", "chestpush", "--agent", "sac", "--seeds", "11", "--seed", "3"], "cannot be combined"),
    (["--task", "chestpush", "--agent", "sac", "--run", "eta=2,seed=1"], "eta must be in [0, 1]"),
    (["--task", "chestpush", "--agent", "sac", "--run", "eta=0.5"], "seed=N is missing"),
    (["--task", "chestpush", "--agent", "sac", "--run", "eta=0.5,sed=1"], "expected eta=E,tau=T,seed=N"),
    (["--task", "chestpush", "--agent", "sac", "--eta", "0.5", "--run", "seed=1"], "inside each --run"),
])
def test_bad_flags_fail_before_any_work(tmp_path, capsys, flags, msg):
    out = tmp_path / "run"
    assert main(["train", *flags, "--out", str(out)]) == 2
    assert msg in capsys.readouterr().err
    assert not out.exists()


def test_outputs_finished_rerun_and_config_mismatch(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", *BASE, "--out", str(out)]) == 0
    rows = read(out / "progress.csv")
    assert [r["epoch"] for r in rows] == ["1", "2"]
    for col in ["env_steps", "grad_steps", "test_success", "demo_success_0", "demo_success_1",
                "ae_rate_0", "ae_rate_1", "eps_0", "eps_1", "sigma_0", "sigma_1", "loss_critic",
                "loss_actor"]:
        assert col in rows[0]
    assert not (out / "progress.partial.csv").exists() and not (out / "checkpoint.pt").exists()
    info = json.loads((out / "run.json").read_text())
    assert info["seed"] == 11 and info["scale"] == "smoke" and info["eta"] == 0.5 and info["tau"] == 0.3
    assert info["agent_config"]["gamma"] == 0.98 and info["loop"]["her_k"] == 4
    assert "torch" in info["versions"] and "git_commit" in info
    capsys.readouterr()
    assert main(["train", *BASE, "--out", str(out)]) == 0
    assert "already finished" in capsys.readouterr().out
    bad = [a if a != "0.5" else "0.25" for a in BASE]
    assert main(["train", *bad, "--out", str(out)]) == 2
    assert "different configuration" in capsys.readouterr().err


def test_sac_alpha_column(tmp_path):
    out = tmp_path / "sac"
    flags = [a if a != "ddpg" else "sac" for a in BASE]
    assert main(["train", *flags, "--out", str(out)]) == 0
    r = read(out / "progress.csv")[0]
    assert float(r["alpha"]) > 0 and "std_scale_1" in r


def test_determinism_and_resume_after_sigkill(tmp_path):
    flags = [*BASE, "--epochs", "15"]
    a, b = tmp_path / "a", tmp_path / "b"
    pa, pb = cli(*flags, "--out", str(a)), cli(*flags, "--out", str(b))
    assert pa.wait(120) == 0 and pb.wait(120) == 0, pa.stdout.read() + pb.stdout.read()
    ref = read(a / "progress.csv")
    assert len(ref) == 15 and read(b / "progress.csv") == ref  # same command + seed: same rows

    c = tmp_path / "c"
    pc = cli(*flags, "--out", str(c))
    partial = c / "progress.partial.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if partial.exists() and len(partial.read_text().splitlines()) >= 1 + 3:
            break
        time.sleep(0.05)
    pc.send_signal(signal.SIGKILL)
    pc.wait(30)
    assert not (c / "progress.csv").exists(), "killed run must not look finished"
    done = len(read(partial))
    assert 3 <= done < 15
    assert read(partial) == ref[:done]
    pr = cli(*flags, "--out", str(c))
    text = pr.communicate(timeout=120)[0]
    assert pr.returncode == 0, text
    assert "resuming" in text
    assert read(c / "progress.csv") == ref


# ------------------------------------------------------------------------------ batches
MIXED = ["--run", "eta=0.5,tau=0.3,seed=11", "--run", "eta=0,seed=22", "--run", "eta=0.75,seed=11"]
SOLO = [("eta0.5-tau0.3/seed11", ["--eta", "0.5", "--tau", "0.3", "--seed", "11"]),
        ("eta0-taunone/seed22", ["--eta", "0", "--seed", "22"]),
        ("eta0.75-taunone/seed11", ["--eta", "0.75", "--seed", "11"])]


@pytest.mark.parametrize("task,agent", [("pointgrid", "dqn"), ("pointreach", "ddpg"), ("pointreach", "sac")])
def test_batched_runs_equal_their_solo_runs(tmp_path, task, agent):
    common = ["--task", task, "--agent", agent, "--scale", "smoke", "--epochs", "3"]
    assert main(["train", *common, *MIXED, "--out", str(tmp_path / "batch")]) == 0
    for sub, flags in SOLO:
        assert main(["train", *common, *flags, "--out", str(tmp_path / "solo" / sub)]) == 0
        assert read(tmp_path / "batch" / sub / "progress.csv") == read(tmp_path / "solo" / sub / "progress.csv")
        info = json.loads((tmp_path / "batch" / sub / "run.json").read_text())
        solo = json.loads((tmp_path / "solo" / sub / "run.json").read_text())
        assert info["identity"] == solo["identity"] and info["batch"]["size"] == 3


def test_seeds_layout_and_finished_runs_are_skipped(tmp_path, capsys):
    common = ["--task", "pointreach", "--agent", "ddpg", "--scale", "smoke", "--eta", "0.5"]
    out = tmp_path / "v"
    assert main(["train", *common, "--seeds", "1,2", "--out", str(out)]) == 0
    assert (out / "seed1" / "progress.csv").exists() and (out / "seed2" / "progress.csv").exists()
    before = (out / "seed1" / "progress.csv").read_text()
    capsys.readouterr()
    assert main(["train", *common, "--seeds", "1,2,3", "--out", str(out)]) == 0  # only seed 3 trains
    text = capsys.readouterr().out
    assert text.count("already finished") == 2
    assert json.loads((out / "seed3" / "run.json").read_text())["batch"]["size"] == 1
    assert (out / "seed1" / "progress.csv").read_text() == before


def test_batch_resume_after_sigkill(tmp_path):
    flags = ["--task", "pointreach", "--agent", "sac", "--scale", "smoke", "--epochs", "12", *MIXED]
    ref, c = tmp_path / "ref", tmp_path / "c"
    assert cli(*flags, "--out", str(ref)).wait(180) == 0
    pc = cli(*flags, "--out", str(c))
    partial = c / SOLO[2][0] / "progress.partial.csv"
    deadline = time.time() + 120
    while time.time() < deadline:
        if partial.exists() and len(partial.read_text().splitlines()) >= 1 + 3:
            break
        time.sleep(0.05)
    pc.send_signal(signal.SIGKILL)
    pc.wait(30)
    assert not any((c / sub / "progress.csv").exists() for sub, _ in SOLO)
    pr = cli(*flags, "--out", str(c))
    text = pr.communicate(timeout=180)[0]
    assert pr.returncode == 0 and "resuming 3 run(s)" in text, text
    for sub, _ in SOLO:
        assert read(c / sub / "progress.csv") == read(ref / sub / "progress.csv")


def test_batch_on_cuda_when_a_gpu_is_present(tmp_path):
    torch = pytest.importorskip("torch")
    if not torch.cuda.is_available():
        pytest.skip("no CUDA GPU here: --device cuda is tested only where one exists")
    common = ["--task", "pointreach", "--agent", "sac", "--scale", "smoke", "--device", "cuda"]
    assert main(["train", *common, *MIXED, "--out", str(tmp_path / "gpu")]) == 0
    for sub, _ in SOLO:
        rows = read(tmp_path / "gpu" / sub / "progress.csv")
        assert len(rows) == 2 and json.loads((tmp_path / "gpu" / sub / "run.json").read_text())["device"] == "cuda"


def test_device_cuda_without_a_gpu_is_a_clear_error(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    assert main(["train", *BASE, "--device", "cuda", "--out", str(tmp_path / "x")]) == 2
    assert "torch sees no CUDA GPU" in capsys.readouterr().err
