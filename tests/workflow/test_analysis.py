"""Aggregation, plots, statistics, claims and cost table on synthetic progress files."""

import json

import numpy as np
import pandas as pd
import pytest
from conftest import write_synthetic

import aggregate
import claims as claims_mod
import claimspec
import claimsreport
import cost
import figspec
import overview
import plot
import stats


@pytest.fixture
def tree(tmp_path):
    """A results tree with every run of the grid for two seeds (12 epochs each)."""
    (tmp_path / "config").mkdir()
    from conftest import REPO
    (tmp_path / "config" / "figures.yaml").write_text((REPO / "config" / "figures.yaml").read_text())
    return tmp_path


def test_aggregate_panel_is_tidy_and_complete(tree, spec):
    write_synthetic(tree, "smoke", [11, 22], epochs=12)
    tidy, missing = aggregate.aggregate_panel(spec, "fig3a", "smoke", [11, 22], allow_partial=False, root=tree)
    assert missing == []
    assert list(tidy.columns) == aggregate.COLUMNS
    assert set(tidy.variant) == {v.id for v in spec.panel("fig3a").variants}
    assert len(tidy) == 5 * 2 * 12
    assert tidy.groupby(["variant", "seed"]).epoch.apply(list).map(lambda e: e == list(range(1, 13))).all()
    assert tidy.success.between(0, 1).all()


def test_missing_runs_stop_aggregation_with_a_list(tree, spec):
    panel = spec.panel("fig4d")
    gone = [figspec.Run("chestpush", "ddpg", "0.75", "0.3", 22), figspec.Run("chestpush", "ddpg", "0", "none", 11)]
    write_synthetic(tree, "smoke", [11, 22], skip=gone)
    bad = tree / figspec.Run("chestpush", "ddpg", "0.75", "none", 11).progress("smoke")
    bad.write_text("epoch,env_steps\n1,5\n")  # no test_success column
    with pytest.raises(aggregate.MissingRunsError) as err:
        aggregate.aggregate_panel(spec, panel.id, "smoke", [11, 22], allow_partial=False, root=tree)
    text = str(err.value)
    for run in gone:
        assert run.progress("smoke") in text
    assert "unreadable" in text and "allow_partial=true" in text
    assert len(err.value.missing) == 3


def test_partial_mode_annotates_seed_counts(tree, spec, tmp_path):
    gone = [figspec.Run("griddoorkey15", "dqn", "0.75", "none", s) for s in (22, 33)]
    write_synthetic(tree, "smoke", [11, 22, 33], skip=gone)
    tidy, missing = aggregate.aggregate_panel(spec, "fig4a", "smoke", [11, 22, 33], allow_partial=True, root=tree)
    assert len(missing) == 2
    assert tidy[tidy.variant == "ad"].seed.unique().tolist() == [11]
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    st = plot.Style("minmax", 5, 3, 1000, 0, "smoke")
    plot.draw_panel(ax, spec.panel("fig4a"), tidy, "name", st, {"griddoorkey15": 0.9}, spec)
    labels = ax.get_legend_handles_labels()[1]
    plt.close(fig)
    assert "AD (1/3 seeds)" in labels
    assert "vanilla" in labels and "ADAE" in labels and "scripted solver" in labels
    # and the files themselves
    csv = tmp_path / "p.csv"
    tidy.to_csv(csv, index=False)
    out = [tmp_path / "p.pdf", tmp_path / "p.png"]
    plot.plot_panel(spec, "fig4a", pd.read_csv(csv), plot.Style("bootstrap95", 3, 3, 1000, 0, "smoke"), {}, out)
    assert all(p.stat().st_size > 1000 for p in out)
    assert "seeds 11 (1 of 3 configured)" in plot.provenance(tidy[tidy.variant == "ad"], st)
    assert "epochs)" not in plot.provenance(tidy, st)  # smoke trains no task at the paper's epoch size
    quick = plot.provenance(tidy, plot.Style("minmax", 5, 3, 1000, 0, "quick"))
    assert quick.startswith("scale quick (griddoorkey15: the paper's epochs), seeds 11, 22, 33")


def test_curve_band_and_smoothing():
    df = pd.DataFrame({"epoch": [1, 2, 3] * 2, "seed": [1] * 3 + [2] * 3, "success": [0, 0.2, 0.4, 0.2, 0.4, 1.0]})
    c = plot.curve(df, "minmax", 1, 1000, 0)
    assert np.allclose(c["mean"], [0.1, 0.3, 0.7]) and np.allclose(c["low"], [0, 0.2, 0.4])
    assert np.allclose(c["high"], [0.2, 0.4, 1.0])
    s = plot.curve(df, "minmax", 2, 1000, 0)
    assert np.allclose(s["mean"], [0.1, 0.2, 0.5])  # trailing running mean
    b = plot.curve(df, "bootstrap95", 1, 1000, 0)
    assert (b["low"] <= b["mean"] + 1e-12).all() and (b["mean"] <= b["high"] + 1e-12).all()
    assert b.equals(plot.curve(df, "bootstrap95", 1, 1000, 0))  # seeded from config: reproducible


