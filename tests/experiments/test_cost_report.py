"""a2.experiments.cost_report: each finished run's share of its batch measured, every scale estimated."""

import json

import numpy as np
import pytest
from synthetic import write_synthetic

from a2.experiments import cost_report as cost
from a2.experiments.estimates import estimate_core_hours


def test_cost_table(tree, spec):
    runs = write_synthetic(tree, "smoke", [11], epochs=4)
    done = [(r.task, r.agent, str(tree / r.progress("smoke"))) for r in runs]
    measured = cost.measured(done, threads=1)
    assert len(measured) == 51 and np.allclose(measured.seconds, 4 * 1.5)  # last wall_s, batch of 1
    # a run trained in a batch of 3 is charged a third of the batch's wall time
    info = tree / runs[0].dir("smoke") / "run.json"
    info.write_text(json.dumps({"batch": {"size": 3}, "finished": {"peak_rss_mb_per_run": 250.0}}))
    one = cost.measured(done[:1], threads=1)
    assert one.seconds.iloc[0] == pytest.approx(2.0) and one.max_rss_mb.iloc[0] == 250.0
    # begun in a batch of 3 and resumed alone after epoch 2: 2 x 1.5 / 3 + 2 x 1.5
    info.write_text(json.dumps({"batch": {"size": 1}, "batch_history": [{"from_epoch": 0, "size": 3},
                                                                        {"from_epoch": 2, "size": 1}]}))
    assert cost.measured(done[:1], threads=1).seconds.iloc[0] == pytest.approx(4.0)
    # a run records the threads it trained with: that, not the workflow's setting, is charged
    info.write_text(json.dumps({"batch": {"size": 1}, "threads": 2}))
    assert cost.measured(done[:1], threads=1).seconds.iloc[0] == pytest.approx(12.0)
    info.write_text(json.dumps({"batch": {"size": 1}}))
    assert cost.measured(done[:1], threads=4).seconds.iloc[0] == pytest.approx(24.0)  # none recorded
    info.write_text(json.dumps({"batch": {"size": 3}, "finished": {"peak_rss_mb_per_run": 250.0}}))
    table = {(t, a, "paper"): {"seconds_per_run": 3600.0, "seconds_per_epoch": 120.0}
             for t, a in {(r.task, r.agent) for r in runs}}
    df, totals = cost.cost_tables(runs, "smoke", measured, table, 1)
    # per run-epoch: the measured core-seconds (6 s over 4 epochs) beside the table's solo epoch
    assert np.allclose(df.measured_s_per_run_epoch, 1.5) and np.allclose(df.paper_s_per_epoch_table, 120.0)
    shared = cost.cost_tables(runs, "smoke", cost.measured(done, threads=1), table, 1)[0]
    row = shared[(shared.task == runs[0].task) & (shared.agent == runs[0].agent)].iloc[0]
    same_pair = sum((r.task, r.agent) == (runs[0].task, runs[0].agent) for r in runs)
    # the 3-run batch's share (0.5 s per epoch) pooled with the pair's solo runs, weighted by epochs
    assert row.measured_s_per_run_epoch == pytest.approx((2.0 + 6.0 * (same_pair - 1)) / (4 * same_pair))
    assert totals["paper_core_hours_table"] == pytest.approx(51.0)
    assert np.isnan(totals["quick_core_hours_table"])
    md = cost.markdown(df, totals, "smoke", True)
    assert "Projected paper-scale total for these 51 runs: 51 core-hours." in md
    assert f"| {runs[1].task} | {runs[1].agent} | " in md and "| 1.5 | 120.0 |" in md
    assert estimate_core_hours(runs, "paper", table) == (pytest.approx(51.0), [])
    assert estimate_core_hours(runs, "quick", table)[0] is None
