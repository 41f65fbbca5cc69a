"""a2.experiments.plot: panels, subgoal panels and figures drawn from tidy tables, in files
that keep their bytes from one redraw to the next."""

import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from synthetic import write_synthetic

from a2.experiments import curves, plot
from a2.runs.key import RunKey
from a2.experiments.tidy import aggregate_panel


def test_partial_mode_annotates_seed_counts(tree, spec, tmp_path):
    gone = [RunKey("griddoorkey15", "dqn", "0.75", "none", s) for s in (22, 33)]
    write_synthetic(tree, "smoke", [11, 22, 33], skip=gone)
    tidy, missing = aggregate_panel(spec, "fig4a", "smoke", [11, 22, 33], allow_partial=True, root=tree)
    assert len(missing) == 2
    assert tidy[tidy.variant == "ad"].seed.unique().tolist() == [11]
    fig, ax = plt.subplots()
    st = curves.Style("minmax", 5, 3, 1000, 0, "smoke")
    plot.draw_panel(ax, spec.panel("fig4a"), tidy, "name", st, {"griddoorkey15": 0.9}, spec)
    labels = ax.get_legend_handles_labels()[1]
    plt.close(fig)
    assert "AD (1/3 seeds)" in labels
    assert "vanilla" in labels and "ADAE" in labels and "scripted solver's success" in labels
    # and the files themselves
    csv = tmp_path / "p.csv"
    tidy.to_csv(csv, index=False)
    out = [tmp_path / "p.pdf", tmp_path / "p.png"]
    plot.plot_panel(spec, "fig4a", pd.read_csv(csv), curves.Style("bootstrap95", 3, 3, 1000, 0, "smoke"), {}, out)
    assert all(p.stat().st_size > 1000 for p in out)
    assert "seeds 11 (1 of 3 configured)" in curves.provenance(tidy[tidy.variant == "ad"], st)
    assert "epochs)" not in curves.provenance(tidy, st)  # smoke trains no task at the paper's epoch size
    quick = curves.provenance(tidy, curves.Style("minmax", 5, 3, 1000, 0, "quick"))
    assert quick.startswith("scale quick (griddoorkey15: the paper's epochs), seeds 11, 22, 33")


def test_subgoals_panel_has_one_row_per_subgoal_and_draws_each(tree, spec):
    run = RunKey("chestpush", "ddpg", "0.75", "0.3", 11)
    d = tree / run.dir("early")
    d.mkdir(parents=True)
    # ChestPush follows the release's rule: its release_* columns are drawn, ours are not
    rows = ["epoch,env_steps,test_success,demo_success_0,demo_success_1,demo_success_2,"
            "release_test_success,release_demo_success_0,release_demo_success_1,release_demo_success_2"]
    rows += [f"{e},{e * 40000},0.0,0,0,0,0.0,{0.3 * e:.1f},{0.2 * e:.1f},{0.1 * e:.1f}" for e in (1, 2, 3)]
    (d / "progress.csv").write_text("\n".join(rows) + "\n")
    tidy, missing = aggregate_panel(spec, "subgoalsa", "early", [11], allow_partial=True, root=tree)
    assert len(missing) == 1 and "eta0-taunone" in missing[0]  # vanilla not trained here
    assert len(tidy) == 3 * 3
    got = tidy.pivot_table(index="epoch", columns="subgoal", values="success")
    np.testing.assert_allclose(got.to_numpy(), [[0.3, 0.2, 0.1], [0.6, 0.4, 0.2], [0.9, 0.6, 0.3]])
    fig, ax = plt.subplots()
    plot.draw_panel(ax, spec.panel("subgoalsa"), tidy, "name", curves.Style("minmax", 1, 2, 100, 0, "early"), {},
                    spec)
    labels = ax.get_legend_handles_labels()[1]
    plt.close(fig)
    assert labels[0] == "vanilla (no runs yet)"
    # one entry per variant (its colour), then one per subgoal (its line style)
    assert labels[1:] == ["ADAE (1/2 seeds)", "1. door open", "2. behind block", "3. block in chest"]
    assert len([line for line in ax.get_lines() if len(line.get_xdata())]) == 3  # a curve per subgoal
    assert "no band" in curves.band_note(curves.Style("minmax", 1, 2, 100, 0, "early"), subgoals=True)
    # statistics and claims never read a subgoals figure
    assert "subgoals" not in spec.curve_figures() and spec.curve_figures() == ["fig3", "fig4"]


