"""``a2 train``: flag errors, outputs, finished reruns, determinism, resume after SIGKILL, and the
safety nets: --out checks, broken checkpoints and --restart, folder locks, Ctrl-C, progress lines."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from a2.cli import main
from a2.cli import records
from a2.runs import provenance

BASE = ["--task", "pointreach", "--agent", "ddpg", "--eta", "0.5", "--tau", "0.3", "--seed", "11",
        "--scale", "smoke"]
WALL = {"wall_s"}


def read(path):
    with open(path) as f:
        return [{k: v for k, v in r.items() if k not in WALL} for r in csv.DictReader(f)]


def kill_after_epochs(proc, partial, n):
    """SIGKILL ``proc`` once ``partial`` holds ``n`` epoch rows (or after two minutes)."""
    deadline = time.time() + 120
    while time.time() < deadline:
        if partial.exists() and len(partial.read_text().splitlines()) >= 1 + n:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)


def cli(*args):
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    return subprocess.Popen([sys.executable, "-m", "a2", "train", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)



@pytest.mark.slow
def test_train_with_several_threads_flushes_in_all_of_them(tmp_path):
    """`a2 train --threads 2` switches flushing on before torch starts its worker threads, so
    the Trainer's check finds every thread flushing and gives no warning."""
    import torch

    if not torch.set_flush_denormal(False):
        pytest.skip("this CPU cannot flush subnormal floats")
    proc = cli(*BASE, "--epochs", "1", "--threads", "2", "--out", str(tmp_path / "run"))
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0, out
    assert "intra-op threads do not flush" not in out and (tmp_path / "run" / "progress.csv").exists()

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
    (["--task", "griddoorkey15", "--agent", "dqn", "--substeps", "100"], "--substeps sets the control period"),
    (["--task", "chestpush", "--agent", "sac", "--substeps", "0"], "--substeps must be at least 1"),
])
def test_bad_flags_fail_before_any_work(tmp_path, capsys, flags, msg):
    out = tmp_path / "run"
    assert main(["train", "--scale", "smoke", *flags, "--out", str(out)]) == 2  # a later --scale wins
    assert msg in capsys.readouterr().err
    assert not out.exists()