def test_solver_label_moves_off_curves_that_plateau_at_its_line():
    """The solver label takes the first free spot of right-above, right-below, left-above,
    left-below: a curve ending just above the line pushes it below, one ending around the line
    to the left end (where the curves start at 0), and without curves it stays right-above."""
    ep = np.arange(1, 51)
    def band(mean):
        return pd.DataFrame({"epoch": ep, "mean": mean, "low": mean - 0.05, "high": mean + 0.05})
    rising = lambda top: band(np.minimum(top, np.maximum(0.0, (ep - 10) / 20)))  # noqa: E731
    assert plot.ceiling_label_spot([], 0.7) == (1.0, "right", "bottom")
    assert plot.ceiling_label_spot([rising(0.3)], 0.7) == (1.0, "right", "bottom")
    assert plot.ceiling_label_spot([rising(0.78)], 0.7) == (1.0, "right", "top")
    assert plot.ceiling_label_spot([rising(0.78), rising(0.66)], 0.7) == (0.0, "left", "bottom")
    assert plot.ceiling_label_spot([band(np.full(50, 0.7))], 0.7) == (1.0, "right", "bottom")  # nowhere free

def test_statistics():
    assert stats.iqm([0, 1, 2, 3, 100]) == pytest.approx(2.0)
    assert stats.auc(np.array([0.0, 1.0])) == pytest.approx(0.5)
    assert stats.auc(np.array([1.0, 1.0, 1.0])) == pytest.approx(1.0)
    lo, hi = stats.mean_ci([0.4, 0.5, 0.6])
    assert (lo, hi) == (pytest.approx(0.5 - 4.3027 * 0.1 / 3 ** 0.5, abs=1e-4),
                        pytest.approx(0.5 + 4.3027 * 0.1 / 3 ** 0.5, abs=1e-4))  # t interval, df 2
    assert stats.mean_ci([0.0, 0.0, 0.02]) == (0.0, pytest.approx(0.03535, abs=1e-4))  # cut at 0
    assert np.isnan(stats.mean_ci([0.5])[0])
    # spread: a seed learning two epochs late is two epochs x its final success away from the others
    late = np.array([[0, 1, 1, 1, 1, 1], [0, 1, 1, 1, 1, 1], [0, 0, 0, 1, 1, 1.0]])
    window = stats.learning_window(late, 2, 0.05)
    assert window == (1, 3)
    sp = stats.learning_spread(late, window)
    assert sp[2] == pytest.approx(2 / 3) and sp[0] == pytest.approx(1 / 3)
    assert stats.learning_window(np.zeros((3, 6)), 2, 0.05) is None


@pytest.mark.slow
def test_stats_and_claims_end_to_end(tree, spec):
    write_synthetic(tree, "smoke", [11, 22, 33, 44, 55], epochs=12)
    tidy = pd.concat([aggregate.aggregate_panel(spec, p.id, "smoke", [11, 22, 33, 44, 55], False, tree)[0]
                      for p in spec.panels], ignore_index=True)
    seeds = stats.per_seed(tidy, 5)
    assert len(seeds) == sum(len(p.variants) for p in spec.panels) * 5
    summary = stats.summarise(tidy, seeds)
    assert len(summary) == sum(len(p.variants) for p in spec.panels)
    assert (summary.final_ci_low <= summary.final_mean).all() and (summary.final_mean <= summary.final_ci_high).all()
    md = stats.stats_markdown(summary, "smoke", 5)
    assert md.count("## fig") == 15
    claim_specs, agg = claimspec.load(spec)
    results = claims_mod.evaluate(claim_specs, seeds, claims_mod.Rules(0.05, 0.1))
    verdict = {c.spec.id: c.verdict for c in results}
    # the synthetic curves are built so that demonstrations clearly help and tau does nothing
    assert verdict["C1"] == "supports" and verdict["C2"] == "supports"
    assert verdict["C7"] == "supports"
    assert all(v in ("supports", "contradicts", "cannot tell") for v in verdict.values())
    cfg = dict(final_epochs=5, bootstrap_samples=200, min_effect=0.05, equivalence_margin=0.1)
    report = claimsreport.Report(results, "paper", 5, cfg, overview.aggregate_table(spec, agg, seeds, 200, 0))
    assert not any(c in report.markdown() for c in claimsreport.SCALE_CAVEATS.values())


