"""The committed runs can be re-derived: one grid paper run is re-trained on every CI run, and
every run trained under the pinned numerics says so in its run.json."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from a2 import numerics

ROOT = Path(__file__).resolve().parents[1]
VERIFIED_RUN = ROOT / "results/incoming/paper/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11"
"""The run CI re-trains: GridDoorKey15 ADAE, seed 11, at paper scale (about 1-2 minutes for
its first epoch). A change to what the code computes makes its first row differ."""

PINNED_RUNS = sorted((ROOT / "results" / "incoming").glob("*/runs/*/*/seed*/run.json"))


@pytest.mark.slow
def test_a_committed_grid_paper_run_reproduces_its_first_epoch():
    got = subprocess.run([sys.executable, "-m", "a2", "verify", str(VERIFIED_RUN)], capture_output=True, text=True)
    assert got.returncode == 0, got.stderr
    assert got.stdout == "reproduced\n"


def test_the_verified_run_is_a_finished_pinned_paper_run():
    info = json.loads((VERIFIED_RUN / "run.json").read_text())
    assert (VERIFIED_RUN / "progress.csv").is_file()
    assert info["scale"] == "paper" and info["task"].startswith("griddoorkey")
    assert info["numerics"]["settings"][numerics.MODE_VAR] == "pinned"


@pytest.mark.parametrize("path", PINNED_RUNS, ids=lambda p: str(p.parent.relative_to(ROOT)))
def test_every_incoming_run_records_the_pinned_numerics_and_its_cpu(path):
    info = json.loads(path.read_text())
    assert info["numerics"]["settings"] == {numerics.MODE_VAR: "pinned", **numerics.PINNED}
    assert info["numerics"]["in_effect"]["mkl_cbwr_branch"] == 3
    assert info["cpu"]["model"] != "unknown" and info["cpu"]["flags"]
    assert not info["git_dirty"], "a committed result must come from committed code"