def test_outputs_finished_rerun_and_config_mismatch(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", *BASE, "--out", str(out)]) == 0
    rows = read(out / "progress.csv")
    assert [r["epoch"] for r in rows] == ["1", "2"]
    for col in ["env_steps", "grad_steps", "test_success", "demo_success_0", "demo_success_1",
                "ae_rate_0", "ae_rate_1", "eps_0", "eps_1", "sigma_0", "sigma_1", "loss_critic",
                "loss_actor", "release_test_success", "release_demo_success_0", "release_demo_success_1"]:
        assert col in rows[0]
    assert not (out / "progress.partial.csv").exists() and not (out / "checkpoint.pt").exists()
    assert not (out / "run.partial.json").exists()
    info = json.loads((out / "run.json").read_text())
    assert info["seed"] == 11 and info["scale"] == "smoke" and info["eta"] == 0.5 and info["tau"] == 0.3
    assert info["agent_config"]["gamma"] == 0.98 and info["loop"]["her_k"] == 4
    assert "torch" in info["versions"] and "git_commit" in info
    import torch  # the CPU that trained it: the kernels' path decides the floats' last bits
    assert info["cpu"]["torch_capability"] == torch.backends.cpu.get_cpu_capability()
    assert set(info["cpu"]) == {"model", "vendor", "flags", "torch_capability", "kernel_env"}
    assert info["numerics"]["settings"]["A2_NUMERICS"] == "pinned"
    assert "cpu" not in info["identity"] and info["cpu_history"] == [{"from_epoch": 0, **info["cpu"]}]
    assert info["success_rule"] == "last_step" and "success_rule" not in info["identity"]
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


@pytest.mark.slow
def test_determinism_and_resume_after_sigkill(tmp_path):
    flags = [*BASE, "--epochs", "15"]
    a, b = tmp_path / "a", tmp_path / "b"
    pa, pb = cli(*flags, "--out", str(a)), cli(*flags, "--out", str(b))
    assert pa.wait(120) == 0 and pb.wait(120) == 0, pa.stdout.read() + pb.stdout.read()
    ref = read(a / "progress.csv")
    assert len(ref) == 15 and read(b / "progress.csv") == ref  # same command + seed: same rows

    c = tmp_path / "c"
    partial = c / "progress.partial.csv"
    kill_after_epochs(cli(*flags, "--out", str(c)), partial, 3)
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


# ------------------------------------------------------------------------------ safety nets
def test_scale_is_required(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["train", "--task", "pointreach", "--agent", "ddpg", "--out", str(tmp_path / "r")])
    assert stop.value.code == 2
    assert "the following arguments are required: --scale" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_out_that_cannot_be_a_folder_is_a_clear_error(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("not a folder")
    assert main(["train", *BASE, "--out", str(afile)]) == 2
    err = capsys.readouterr().err
    assert f"--out {afile} is an existing file, not a folder" in err and "Traceback" not in err
    seeds = [a for a in BASE if a not in ("--seed", "11")] + ["--seeds", "1,2"]
    for bad in (afile / "sub", "/proc/a2-no-such-folder"):
        assert main(["train", *seeds, "--out", str(bad)]) == 2
        err = capsys.readouterr().err
        assert f"--out {bad}: cannot create or write in this folder" in err
        assert "choose a folder you can write to" in err
    assert afile.read_text() == "not a folder"


def test_rerun_with_other_epochs_names_the_field(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", *BASE, "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["train", *BASE, "--epochs", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds a run of a different configuration (differs in: loop.epochs)" in err
    assert "use another --out or delete the folder" in err


@pytest.fixture(scope="module")
def good_checkpoint(tmp_path_factory):
    """Bytes of a real checkpoint.pt and the progress rows of the run that wrote it."""
    out = tmp_path_factory.mktemp("ref") / "run"
    assert main(["train", *BASE, "--keep-checkpoint", "--out", str(out)]) == 0
    return (out / "checkpoint.pt").read_bytes(), read(out / "progress.csv")


@pytest.mark.parametrize("damage", ["empty", "truncated", "garbage"])
def test_broken_checkpoint_stops_and_restart_moves_it_aside(tmp_path, capsys, good_checkpoint, damage):
    data = {"empty": b"", "truncated": good_checkpoint[0][: len(good_checkpoint[0]) // 2],
            "garbage": b"\x00not a checkpoint" * 50}[damage]
    out = tmp_path / "run"
    out.mkdir()
    (out / "checkpoint.pt").write_bytes(data)
    (out / "progress.partial.csv").write_text("epoch\n1\n")
    assert main(["train", *BASE, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'checkpoint.pt'} cannot be read" in err and "--restart" in err
    assert "Traceback" not in err and (out / "checkpoint.pt").read_bytes() == data  # untouched
    assert main(["train", *BASE, "--restart", "--out", str(out)]) == 0
    moved = sorted(p.name for p in out.glob("*.broken-*"))
    assert len(moved) == 2 and moved[0].startswith("checkpoint.broken-") and moved[0].endswith("Z.pt")
    assert moved[1].startswith("progress.partial.broken-") and moved[1].endswith(".csv")
    assert [p.read_bytes() for p in sorted(out.glob("checkpoint.broken-*"))] == [data]
    assert read(out / "progress.csv") == good_checkpoint[1]  # trained again from the start


def test_whole_batch_is_checked_and_restart_never_touches_a_finished_run(tmp_path, capsys):
    common = ["--task", "pointreach", "--agent", "ddpg", "--scale", "smoke", "--eta", "0.5"]
    out = tmp_path / "v"
    assert main(["train", *common, "--seeds", "1", "--out", str(out)]) == 0
    finished = (out / "seed1" / "progress.csv").read_bytes()
    for s in (2, 3):
        (out / f"seed{s}").mkdir()
        (out / f"seed{s}" / "checkpoint.pt").write_bytes(b"")
    capsys.readouterr()
    assert main(["train", *common, "--seeds", "1,2,3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(out / "seed2" / "checkpoint.pt") in err and str(out / "seed3" / "checkpoint.pt") in err
    assert main(["train", *common, "--seeds", "1,2,3", "--restart", "--out", str(out)]) == 0
    assert (out / "seed1" / "progress.csv").read_bytes() == finished
    assert not list((out / "seed1").glob("*.broken-*"))
    assert all((out / f"seed{s}" / "progress.csv").exists() for s in (2, 3))


def wait_for_epochs(partial, n, proc, timeout=120):
    deadline = time.time() + timeout
    while time.time() < deadline and proc.poll() is None:
        if partial.exists() and len(partial.read_text().splitlines()) >= 1 + n:
            return
        time.sleep(0.05)
    raise AssertionError(f"{partial} did not reach {n} epochs")


@pytest.mark.slow
def test_folder_lock_and_ctrl_c(tmp_path):
    out = tmp_path / "run"
    flags = [*BASE, "--epochs", "400", "--out", str(out)]
    first = cli(*flags)
    try:
        wait_for_epochs(out / "progress.partial.csv", 2, first)
        holder = json.loads((out / "train.lock").read_text())
        assert holder["pid"] == first.pid and "train" in holder["command"]
        second = cli(*flags)
        text = second.communicate(timeout=120)[0]
        assert second.returncode == 2, text
        assert f"is being trained by another process (pid {first.pid} on " in text
        assert "Traceback" not in text
        first.send_signal(signal.SIGINT)
        text = first.communicate(timeout=60)[0]
    finally:
        if first.poll() is None:
            first.kill()
    assert first.returncode == 130, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text
    last = text.strip().splitlines()[-1]
    assert last.startswith("a2 train: interrupted (Ctrl-C); the epoch in progress")
    assert "is lost. Rerun the same command to resume" in last and "last finished epoch" in last
    assert not (out / "progress.csv").exists() and (out / "checkpoint.pt").exists()
    # an unfinished run holds no run.json, so nothing in it passes for a result
    assert not (out / "run.json").exists() and (out / "run.partial.json").exists()
    saved = len(read(out / "progress.partial.csv"))
    again = cli(*flags)  # the same command resumes: the lock went with its holder
    try:
        said = [again.stdout.readline(), again.stdout.readline()]
    finally:
        again.kill()
        again.communicate(timeout=60)
    assert said[0].startswith("a2 train: pointreach / ddpg, scale smoke, 400 epochs: 1 run(s)"), said
    assert said[1].startswith(f"a2 train: resuming 1 run(s) after epoch {saved}/400"), said


@pytest.mark.slow
def test_sigterm_and_sigint_in_a_background_job_stop_cleanly(tmp_path):
    """SIGTERM (kill, scancel) and SIGINT sent to a job a shell started with SIGINT ignored
    (``cmd &`` in a script) both end the command with the resume line, not a dead process."""
    for sig, code, how in [(signal.SIGTERM, 143, "SIGTERM"), (signal.SIGINT, 130, "Ctrl-C")]:
        out = tmp_path / how
        flags = [*BASE, "--epochs", "400", "--out", str(out)]
        env = {**os.environ, "PYTHONHASHSEED": "0"}
        # the child starts with SIGINT ignored, as a background job of a script does
        proc = subprocess.Popen([sys.executable, "-m", "a2", "train", *flags], env=env, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
        try:
            wait_for_epochs(out / "progress.partial.csv", 1, proc)
            proc.send_signal(sig)
            text = proc.communicate(timeout=60)[0]
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == code, (how, text)
        assert "Traceback" not in text
        last = text.strip().splitlines()[-1]
        assert last.startswith(f"a2 train: interrupted ({how}); the epoch in progress"), last
        assert (out / "checkpoint.pt").exists()


def test_lock_holder_is_named_from_the_lock_file(tmp_path, capsys):
    import fcntl

    out = tmp_path / "run"
    out.mkdir()
    with open(out / "train.lock", "w") as fh:
        fh.write(json.dumps({"pid": 4242, "host": "nodeX", "command": "a2 train ...", "started": "then"}))
        fh.flush()
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert main(["train", *BASE, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "being trained by another process (pid 4242 on nodeX, since then, running: a2 train ...)" in err
    assert main(["train", *BASE, "--out", str(out)]) == 0  # free again once the holder has gone


def test_progress_inside_an_epoch_is_at_most_one_line_a_minute():
    from a2.cli.progress_lines import CycleReporter

    now, lines = [0.0], []
    rep = CycleReporter(epochs=10, cycles=50, episodes_per_cycle=16, runs=5, clock=lambda: now[0],
                        say=lines.append)
    rep.start_epoch(2)
    for k, t in enumerate([10, 30, 61, 100, 119, 125], start=1):
        now[0] = t
        rep(k)
    assert len(lines) == 2  # at t = 61 and t = 125
    assert lines[0] == ("  epoch 3/10: cycle 3/50, 3.9 episodes/s (5 run(s)); epoch ends in ~15.9 min, "
                        "run(s) in ~2.2 h")  # 61 s / 3 cycles x 47 left; + 7 epochs of 50 cycles
    assert lines[1].startswith("  epoch 3/10: cycle 6/50, ")
    rep.end_epoch()
    assert rep.epoch_seconds == [125]


def test_eta_follows_the_last_five_epochs_not_the_mean_since_the_start():
    """A busy first hour (tests beside a training) must not inflate the ETA for the rest."""
    from a2.cli.progress_lines import CycleReporter

    now, lines = [0.0], []
    rep = CycleReporter(epochs=20, cycles=10, episodes_per_cycle=16, runs=2, clock=lambda: now[0],
                        say=lines.append)
    assert rep.pace() is None
    for epoch, seconds in enumerate([500, 500, 500, 100, 120, 110, 100, 120]):
        rep.start_epoch(epoch)
        now[0] += seconds
        rep.end_epoch()
    assert rep.pace() == 110  # the last five: 100, 120, 110, 100, 120
    rep.start_epoch(8)
    now[0] += 61
    rep(5)  # half-way through epoch 9: 61 s left of it, then 11 epochs at 110 s
    assert lines[-1].endswith("epoch ends in ~61 s, run(s) in ~21.2 min")



def test_epoch_lines_name_the_rule_of_the_numbers_they_print():
    from a2.cli.progress_lines import test_words

    rows = [{"test_success": 0.2, "release_test_success": 0.734}, {"test_success": 0.0, "release_test_success": 0.5}]
    assert test_words(rows, "release") == "release_test_success=[0.73 0.50] (release rule)"
    assert test_words(rows, "last_step") == "test_success=[0.20 0.00] (last-step rule)"


def test_a_release_task_prints_and_shows_its_release_column(tmp_path, monkeypatch, capsys):
    """a2 train's epoch lines and a2 status give a release task's test success by its own rule."""
    import dataclasses

    from a2.envs import TASKS

    out = tmp_path / "r"
    flags = ["--task", "pointreach", "--agent", "ddpg", "--scale", "smoke", "--eta", "0.5", "--seed", "3"]
    assert main(["train", *flags, "--out", str(out)]) == 0
    first = capsys.readouterr().out
    assert "epoch 1/" in first and "test_success=[" in first and "(last-step rule)" in first
    monkeypatch.setitem(TASKS, "pointreach", dataclasses.replace(TASKS["pointreach"], success_rule="release"))
    assert main(["train", *flags, "--out", str(out / "release")]) == 0
    text = capsys.readouterr().out
    rows = read(out / "release" / "progress.csv")
    wanted = [f"release_test_success=[{float(r['release_test_success']):.2f}] (release rule)" for r in rows]
    assert [line.split(" ", 2)[2].split(" env_steps")[0] for line in text.splitlines()
            if line.startswith("epoch ")] == wanted
    assert main(["status", str(out / "release")]) == 0
    assert f"{float(rows[-1]['release_test_success']):.2f} (release rule)" in capsys.readouterr().out


def test_run_json_tells_which_commit_trained_which_epochs(tmp_path, monkeypatch, capsys):
    """A run resumed under another commit says so in run.json: each commit with its first epoch
    and the digest of the code on disk (here the same code, so the resume does not warn)."""
    import a2.cli.train as train

    out, flags = tmp_path / "run", [*BASE, "--epochs", "3"]
    real = train.train_batch

    def stop_after_one(trainer, todo, loop_cfg, session=None, until=None):
        real(trainer, todo, loop_cfg, session, until=1)
        raise train.Stopped(signal.SIGTERM)

    monkeypatch.setattr(provenance, "git_commit", lambda: "a" * 40)
    monkeypatch.setattr(provenance, "git_dirty", lambda: True)
    monkeypatch.setattr(train, "train_batch", stop_after_one)
    assert main(["train", *flags, "--out", str(out)]) == 143
    monkeypatch.setattr(train, "train_batch", real)
    monkeypatch.setattr(provenance, "git_commit", lambda: "b" * 40)
    monkeypatch.setattr(provenance, "git_dirty", lambda: False)
    monkeypatch.setattr(provenance, "_warned", {})
    capsys.readouterr()
    assert main(["train", *flags, "--out", str(out)]) == 0
    # same code on disk under another commit: the digest says it is the same code, no warning
    assert "warning" not in capsys.readouterr().err
    info = json.loads((out / "run.json").read_text())
    digest = provenance.code_digest()
    assert info["code_history"] == [
        {"from_epoch": 0, "git_commit": "a" * 40, "git_dirty": True, "code_digest": digest},
        {"from_epoch": 1, "git_commit": "b" * 40, "git_dirty": False, "code_digest": digest}]
    assert info["code_digest"] == digest and len(digest) == 16
    assert info["git_commit"] == "b" * 40 and info["resumed_from_epoch"] == 1


def git_checkout(tmp_path, monkeypatch):
    """A git repository holding a2/m.py and README.md, with a2.runs.provenance imported as if from its a2/;
    returns (repo, commit, first): ``commit(message)`` commits the working tree and gives the new
    hash, ``first`` is the hash of the initial commit."""
    import shutil


    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    repo = tmp_path / "repo"
    (repo / "a2").mkdir(parents=True)
    (repo / "a2" / "m.py").write_text("x = 1\n")
    (repo / "README.md").write_text("text\n")
    env = {**os.environ, "GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t"}
    subprocess.run(["git", "init", "-q"], cwd=repo, check=True, env=env)

    def commit(message: str) -> str:
        for cmd in (["add", "-A"], ["commit", "-qm", message]):
            subprocess.run(["git", *cmd], cwd=repo, check=True, env=env)
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True,
                              check=True).stdout.strip()

    first = commit("c")
    monkeypatch.setattr(provenance, "__file__", str(repo / "a2" / "runs" / "provenance.py"))  # as if installed there
    return repo, commit, first


def test_git_dirty_sees_uncommitted_code(tmp_path, monkeypatch):
    """git_dirty is True exactly when the checkout's a2/ differs from its commit."""

    repo, _, _ = git_checkout(tmp_path, monkeypatch)
    assert provenance.git_dirty() is False
    (repo / "README.md").write_text("other text\n")  # prose is not code
    assert provenance.git_dirty() is False
    (repo / "a2" / "m.py").write_text("x = 2\n")
    assert provenance.git_dirty() is True


def test_resume_warns_only_when_the_code_changed(tmp_path, monkeypatch, capsys):
    """code_changed_since compares a commit with the checkout's a2/ (uncommitted edits included);
    a resume warns when that differs, and stays quiet after a commit that changed no code."""

    repo, commit, first = git_checkout(tmp_path, monkeypatch)
    (repo / "README.md").write_text("results\n")  # a later commit of prose only
    commit("prose")
    assert provenance.code_changed_since(first) == []
    assert provenance.code_changed_since("f" * 40) is None
    folder = SimpleNamespace(path=Path("runs/x/seed11"))
    provenance.warn_if_code_changed(folder, {"git_commit": first, "git_dirty": False}, 4, provenance.code_digest())
    assert capsys.readouterr().err == ""
    (repo / "a2" / "m.py").write_text("x = 2\n")  # uncommitted code change
    (repo / "a2" / "new.py").write_text("y = 1\n")  # and a module git does not track yet
    assert provenance.code_changed_since(first) == ["a2/m.py", "a2/new.py"]
    assert provenance.code_changed_since("--output=x") is None and provenance.code_changed_since(None) is None
    monkeypatch.setattr(provenance, "_warned", {})
    provenance.warn_if_code_changed(folder, {"git_commit": first, "git_dirty": False}, 4, provenance.code_digest())
    provenance.warn_if_code_changed(SimpleNamespace(path=Path("runs/x/seed22")), {"git_commit": first}, 4, None)
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "runs/x/seed11 was trained up to epoch 4" in err[0]
    assert "differs in a2/m.py, a2/new.py" in err[0]
    assert err[1] == "a2 train: warning: runs/x/seed22 too (same code change as runs/x/seed11)"


def test_code_digest_tells_two_uncommitted_states_of_one_commit_apart(tmp_path, monkeypatch, capsys):
    """Two states of uncommitted code at the same commit share git_commit and git_dirty; their
    digests differ, so code_history records the second and the resume warns. Byte-identical
    code committed later (a results-only commit) is recorded too, without a warning."""

    repo, commit, first = git_checkout(tmp_path, monkeypatch)
    (repo / "a2" / "m.py").write_text("x = 2\n")
    one = {"git_commit": first, "git_dirty": True, "code_digest": provenance.code_digest()}
    (repo / "README.md").write_text("prose\n")  # prose is not code
    assert provenance.code_digest() == one["code_digest"]
    folder = SimpleNamespace(path=tmp_path / "run", info_file=tmp_path / "run.partial.json")
    folder.info_file.write_text(json.dumps({"code_history": [{"from_epoch": 0, **one}]}))
    (repo / "a2" / "m.py").write_text("x = 3\n")
    two = {"git_commit": first, "git_dirty": True, "code_digest": provenance.code_digest()}
    assert two["code_digest"] != one["code_digest"]
    assert provenance.code_history(folder, 4, two) == [{"from_epoch": 0, **one}, {"from_epoch": 4, **two}]
    assert "was trained up to epoch 4 by commit" in capsys.readouterr().err
    folder.info_file.write_text(json.dumps({"code_history": [{"from_epoch": 0, **two}]}))
    three = {"git_commit": commit("the same code, committed"), "git_dirty": False,
             "code_digest": provenance.code_digest()}
    assert provenance.code_history(folder, 8, three) == [{"from_epoch": 0, **two}, {"from_epoch": 8, **three}]
    assert capsys.readouterr().err == ""


def test_the_control_period_enters_the_identity_unless_it_is_the_legacy_one():
    """A robot run's period is part of its identity, except the 20 substeps (0.04 s) that every
    run had before it was an option, so those runs keep their identity; the default is now the
    release's 100 (0.2 s), which a run names whether it was asked for or not."""
    import a2.cli.train as train
    from a2.loop import RunSpec

    spec = RunSpec(11, 0.75, 0.3)
    ident = {n: records.identity(SimpleNamespace(task="chestpush", agent="ddpg", scale="early", epochs=None,
                                               substeps=n), spec) for n in (None, 20, 100)}
    assert "task_options" not in ident[20]
    assert ident[None] == ident[100] == {**ident[20], "task_options": {"n_substeps": 100}}
    for n, period in ((None, 0.2), (20, 0.04)):
        env = train.make_env("chestpush", **records.task_options(SimpleNamespace(task="chestpush", substeps=n)))
        assert env.unwrapped.control_period == pytest.approx(period)
        env.close()
    grid = SimpleNamespace(task="griddoorkey15", agent="dqn", scale="quick", epochs=None, substeps=None)
    assert records.task_options(grid) == {} and "task_options" not in records.identity(grid, spec)


def test_the_success_rule_enters_the_identity_of_adaptive_exploration_runs_only():
    """The rule changes training only through AE's guided rates: a robot ADAE run names the
    release's rule, a vanilla or AD run (both rules' columns recorded) is the same run under
    either and names none; the grid's rule is the default and never named."""
    from a2.loop import RunSpec

    def ident(task, agent, tau):
        args = SimpleNamespace(task=task, agent=agent, scale="early", epochs=None, substeps=None)
        return records.identity(args, RunSpec(11, 0.75, tau))

    assert ident("chestpush", "ddpg", 0.3)["success_rule"] == "release"
    assert "success_rule" not in ident("chestpush", "ddpg", None)
    assert "success_rule" not in ident("griddoorkey15", "dqn", 0.3)


def test_rows_from_older_code_keep_every_newer_column():
    """A run resumed from a checkpoint of older code: its early rows lack the newer columns."""
    import a2.cli.train as train

    text = train.rows_to_csv([{"epoch": 1, "test_success": 0.0}, {"epoch": 2, "test_success": 0.5,
                                                                    "release_test_success": 1.0}])
    assert text.splitlines() == ["epoch,test_success,release_test_success", "1,0.0,", "2,0.5,1.0"]


def test_committed_runs_keep_their_identity():
    """Every committed run folder is still recognised as the run of its flags by this code: its
    recorded identity equals the one `a2 train` computes now, so a rerun skips it as finished
    (or resumes it) instead of refusing it as another configuration. A new budget field or a
    default that moves would break this."""
    from a2.loop import RunSpec

    infos = sorted((Path(__file__).resolve().parents[1] / "results").glob("*/runs/*/*/seed*/run.json"))
    assert len(infos) >= 60
    for path in infos:
        info = json.loads(path.read_text())
        args = SimpleNamespace(task=info["task"], agent=info["agent"], scale=info["scale"], epochs=None)
        spec = RunSpec(int(info["seed"]), float(info["eta"]), info["tau"])
        assert records.identity(args, spec) == info["identity"], path


@pytest.mark.parametrize("writer, code, fix", [
    ("write_torch", "ENOSPC", "free space on the disk that holds it"),   # a full disk at a checkpoint
    ("write_text", "EROFS", "make it writable again"),                     # a folder gone read-only
])
def test_a_disk_fault_mid_run_names_the_folder_and_the_same_command_resumes_exactly(
        tmp_path, monkeypatch, capsys, writer, code, fix):
    import errno

    import a2.cli.train as train

    ref, out = tmp_path / "ref", tmp_path / "run"
    assert main(["train", *BASE, "--out", str(ref)]) == 0
    real, calls = getattr(train, writer), []

    def failing(path, *a, **kw):
        calls.append(path)
        if Path(path).name in ("checkpoint.pt", "progress.partial.csv") and \
                sum(Path(p).name == Path(path).name for p in calls) == 2:  # the second epoch's write
            raise OSError(getattr(errno, code), os.strerror(getattr(errno, code)),
                          str(Path(path).parent / f".{Path(path).name}.x.tmp"))
        return real(path, *a, **kw)

    monkeypatch.setattr(train, writer, failing)
    assert main(["train", *BASE, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"cannot write in {out}" in err and fix in err and "last good checkpoint (epoch 1," in err
    assert "Traceback" not in err and (out / "checkpoint.pt").exists() and not (out / "progress.csv").exists()
    monkeypatch.setattr(train, writer, real)
    assert main(["train", *BASE, "--out", str(out)]) == 0
    assert read(out / "progress.csv") == read(ref / "progress.csv")


def test_a_refused_device_leaves_no_folder(tmp_path, capsys):
    torch = pytest.importorskip("torch")
    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    out = tmp_path / "x"
    assert main(["train", *BASE, "--device", "cuda", "--out", str(out)]) == 2
    assert not out.exists()


def test_the_first_line_comes_at_once_and_says_what_trains(tmp_path, capsys):
    assert main(["train", *BASE, "--out", str(tmp_path / "run")]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == ("a2 train: pointreach / ddpg, scale smoke, 2 epochs: 1 run(s) in one batch "
                     "(eta=0.5 tau=0.3 seed=11)")