def test_claims_name_a_check_with_fewer_seeds_than_the_scale():
    """A partial panel (new variants at 3 seeds beside finished ones at 5) must not pass for
    a 5-seed verdict: its rows say how many seeds each curve had, and so does the summary."""
    df = pd.DataFrame([dict(panel="p", variant=v, seed=s, final=f, auc=f, spread=0.0)
                       for v, base, n in (("a", 0.8, 3), ("b", 0.2, 5), ("c", 0.1, 5))
                       for s, f in zip(range(n), base + np.array([0, .01, -.01, .02, -.02])[:n])])
    checks = [claimspec.CheckSpec(f"X.{a}", "X", "p", "x", "auc", "greater",
                                  ((1.0, claimspec.Contrast("p", (a,), ("c",))),)) for a in ("a", "b")]
    claim = claimspec.ClaimSpec("X", "t", "paper", "t", "", tuple(checks))
    results = claims_mod.evaluate([claim], df, claims_mod.Rules(0.05, 0.1))
    assert [r.seeds for r in results[0].checks] == [(3, 5), (5, 5)]
    assert [r.design for r in results[0].checks] == ["unpaired, 3 + 5 seeds", "paired, 5 seeds"]
    cfg = dict(final_epochs=5, bootstrap_samples=500, min_effect=0.05, equivalence_margin=0.1)
    empty = pd.DataFrame(columns=overview.COLUMNS)
    md = claimsreport.Report(results, "paper", 5, cfg, empty).markdown()
    rows = {r.split("|")[1].strip(): [c.strip() for c in r.split("|")[1:-1]] for r in md.splitlines()
            if r.startswith("| X")}
    assert rows["X.a"][-2:] == ["supports", "3-5 seeds per curve"] and rows["X.b"][-2:] == ["supports", ""]
    assert rows["X"][2] == "supports*"  # the summary marks it too, and the sheet
    assert "X & t & supports* & 2/0/0" in claimsreport.Report(results, "paper", 5, cfg, empty).latex()
    assert "supports &" in claimsreport.Report(results, "paper", 3, cfg, empty).latex()  # 3 seeds: not partial
    assert claimsreport.seed_note((1, 1), 5) == "1 seed per curve" and claimsreport.seed_note((5, 5), 5) == ""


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
    table = {(t, a, "paper"): {"seconds_per_run": 3600.0} for t, a in {(r.task, r.agent) for r in runs}}
    df, totals = cost.cost_tables(runs, "smoke", measured, table, 1)
    assert totals["paper_core_hours_table"] == pytest.approx(51.0)
    assert np.isnan(totals["quick_core_hours_table"])
    md = cost.markdown(df, totals, "smoke", True)
    assert "Projected paper-scale total for these 51 runs: 51 core-hours." in md
    assert figspec.estimate_core_hours(runs, "paper", table) == (pytest.approx(51.0), [])
    assert figspec.estimate_core_hours(runs, "quick", table)[0] is None


def test_subgoals_panel_has_one_row_per_subgoal_and_draws_each(tree, spec):
    run = figspec.Run("chestpush", "ddpg", "0.75", "0.3", 11)
    d = tree / run.dir("early")
    d.mkdir(parents=True)
    rows = ["epoch,env_steps,test_success,demo_success_0,demo_success_1,demo_success_2"]
    rows += [f"{e},{e * 40000},0.0,{0.3 * e:.1f},{0.2 * e:.1f},{0.1 * e:.1f}" for e in (1, 2, 3)]
    (d / "progress.csv").write_text("\n".join(rows) + "\n")
    tidy, missing = aggregate.aggregate_panel(spec, "subgoalsa", "early", [11], allow_partial=True, root=tree)
    assert len(missing) == 1 and "eta0-taunone" in missing[0]  # vanilla not trained here
    assert list(tidy.columns) == aggregate.COLUMNS and len(tidy) == 3 * 3
    got = tidy.pivot_table(index="epoch", columns="subgoal", values="success")
    np.testing.assert_allclose(got.to_numpy(), [[0.3, 0.2, 0.1], [0.6, 0.4, 0.2], [0.9, 0.6, 0.3]])
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    plot.draw_panel(ax, spec.panel("subgoalsa"), tidy, "name", plot.Style("minmax", 1, 2, 100, 0, "early"), {},
                    spec)
    labels = ax.get_legend_handles_labels()[1]
    plt.close(fig)
    assert labels[0] == "vanilla (no runs yet)"
    # one entry per variant (its colour), then one per subgoal (its line style)
    assert labels[1:] == ["ADAE (1/2 seeds)", "1. door open", "2. behind block", "3. block in chest"]
    assert len([line for line in ax.get_lines() if len(line.get_xdata())]) == 3  # a curve per subgoal
    assert "no band" in plot.band_note(plot.Style("minmax", 1, 2, 100, 0, "early"), subgoals=True)
    # statistics and claims never read a subgoals figure
    assert "subgoals" not in spec.curve_figures() and spec.curve_figures() == ["fig3", "fig4"]


