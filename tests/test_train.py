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
