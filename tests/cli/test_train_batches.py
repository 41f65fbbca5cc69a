"""``a2 train`` with several runs in one batch: each run equal to its solo run, finished runs
skipped, resume after SIGKILL, stop signals while finishing, devices."""

import csv
import json
import os
import signal

import pytest

from a2.cli import main
from a2.runs import provenance
from train_helpers import BASE, read, kill_after_epochs, cli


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


def test_a_batch_reads_the_state_of_its_code_once(tmp_path, monkeypatch):
    """One batch is trained by one state of the code: its digest (a read of every module) and
    git's view are taken once per start and shared by every run's run.json."""

    calls = []
    real = provenance.code_digest
    monkeypatch.setattr(provenance, "code_digest", lambda: calls.append(1) or real())
    out = tmp_path / "v"
    common = ["--task", "pointgrid", "--agent", "dqn", "--scale", "smoke"]
    assert main(["train", *common, "--seeds", "1,2,3", "--out", str(out)]) == 0
    assert len(calls) == 1
    infos = [json.loads((out / f"seed{s}" / "run.json").read_text()) for s in (1, 2, 3)]
    assert {i["code_digest"] for i in infos} == {real()}
    assert all(i["code_history"] == [{"from_epoch": 0, **{k: i[k] for k in ("git_commit", "git_dirty",
                                                                              "code_digest")}}] for i in infos)


@pytest.mark.slow
def test_batch_resume_after_sigkill_brings_runs_level_first(tmp_path):
    """A SIGKILL can fall between two runs' checkpoints: the rerun trains the runs that are
    behind alone up to the others, then all together, and every run ends as if never killed."""
    flags = ["--task", "pointreach", "--agent", "sac", "--scale", "smoke", "--epochs", "12", *MIXED]
    ref, c = tmp_path / "ref", tmp_path / "c"
    assert cli(*flags, "--out", str(ref)).wait(180) == 0
    kill_after_epochs(cli(*flags, "--out", str(c)), c / SOLO[2][0] / "progress.partial.csv", 3)
    assert not any((c / sub / "progress.csv").exists() for sub, _ in SOLO)
    behind = c / SOLO[0][0]  # as if killed before this run's first checkpoint was written
    (behind / "checkpoint.pt").unlink()
    (behind / "progress.partial.csv").unlink()
    pr = cli(*flags, "--out", str(c))
    text = pr.communicate(timeout=180)[0]
    assert pr.returncode == 0 and "1 of the 3 run(s) stand at epoch 0" in text, text
    assert "resuming 3 run(s)" in text, text
    for sub, _ in SOLO:
        rows = read(c / sub / "progress.csv")
        assert rows == read(ref / sub / "progress.csv")
        with open(c / sub / "progress.csv") as fh:
            last_wall = float(list(csv.DictReader(fh))[-1]["wall_s"])
        finished = json.loads((c / sub / "run.json").read_text())["finished"]
        assert finished["wall_s"] == pytest.approx(last_wall, abs=1e-3)  # each run's own time
        assert not (c / sub / "checkpoint.pt").exists()
    # which batch trained which epochs: the run behind trained alone to epoch 3, then with the others
    sizes = {sub: [(h["from_epoch"], h["size"]) for h in json.loads((c / sub / "run.json").read_text())["batch_history"]]
             for sub, _ in SOLO}
    assert sizes == {SOLO[0][0]: [(0, 1), (3, 3)], SOLO[1][0]: [(0, 3), (3, 3)], SOLO[2][0]: [(0, 3), (3, 3)]}


def test_a_stop_signal_while_finishing_leaves_a_finished_run(tmp_path, monkeypatch):
    """SIGTERM arriving as the last files are written (here: as the envs close) must not turn
    a finished run into a failed command, which Snakemake would answer by deleting it."""
    import a2.cli.train as train

    real = train.make_env

    def make_env(task):
        env = real(task)
        close = env.close

        def close_after_a_signal():
            os.kill(os.getpid(), signal.SIGTERM)
            close()

        env.close = close_after_a_signal
        return env

    monkeypatch.setattr(train, "make_env", make_env)
    out = tmp_path / "run"
    assert main(["train", *BASE, "--out", str(out)]) == 0
    assert (out / "progress.csv").exists() and (out / "run.json").exists()
    assert not (out / "checkpoint.pt").exists() and not (out / "run.partial.json").exists()


def test_a_status_probe_does_not_stop_a_start(tmp_path):
    """``a2 status`` holds a shared lock on train.lock for an instant; a start waits it out."""
    import fcntl
    import threading

    out = tmp_path / "run"
    out.mkdir()
    with open(out / "train.lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
        threading.Timer(0.3, lambda: fcntl.flock(fh, fcntl.LOCK_UN)).start()
        assert main(["train", *BASE, "--out", str(out)]) == 0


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
