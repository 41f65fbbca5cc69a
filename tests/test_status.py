"""``a2 status``: the state of every run folder of a tree, on folders made by hand."""

from __future__ import annotations

import fcntl
import json
import zipfile
from pathlib import Path

import pytest

from a2.cli import main
from a2.cli.status import find_runs, inspect, table

HEADER = "epoch,env_steps,grad_steps,wall_s,test_success\n"


def make_run(folder: Path, epochs: int = 10, batch: int = 2, rows: int = 0, final: bool = False,
             wall_per_epoch: float = 360.0, checkpoint: bytes | None = None) -> Path:
    """A run folder as a2 train leaves it: run.json (finished) or run.partial.json, progress
    rows, maybe a checkpoint."""
    folder.mkdir(parents=True)
    (folder / ("run.json" if final else "run.partial.json")).write_text(json.dumps({"epochs": epochs, "threads": 1,
                                                 "batch": {"size": batch, "runs": []}}))
    body = "".join(f"{e},{e * 10},{e * 5},{e * wall_per_epoch},{e / 10}\n" for e in range(1, rows + 1))
    (folder / ("progress.csv" if final else "progress.partial.csv")).write_text(HEADER + body)
    if checkpoint is not None:
        (folder / "checkpoint.pt").write_bytes(checkpoint)
    return folder


def zip_bytes(tmp_path: Path) -> bytes:
    """A stand-in for a good checkpoint: torch.save writes a zip archive."""
    path = tmp_path / "ok.zip"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("archive/data.pkl", b"state")
    return path.read_bytes()


@pytest.fixture
def tree(tmp_path):
    root = tmp_path / "results"
    good = zip_bytes(tmp_path)
    make_run(root / "quick/runs/a/seed1", rows=10, final=True)
    make_run(root / "quick/runs/a/seed2", rows=4, checkpoint=good)
    make_run(root / "quick/runs/a/seed3", rows=3, checkpoint=good)
    make_run(root / "quick/runs/b/seed1", rows=2, checkpoint=b"")
    bad = root / "quick/runs/b/seed2"
    bad.mkdir(parents=True)
    (bad / "run.json").write_text("{not json")
    (root / "quick/logs").mkdir()  # not a run folder: ignored
    return root


def test_spent_core_hours_follow_the_batch_that_trained_each_epoch(tmp_path):
    """A run begun in a batch of 3 and resumed alone is charged a third of its first epochs only."""
    run = make_run(tmp_path / "r", epochs=10, batch=1, rows=4)
    info = json.loads((run / "run.partial.json").read_text())
    info["batch_history"] = [{"from_epoch": 0, "size": 3, "runs": []}, {"from_epoch": 2, "size": 1, "runs": []}]
    (run / "run.partial.json").write_text(json.dumps(info))
    got = inspect(run)
    # 2 x 360 s / 3 + 2 x 360 s = 960 s; the rate so far (240 s per epoch) for the 6 epochs left
    assert got.spent_h == pytest.approx(960 / 3600) and got.left_h == pytest.approx(6 * 240 / 3600)


def test_every_state_is_told_apart(tree):
    seed3 = tree / "quick/runs/a/seed3"
    with open(seed3 / "train.lock", "w") as fh:
        fh.write(json.dumps({"pid": 777, "host": "h", "command": "a2 train", "started": "t"}))
        fh.flush()
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        got = {p.relative_to(tree).as_posix(): inspect(p) for p in find_runs(tree)}
    assert {k: s.state for k, s in got.items()} == {
        "quick/runs/a/seed1": "finished", "quick/runs/a/seed2": "interrupted",
        "quick/runs/a/seed3": "running", "quick/runs/b/seed1": "broken", "quick/runs/b/seed2": "broken"}
    run = got["quick/runs/a/seed3"]
    assert (run.epoch, run.epochs, run.success, run.note) == (3, 10, 0.3, "pid 777")
    # 3 epochs x 360 s of a batch of 2 -> 0.15 core-hours; 0.05 per epoch x 7 left
    assert run.spent_h == pytest.approx(0.15) and run.left_h == pytest.approx(0.35)
    assert got["quick/runs/a/seed1"].left_h == 0 and got["quick/runs/a/seed1"].spent_h == pytest.approx(0.5)
    assert "--restart" in got["quick/runs/b/seed1"].note
    assert "run.json unreadable" in got["quick/runs/b/seed2"].note
    # once the holder has gone, the same folder is resumable
    assert inspect(seed3).state == "interrupted" and "resume" in inspect(seed3).note


