"""End-to-end: the whole DAG at the smoke scale with the real ``a2`` (select with ``-m e2e``).

The full smoke grid is 255 runs of a few seconds each, so CI runs it with one seed (51 runs).
Set A2_E2E_SEEDS=11,22,33,44,55 to run all five. The runs train as one batch per panel
(``batch=panel``: 12 jobs with one seed, each mixing variants, as the committed Fig. 3d
batches do); with the default ``batch=variant`` each of the 51 would be its own job and pay
its own interpreter, torch and pybullet start-up (about 6 s of a robot run's 19 s, measured),
and this test is the longest of the suite. The default grouping is planned and checked by
tests/workflow/test_dag.py. Every task of the figures must build: a missing one fails the test.
"""

import os
import time

import pandas as pd
import pytest
from workflow_helpers import REPO, copy_workflow, job_counts, snakemake

from a2.experiments.batches import train_groups
from a2.experiments.spec import load

SEEDS = [int(s) for s in os.environ.get("A2_E2E_SEEDS", "11").split(",")]


@pytest.mark.slow
@pytest.mark.e2e
def test_smoke_scale_runs_the_whole_dag(tmp_path):
    spec = load(REPO / "config" / "figures.yaml")
    wd = copy_workflow(tmp_path / "wf")
    seeds = "[" + ",".join(map(str, SEEDS)) + "]"
    start = time.monotonic()
    proc = snakemake(wd, "-j2", "--config", "scale=smoke", f"seeds={seeds}", "batch=panel", timeout=1800)
    wall = time.monotonic() - start
    print(f"smoke end-to-end with seeds {SEEDS}: {wall:.0f} s")
    groups = train_groups(spec, spec.runs(SEEDS), "panel")
    assert job_counts(proc.stdout + proc.stderr).get("train") == len(groups)

    for fid in [p.id for p in spec.panels] + spec.figure_ids():
        for ext in ("pdf", "png"):
            assert (wd / f"figures/smoke/{fid}.{ext}").stat().st_size > 1000, (fid, ext)
    for name in ["stats.csv", "stats.md", "claims.md", "claims.html", "cost.csv", "cost.md", "per_seed.csv"]:
        assert (wd / "results/smoke" / name).stat().st_size > 100, name

    for fig in spec.figure_ids():
        tidy = pd.read_csv(wd / f"results/smoke/{fig}.csv")
        for panel in spec.panels_of(fig):
            sub = tidy[tidy.panel == panel.id]
            got = set(zip(sub.variant, sub.seed))
            want = {(v.id, s) for v in panel.variants for s in SEEDS}
            assert got == want, (panel.id, want - got)
    claims = (wd / "results/smoke/claims.md").read_text()
    for cid in [f"C{i}" for i in range(1, 11)]:
        assert f"## {cid}:" in claims
    stats = pd.read_csv(wd / "results/smoke/stats.csv")
    # statistics cover the success-curve panels; subgoals panels re-read the same runs
    assert len(stats) == sum(len(p.variants) for f in spec.curve_figures() for p in spec.panels_of(f))
    sub = pd.read_csv(wd / "results/smoke/subgoals.csv")
    assert set(sub.subgoal.dropna().astype(int)) == {0, 1, 2, 3}  # ChestPickAndPlace, BlockStack: 4

    # the report renders from what the run left behind
    snakemake(wd, "--report", str(wd / "report.html"), "--config", "scale=smoke", f"seeds={seeds}",
              "batch=panel")
    assert (wd / "report.html").stat().st_size > 10_000