def test_a_one_subgoal_panel_draws_every_seed_thin_under_each_variants_mean(tree, spec):
    # two seeds of AD: one opens the door (0.5 -> 1.0), one never does; vanilla not trained
    rows = {11: (0.5, 0.8, 1.0), 22: (0.0, 0.0, 0.0)}
    for seed, rates in rows.items():
        d = tree / RunKey("chestpush", "ddpg", "0.75", "none", seed).dir("early")
        d.mkdir(parents=True)
        text = ["epoch,env_steps,release_test_success,release_demo_success_0,release_demo_success_1,"
                "release_demo_success_2"]
        text += [f"{e},{e * 40000},0.0,{r},0.0,0.0" for e, r in enumerate(rates, start=1)]
        (d / "progress.csv").write_text("\n".join(text) + "\n")
    tidy, _ = aggregate_panel(spec, "stallsa", "early", [11, 22], allow_partial=True, root=tree)
    panel = spec.panel("stallsa")
    assert (panel.subgoal, panel.title) == (0, "ChestPush-DDPG: 1. door open")
    fig, ax = plt.subplots()
    plot.draw_panel(ax, panel, tidy, "name", curves.Style("minmax", 1, 2, 100, 0, "early"), {}, spec)
    plt.close(fig)
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["vanilla (no runs yet)", "AD", "ADAE (no runs yet)"]
    assert [t.get_text() for t in ax.texts] == ["seeds at 0 throughout: AD 1/2"]  # its line lies on the frame
    ad = [line for line in ax.get_lines() if len(line.get_xdata()) and mcolors.same_color(line.get_color(), "#d62728")]
    thin = sorted((tuple(line.get_ydata()) for line in ad if line.get_linewidth() < 1), reverse=True)
    mean = [tuple(line.get_ydata()) for line in ad if line.get_linewidth() >= 1]
    assert thin == [(0.5, 0.8, 1.0), (0.0, 0.0, 0.0)]  # each seed, the one that never opens it too
    np.testing.assert_allclose(mean, [(0.25, 0.4, 0.5)])
    assert ad[-1].get_marker() not in (None, "None", "")  # 3 epochs: markers
    assert ax.get_ylabel() == "guided success (release's rule)"
    assert "thin: each seed" in plot.footer(spec, [panel], tidy, curves.Style("minmax", 1, 2, 100, 0, "early"), {})
    assert "stalls" not in spec.curve_figures()


def test_coinciding_subgoal_curves_of_two_variants_stay_visible(tree, spec):
    # vanilla and ADAE both at 0 on every subgoal (BlockStack's later subgoals): vanilla, drawn
    # first, must be wider than ADAE on top of it, or its lines vanish under ADAE's
    rows = ["epoch,env_steps,release_test_success,release_demo_success_0,release_demo_success_1,"
            "release_demo_success_2"]
    rows += [f"{e},{e * 40000},0.0,0.0,0.0,0.0" for e in (1, 2, 3)]
    for eta, tau in (("0", "none"), ("0.75", "0.3")):
        d = tree / RunKey("chestpush", "ddpg", eta, tau, 11).dir("early")
        d.mkdir(parents=True)
        (d / "progress.csv").write_text("\n".join(rows) + "\n")
    tidy, missing = aggregate_panel(spec, "subgoalsa", "early", [11], allow_partial=False, root=tree)
    assert missing == []
    fig, ax = plt.subplots()
    panel = spec.panel("subgoalsa")
    plot.draw_panel(ax, panel, tidy, "name", curves.Style("minmax", 1, 1, 100, 0, "early"), {}, spec)
    plt.close(fig)
    drawn = [line for line in ax.get_lines() if len(line.get_xdata())]
    width = {v.id: {line.get_linewidth() for line in drawn
                    if mcolors.same_color(line.get_color(), v.color)} for v in panel.variants}
    assert [len(w) for w in width.values()] == [1, 1]  # one width per variant, 3 lines each
    (w_first,), (w_last,) = width.values()
    assert w_first > w_last + 1.0


