"""The workflow's verify targets: a2 verify over the finished runs of the grid or of one panel,
never training anything."""

import subprocess
import sys

import pytest

from workflow_helpers import job_counts, snakemake

NO_PROFILE = ("--workflow-profile", "none")
RUN = "griddoorkey15-dqn/eta0.75-tau0.3/seed11"
CFG = ("--config", "scale=smoke", "seeds=[11]")


@pytest.mark.slow
def test_verify_of_a_panel_checks_its_finished_runs_and_fails_on_a_changed_row(workdir):
    done = subprocess.run([sys.executable, "-m", "a2", "train", "--task", "griddoorkey15", "--agent", "dqn",
                           "--scale", "smoke", "--run", "eta=0.75,tau=0.3,seed=11",
                           "--out", str(workdir / "results/smoke/runs/griddoorkey15-dqn")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    plan = snakemake(workdir, "-n", *NO_PROFILE, "verify_fig4a", *CFG)
    counts = job_counts(plan.stdout)
    assert counts.get("verify_run") == 1 and "train" not in counts, plan.stdout[-3000:]  # the only finished run
    snakemake(workdir, "-j1", *NO_PROFILE, "verify_fig4a", *CFG)
    assert (workdir / f"results/smoke/verify/{RUN}.txt").read_text() == "reproduced\n"

    progress = workdir / f"results/smoke/runs/{RUN}/progress.csv"
    rows = progress.read_text().splitlines()
    col = rows[0].split(",").index("buffer_size")
    cells = rows[1].split(",")
    cells[col] = "1"
    progress.write_text("\n".join([rows[0], ",".join(cells), *rows[2:]]) + "\n")
    (workdir / f"results/smoke/verify/{RUN}.txt").unlink()
    failed = snakemake(workdir, "-j1", *NO_PROFILE, "verify", *CFG, check=False)
    assert failed.returncode != 0
    assert not (workdir / f"results/smoke/verify/{RUN}.txt").exists()
    log = (workdir / f"results/smoke/logs/verify/{RUN}.log").read_text()
    assert "epoch 1, column buffer_size: committed 1, retrained" in log