def test_cli_table_and_totals(tree, capsys):
    assert main(["status", str(tree)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].split()[:5] == ["run", "state", "epoch", "test", "(rule)"]
    row = next(line for line in lines if line.startswith("quick/runs/a/seed2"))
    assert row.split()[:8] == ["quick/runs/a/seed2", "interrupted", "4/10", "0.40", "(last-step", "rule)",
                               "0.20", "0.30"]
    assert "5 runs under" in out and "1 finished, 0 running, 2 interrupted, 2 broken" in out
    # spent: 0.5 + 0.2 + 0.15 + 0.1; left: 0.3 + 0.35 + 0.4 (broken runs are still timed)
    assert "core-hours: 0.95 spent, about 1.05 left (not counting 1 run(s)" in out


@pytest.mark.parametrize("task, header, row, shown", [
    ("chestpush", "test_success,release_test_success", "0.2,0.7", (0.7, "release")),  # the robot's rule
    ("griddoorkey15", "test_success,release_test_success", "0.2,0.7", (0.2, "last_step")),  # the grid's
    ("chestpush", "test_success", "0.2", (0.2, "last_step")),  # no release column: ours, named so
    ("chestpush", "test_success,release_test_success", "0.2,", (0.2, "last_step")),
    ("nosuchtask", "test_success,release_test_success", "0.2,0.7", (0.2, "last_step")),
])
def test_the_success_shown_is_the_tasks_rule(tmp_path, task, header, row, shown):
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "run.json").write_text(json.dumps({"task": task, "epochs": 1, "threads": 1, "batch": {"size": 1}}))
    (folder / "progress.csv").write_text(f"epoch,wall_s,{header}\n1,3600,{row}\n")
    got = inspect(folder)
    assert (got.success, got.rule) == shown
    words = {"release": "(release rule)", "last_step": "(last-step rule)"}[shown[1]]
    assert f"{shown[0]:.2f} {words}" in table([got], tmp_path)


def test_missing_folder_and_empty_tree(tmp_path, capsys):
    assert main(["status", str(tmp_path / "nope")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert main(["status", str(tmp_path)]) == 0
    assert "no run folders" in capsys.readouterr().out


def test_a_real_torch_checkpoint_passes_the_cheap_look(tmp_path):
    torch = pytest.importorskip("torch")
    from a2.files import write_torch
    from a2.cli.status import checkpoint_problem

    write_torch(tmp_path / "checkpoint.pt", {"trainer": {"epoch": 1}, "x": torch.zeros(3)})
    assert checkpoint_problem(tmp_path / "checkpoint.pt") is None
    (tmp_path / "cut.pt").write_bytes((tmp_path / "checkpoint.pt").read_bytes()[:-40])
    assert "unreadable" in checkpoint_problem(tmp_path / "cut.pt")


def test_a_finished_run_of_other_budgets_is_marked_stale_with_the_fix(tmp_path):
    """A run trained by hand with other epochs is finished, but not a run of its scale: the
    workflow will not draw it, and a2 status says so with the same fix."""
    from a2.cli.status import inspect
    from a2.config import to_dict
    from a2.runs.budget import run_loop_config

    loop = to_dict(run_loop_config("pointreach", "smoke", 0.5, 0.3))
    for name, epochs in (("same", loop["epochs"]), ("other", loop["epochs"] + 3)):
        folder = make_run(tmp_path / name, rows=2, final=True)
        info = {"task": "pointreach", "scale": "smoke", "eta": 0.5, "tau": 0.3, "epochs": epochs,
                "loop": {**loop, "epochs": epochs}, "threads": 1, "batch": {"size": 1}}
        (folder / "run.json").write_text(json.dumps(info))
    assert inspect(tmp_path / "same").note == ""
    note = inspect(tmp_path / "other").note
    assert note.startswith("stale: trained with other settings than scale smoke gives now (differs in epochs)")
    assert "delete or move it aside and rerun" in note


def test_an_interrupted_run_of_replaced_settings_is_not_offered_for_resumption(tmp_path):
    """A robot run interrupted under the legacy 0.04 s step: a2 train would refuse to resume
    it, so a2 status says so instead of "rerun its command to resume"."""
    from a2.cli.status import inspect
    from a2.runs.identity import identity

    folder = make_run(tmp_path / "old", rows=1, checkpoint=zip_bytes(tmp_path))
    ident = identity("chestpush", "ddpg", "early", 11, 0.0, None, substeps=20)
    info = {"task": "chestpush", "agent": "ddpg", "scale": "early", "eta": 0.0, "tau": None, "seed": 11,
            "epochs": 3, "identity": ident, "loop": ident["loop"], "threads": 1, "batch": {"size": 1}}
    (folder / "run.partial.json").write_text(json.dumps(info))
    status = inspect(folder)
    assert status.state == "interrupted" and "differs in task_options" in status.note
    assert "a2 train will not resume it" in status.note and "rerun its command to resume" not in status.note