def test_a_figure_is_drawn_from_its_table_and_the_ceilings(tree, spec, tmp_path):
    """What rule plot_figure runs: every panel of Fig. 4 from one tidy CSV, in the project's theme."""
    write_synthetic(tree, "smoke", [11], epochs=3)
    table = tmp_path / "fig4.csv"
    pd.concat([aggregate_panel(spec, p.id, "smoke", [11], False, tree)[0] for p in spec.panels_of("fig4")]
              ).to_csv(table, index=False)
    ceilings = sorted((tree / "results/smoke/ceiling").glob("*.json"))
    out = [tmp_path / "fig4.pdf", tmp_path / "fig4.png"]
    rows = plot.draw(tree / "config/figures.yaml", table, ceilings, curves.Style("minmax", 1, 1, 10, 0, "smoke"),
                     None, "fig4", out)
    assert rows == 9 * 3 * 3 and all(p.stat().st_size > 10_000 for p in out)


def test_a_redrawn_figure_has_the_same_bytes(tmp_path):
    """Committed figures change only when their data or style do (no creation date in PDFs)."""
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


def _tidy(panel: str, variants: dict[str, list[list[float]]], task: str) -> pd.DataFrame:
    """A tidy table of one panel: per variant, one success curve per seed."""
    rows = [dict(panel=panel, variant=v, seed=11 * (k + 1), epoch=e + 1, success=y, task=task)
            for v, seeds in variants.items() for k, curve in enumerate(seeds) for e, y in enumerate(curve)]
    return pd.DataFrame(rows)


def _colour_pixels(png, colour: str) -> int:
    """Pixels of the image within a small distance of ``colour`` (a curve's own, unblended)."""
    import matplotlib.image

    img = matplotlib.image.imread(png)[..., :3]
    return int((np.abs(img - np.array(mcolors.to_rgb(colour))).max(axis=-1) < 0.06).sum())


def test_every_kind_of_panel_shows_every_variant_and_says_what_it_draws(spec, tmp_path):
    """Rendered from synthetic runs: a one-seed early robot panel where vanilla and ADAE both
    stay at 0 (early Fig. 4d), and the tau_S ablation (Fig. 3d) with six variants. Every
    variant's own colour shows in the image; short curves carry markers; a one-seed panel has
    no band and says so; the footer names the success rule and what the solver line is; in
    Fig. 3d only the declared `bands` get one."""
    st = curves.Style("minmax", 5, 5, 100, 0, "early")
    zero = [[0.0, 0.0, 0.0]]
    data = _tidy("fig4d", {"vanilla": zero, "ad": [[0.6, 0.9, 0.93]], "adae": zero}, "chestpush")
    png = tmp_path / "fig4d.png"
    plot.plot_panel(spec, "fig4d", data, st, {"chestpush": 1.0}, [png])
    panel = spec.panel("fig4d")
    assert all(_colour_pixels(png, v.color) > 40 for v in panel.variants)
    fig, ax = plt.subplots()
    plot.draw_panel(ax, panel, data, "name", st, {"chestpush": 1.0}, spec)
    lines = [line for line in ax.get_lines() if len(line.get_xdata()) == 3 and line.get_alpha() is None]
    assert len(lines) == 3 and all(line.get_marker() not in (None, "None", "") for line in lines)
    assert len({line.get_marker() for line in lines}) == 3  # a marker of its own per variant
    assert not ax.collections  # one seed: no band
    assert ax.get_ylabel() == "test success (release's rule)"
    plt.close(fig)
    note = plot.footer(spec, [panel], data, st, {"chestpush": 1.0})
    assert "line: one seed, no band" in note and "held >= 3 steps, the 2021 release's rule" in note
    assert curves.SOLVER_NOTE in note and "seeds 11 (1 of 5 configured)" in note

    ramp = np.linspace(0, 0.75, 20)
    ids = [v.id for v in spec.panel("fig3d").variants]
    taus = {v: [list(np.clip(ramp * (1 + 0.05 * i) + 0.02 * k, 0, 1)) for k in range(3)] for i, v in enumerate(ids)}
    data = _tidy("fig3d", taus, "griddoorkey25")
    fig, ax = plt.subplots()
    plot.draw_panel(ax, spec.panel("fig3d"), data, "label", st, {}, spec)
    assert len(ax.collections) == 2  # bands for tau_S 0.3 and 0.1 only (figures.yaml `bands`)
    assert all(line.get_marker() in (None, "None", "") for line in ax.get_lines() if len(line.get_xdata()) == 20)
    assert ax.get_ylabel() == "test success"
    plt.close(fig)
    note = plot.footer(spec, [spec.panel("fig3d")], data, st, {})
    assert r"band (ADAE, $\tau_S$ = 0.1, ADAE, $\tau_S$ = 0.3 only): min-max across seeds" in note
    assert "final goal at the episode's last step" in note and curves.SOLVER_NOTE not in note


