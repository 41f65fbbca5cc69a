""".gitignore admits exactly the small result files (run CSV/JSON, ceilings, reports, figures)."""

import shutil
import subprocess

import pytest

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(shutil.which("git") is None or not (REPO / ".git").exists(),
                                reason="needs git and the repository's own checkout")

RUN = "runs/chestpush-ddpg/eta0.75-tau0.3/seed11"
KEPT = [f"results/{s}/{f}" for s in ("paper", "early")
        for f in (f"{RUN}/progress.csv", f"{RUN}/run.json", "ceiling/chestpush.json", "claims.md", "stats.md",
                  "cost.md")]
KEPT += ["figures/paper/fig4a.png", "figures/early/fig4d.pdf", "figures/paper/tasks/chestpush_strip.png"]
INCOMING = "results/incoming/paper"
KEPT += [f"{INCOMING}/{RUN}/progress.csv", f"{INCOMING}/{RUN}/run.json", "results/incoming/README.md"]
SUPERSEDED = "results/superseded/early-25hz-last-step"
KEPT += [f"{SUPERSEDED}/{RUN}/progress.csv", f"{SUPERSEDED}/{RUN}/run.json", f"{SUPERSEDED}/ceiling/chestpush.json",
         f"{SUPERSEDED}/README.md", "figures/superseded/early-25hz-last-step/fig4d.png"]
IGNORED = [f"results/{s}/{f}" for s in ("paper", "early")
           for f in (f"{RUN}/checkpoint.pt", f"{RUN}/progress.partial.csv", f"{RUN}/train.lock",
                     f"{RUN}/checkpoint.broken-20261214T000000Z.pt", "logs/train/x.log", "tidy/fig4a.csv",
                     "fig4.csv", "claims.html")]
IGNORED += [f"{INCOMING}/{RUN}/checkpoint.pt", f"{INCOMING}/{RUN}/progress.partial.csv",
            f"{SUPERSEDED}/{RUN}/checkpoint.pt", f"{SUPERSEDED}/logs/train/x.log",
            "results/quick/runs/x/progress.csv", "results/smoke/claims.md", "figures/quick/fig4a.png",
            "figures/paper/tasks/chestpush_step09.png",
            # the README's examples: a2 train --out runs/..., snakemake --report report.html
            "runs/gdk15/seed11/progress.csv", "runs/cp/eta0-taunone/seed11/run.json", "report.html"]


def ignored(paths):
    out = subprocess.run(["git", "check-ignore", "--no-index", *paths], cwd=REPO, capture_output=True, text=True)
    return set(out.stdout.split())


def test_result_files_are_admitted_and_everything_else_ignored():
    assert ignored(KEPT) == set()
    assert ignored(IGNORED) == set(IGNORED)
