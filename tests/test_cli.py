"""The ``a2`` command as a whole: output checks shared by the subcommands, Ctrl-C, and a
quiet pybullet (its start-up banner never reaches a log)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from a2.cli import main


def a2(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "a2", *args], capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("bad,msg", [
    ("afile/x.json", "its folder {tmp}/afile is an existing file, not a folder"),
    ("adir", "{tmp}/adir is an existing folder; give a file path"),
    ("/proc/a2-no-such/x.json", "cannot create or write in this folder"),
])
def test_ceiling_out_is_checked_before_any_work(tmp_path, capsys, bad, msg):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    out = bad if bad.startswith("/") else str(tmp_path / bad)
    assert main(["ceiling", "--task", "griddoorkey15", "--episodes", "1", "--out", out]) == 2
    err = capsys.readouterr().err
    assert err.startswith("a2 ceiling: error: --out ") and msg.format(tmp=tmp_path) in err
    assert (tmp_path / "afile").read_text() == "x" and not list((tmp_path / "adir").iterdir())


def test_ceiling_writes_into_a_new_folder(tmp_path):
    out = tmp_path / "new" / "deeper" / "g.json"
    assert main(["ceiling", "--task", "griddoorkey15", "--episodes", "1", "--out", str(out)]) == 0
    assert out.exists()


def test_robot_commands_print_no_pybullet_banner(tmp_path):
    proc = a2("ceiling", "--task", "chestpush", "--episodes", "1", "--out", str(tmp_path / "c.json"))
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout + proc.stderr
    assert "argv[0]=" not in text and "pybullet build time" not in text, text
    assert proc.stdout.startswith("chestpush: solver ")
    # scored by the task's rule, the release's, with ours beside it and the control period recorded
    got = json.loads((tmp_path / "c.json").read_text())
    assert (got["success_rule"], got["release_min_hold"], got["n_substeps"]) == ("release", 3, 100)
    assert {"solver_success_last_step", "random_success_last_step"} <= set(got)
    assert "by the release rule" in proc.stdout and "at 100 substeps" in proc.stdout


def test_banner_filter_keeps_everything_else(capfd):
    from a2.envs.robot.bullet import quiet_banner as _quiet_banner

    with _quiet_banner():
        os.write(1, b"argv[0]=\nreal message on stdout\n")
        os.write(2, b"pybullet build time: today\nreal error on stderr\n")
    out, err = capfd.readouterr()
    assert out == "real message on stdout\n" and err == "real error on stderr\n"


def test_unknown_status_folder_is_exit_2_without_traceback(tmp_path):
    proc = a2("status", str(tmp_path / "missing"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "is not a folder" in proc.stderr


def test_only_computing_commands_stop_when_the_numerics_cannot_be_pinned(monkeypatch, capsys, tmp_path):
    """numpy is loaded in this process: with another MKL_CBWR set, a2 train must stop (its numbers
    would not be the pinned ones) while a2 status, which computes nothing, goes on."""
    from a2.cli import main

    monkeypatch.setenv("MKL_CBWR", "AUTO")
    assert main(["train", "--task", "pointgrid", "--agent", "dqn", "--scale", "smoke",
                 "--out", str(tmp_path / "x")]) == 2
    assert "loaded before the numerics were pinned" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    monkeypatch.setenv("MKL_CBWR", "AUTO")
    (tmp_path / "runs").mkdir()
    assert main(["status", str(tmp_path / "runs")]) == 0