def test_a_short_curve_draws_every_seed_instead_of_a_band(spec):
    """Early Fig. 4d: seeds of AD and ADAE either learn or stay at 0. A min-max band would span
    the axis and cover the other variant; each seed drawn thin shows the split instead, and
    the footer says so. A long curve of the same seeds keeps its band."""
    st = curves.Style("minmax", 5, 5, 100, 0, "early")
    split = [[0.6, 0.9, 0.93], [0.0, 0.0, 0.0], [0.7, 0.8, 0.97]]
    data = _tidy("fig4d", {"vanilla": [[0.0] * 3] * 3, "ad": split, "adae": split[::-1]}, "chestpush")
    panel = spec.panel("fig4d")
    fig, ax = plt.subplots()
    plot.draw_panel(ax, panel, data, "name", curves.fitted(st, data), {"chestpush": 1.0}, spec)
    plt.close(fig)
    assert not ax.collections  # no band
    # the seeds at 0 lie under vanilla's line: the panel counts them (the legend may be a row's)
    assert "seeds at 0 throughout: vanilla 3/3, AD 1/3, ADAE 1/3" in [t.get_text() for t in ax.texts]
    assert ax.get_legend_handles_labels()[1][:3] == ["vanilla (3/5 seeds)", "AD (3/5 seeds)", "ADAE (3/5 seeds)"]
    ad = [line for line in ax.get_lines() if len(line.get_xdata()) and mcolors.same_color(line.get_color(), "#d62728")]
    thin = sorted(tuple(line.get_ydata()) for line in ad if line.get_alpha() is not None)
    assert thin == sorted(tuple(s) for s in split)  # each seed, the one that stays at 0 too
    mean = [line for line in ad if line.get_alpha() is None]
    np.testing.assert_allclose(mean[0].get_ydata(), np.mean(split, axis=0))
    assert mean[0].get_linewidth() > 2 * max(line.get_linewidth() for line in ad if line.get_alpha() is not None)
    note = plot.footer(spec, [panel], data, curves.fitted(st, data), {"chestpush": 1.0})
    assert "line: mean over seeds; thin: each seed, unsmoothed; no band; no smoothing" in note

    long = _tidy("fig4d", {v: [list(np.linspace(0, y, 12)) for y in (0.2, 0.9)] for v in ("vanilla", "ad", "adae")},
                 "chestpush")
    fig, ax = plt.subplots()
    plot.draw_panel(ax, panel, long, "name", st, {}, spec)
    plt.close(fig)
    assert len(ax.collections) == 3 and all(line.get_alpha() != 0.35 for line in ax.get_lines())
    assert "band: min-max across seeds" in plot.footer(spec, [panel], long, st, {})


def test_a_panel_without_runs_says_so_and_numbers_no_epochs(spec):
    fig, ax = plt.subplots()
    empty = pd.DataFrame(columns=["panel", "variant", "seed", "epoch", "success"])
    plot.draw_panel(ax, spec.panel("fig4a"), empty, "label", curves.Style("minmax", 5, 5, 100, 0, "early"), {},
                    spec)
    texts = [t.get_text() for t in ax.texts]
    ticks = list(ax.get_xticks())
    plt.close(fig)
    assert "no finished runs" in texts and ticks == []
