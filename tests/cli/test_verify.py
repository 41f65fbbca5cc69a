"""a2 verify: re-train a finished run's first epochs and compare them with its rows."""

import json
import subprocess
import sys

import pytest

from a2.runs.layout import PROGRESS, RUN_JSON


def a2(*args, **kw):
    return subprocess.run([sys.executable, "-m", "a2", *args], capture_output=True, text=True, **kw)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished 2-epoch toy run with adaptive exploration and demonstrations."""
    out = tmp_path_factory.mktemp("runs")
    done = a2("train", "--task", "pointgrid", "--agent", "dqn", "--scale", "smoke", "--epochs", "2",
              "--run", "eta=0.75,tau=0.3,seed=11", "--out", str(out))
    assert done.returncode == 0, done.stderr
    return out / "eta0.75-tau0.3" / "seed11"


def copy_run(src, dst, edit_rows=None, edit_info=None):
    dst.mkdir(parents=True)
    rows = (src / PROGRESS).read_text().splitlines()
    (dst / PROGRESS).write_text("\n".join(edit_rows(rows) if edit_rows else rows) + "\n")
    info = json.loads((src / RUN_JSON).read_text())
    (dst / RUN_JSON).write_text(json.dumps(edit_info(info) if edit_info else info))
    return dst


def test_a_finished_run_is_reproduced_on_one_line(finished):
    got = a2("verify", str(finished), "--epochs", "2")
    assert got.returncode == 0, got.stderr
    assert got.stdout == "reproduced\n"
    assert "a2 verify: epoch 2/2" in got.stderr  # the retraining's progress is passed on


def test_a_changed_value_is_named_by_epoch_column_and_both_values(finished, tmp_path):
    header = (finished / PROGRESS).read_text().splitlines()[0].split(",")
    col = header.index("buffer_size")

    def bump(rows):
        cells = rows[2].split(",")
        cells[col] = str(int(cells[col]) + 1)
        return [*rows[:2], ",".join(cells), *rows[3:]]

    run = copy_run(finished, tmp_path / "run", edit_rows=bump)
    assert a2("verify", str(run)).returncode == 0  # epoch 1 only: still the same
    got = a2("verify", str(run), "--epochs", "2")
    assert got.returncode == 1
    committed = bump((finished / PROGRESS).read_text().splitlines())[2].split(",")[col]
    assert f"epoch 2, column buffer_size: committed {committed}, retrained {int(committed) - 1}" in got.stderr


def test_wall_clock_columns_are_not_compared(finished, tmp_path):
    col = (finished / PROGRESS).read_text().splitlines()[0].split(",").index("wall_s")

    def slower(rows):
        return [rows[0]] + [",".join(c if i != col else "999.0" for i, c in enumerate(r.split(","))) for r in rows[1:]]

    assert a2("verify", str(copy_run(finished, tmp_path / "run", edit_rows=slower))).stdout == "reproduced\n"


def test_a_run_from_before_the_pinned_numerics_is_retrained_native_with_a_warning(finished, tmp_path):
    def unpinned(info):
        info.pop("numerics")
        return info

    got = a2("verify", str(copy_run(finished, tmp_path / "run", edit_info=unpinned)))
    assert "recorded no numerics" in got.stderr and "native paths" in got.stderr
    assert got.returncode in (0, 1)  # native may or may not round as pinned does on this CPU


def test_another_commit_is_warned_about(finished, tmp_path):
    def old(info):
        info["git_commit"] = "0" * 40
        return info

    got = a2("verify", str(copy_run(finished, tmp_path / "run", edit_info=old)))
    assert "trained by commit 000000000000" in got.stderr and got.returncode == 0


def test_bad_input_stops_before_any_work_naming_the_fix(finished, tmp_path):
    not_run = a2("verify", str(tmp_path))
    assert not_run.returncode == 2 and "is not a finished run" in not_run.stderr
    too_many = a2("verify", str(finished), "--epochs", "3")
    assert too_many.returncode == 2 and "has 2 epochs; --epochs 3 asks for more" in too_many.stderr
    (tmp_path / "keep" / "x").mkdir(parents=True)
    full = a2("verify", str(finished), "--keep", str(tmp_path / "keep"))
    assert full.returncode == 2 and "is not empty" in full.stderr


def test_keep_leaves_the_retrained_run_for_inspection(finished, tmp_path):
    got = a2("verify", str(finished), "--keep", str(tmp_path / "kept"))
    assert got.returncode == 0
    assert (tmp_path / "kept" / "eta0.75-tau0.3" / "seed11" / "checkpoint.pt").exists()