def test_coinciding_subgoal_curves_of_two_variants_stay_visible(tree, spec):
    # vanilla and ADAE both at 0 on every subgoal (BlockStack's later subgoals): vanilla, drawn
    # first, must be wider than ADAE on top of it, or its lines vanish under ADAE's
    rows = ["epoch,env_steps,test_success,demo_success_0,demo_success_1,demo_success_2"]
    rows += [f"{e},{e * 40000},0.0,0.0,0.0,0.0" for e in (1, 2, 3)]
    for eta, tau in (("0", "none"), ("0.75", "0.3")):
        d = tree / figspec.Run("chestpush", "ddpg", eta, tau, 11).dir("early")
        d.mkdir(parents=True)
        (d / "progress.csv").write_text("\n".join(rows) + "\n")
    tidy, missing = aggregate.aggregate_panel(spec, "subgoalsa", "early", [11], allow_partial=False, root=tree)
    assert missing == []
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    panel = spec.panel("subgoalsa")
    plot.draw_panel(ax, panel, tidy, "name", plot.Style("minmax", 1, 1, 100, 0, "early"), {}, spec)
    plt.close(fig)
    drawn = [line for line in ax.get_lines() if len(line.get_xdata())]
    width = {v.id: {line.get_linewidth() for line in drawn
                    if mcolors.same_color(line.get_color(), v.color)} for v in panel.variants}
    assert [len(w) for w in width.values()] == [1, 1]  # one width per variant, 3 lines each
    (w_first,), (w_last,) = width.values()
    assert w_first > w_last + 1.0


def test_a_figure_mixing_subgoals_and_curves_is_refused(tree):
    path = tree / "config" / "figures.yaml"
    text = path.read_text().replace("a: {task: chestpush,         agent: ddpg, study: subgoals",
                                    "a: {task: chestpush,         agent: ddpg, study: general")
    path.write_text(text)
    with pytest.raises(ValueError, match="mixes subgoals panels with success-curve panels"):
        figspec.load(path)


def test_early_scale_cost_comes_from_the_paper_rows_per_epoch():
    table = {("chestpush", "ddpg", "paper"): {"epochs": 31.0, "seconds_per_epoch": 600.0, "seconds_per_run": 18610.0}}
    row = figspec.cost_row(table, "chestpush", "ddpg", "early")
    assert row == {"epochs": 3.0, "seconds_per_epoch": 600.0, "seconds_per_run": pytest.approx(1810.0)}
    assert figspec.cost_row(table, "chestpush", "ddpg", "quick") is None  # quick epochs are not paper-sized
    runs = [figspec.Run("chestpush", "ddpg", "0", "none", s) for s in (11, 22)]
    assert figspec.estimate_core_hours(runs, "early", table) == (pytest.approx(2 * 1810 / 3600), [])
    assert figspec.runtime_minutes("chestpush", "ddpg", "early", table, 1.5, 99) == 46 + 5
    # quick's GridDoorKey15 epochs are the paper's: 12 of them, in the estimate and the cost report
    table[("griddoorkey15", "dqn", "paper")] = {"epochs": 31.0, "seconds_per_epoch": 50.0, "seconds_per_run": 1553.0}
    assert figspec.cost_row(table, "griddoorkey15", "dqn", "quick")["seconds_per_run"] == pytest.approx(603.0)
    gdk = [figspec.Run("griddoorkey15", "dqn", "0", "none", s) for s in (11, 22)]
    df, totals = cost.cost_tables(gdk, "quick", pd.DataFrame(columns=["task", "agent", "seconds", "core_hours",
                                                                     "max_rss_mb"]), table, 1)
    assert df.quick_core_hours_table.iloc[0] == pytest.approx(2 * 603 / 3600)


def test_a_redrawn_figure_has_the_same_bytes(tmp_path):
    """Committed figures change only when their data or style do (no creation date in PDFs)."""
    import matplotlib.pyplot as plt

    outs = []
    for name in ("one", "two"):
        fig, ax = plt.subplots()
        ax.plot([1, 2, 3], [0.0, 0.5, 1.0])
        for ext in ("pdf", "png"):
            plot.save(fig, str(tmp_path / f"{name}.{ext}"))
        plt.close(fig)
        outs.append([(tmp_path / f"{name}.{ext}").read_bytes() for ext in ("pdf", "png")])
    assert outs[0] == outs[1]
    assert b"/CreationDate" not in outs[0][0]  # what would differ between two redraws
