"""a2.experiments.aggregate_view: what rule aggregate_view runs, from per-seed metrics to its
table and figure."""

from pathlib import Path

from synthetic import per_seed_frame

from a2.experiments.aggregate_view import COLUMNS, aggregate_view

REPO = Path(__file__).resolve().parents[2]


def test_the_view_covers_every_panel_with_all_its_variants_and_draws_them(spec, tmp_path):
    df = per_seed_frame({(p.id, v.id): [0.5 + 0.1 * v.eta + 0.01 * i for i in range(5)]
                         for p in spec.panels_of("fig4")[:2] for v in p.variants})
    df.to_csv(tmp_path / "per_seed.csv", index=False)
    out = [tmp_path / "aggregate.pdf", tmp_path / "aggregate.png"]
    table = aggregate_view(REPO / "config/figures.yaml", REPO / "config/claims.yaml", tmp_path / "per_seed.csv",
                           50, 0, "smoke", out)
    assert list(table.columns) == COLUMNS and set(table.scope) == {"fig4a", "fig4b", "all panels"}
    assert table["low"].le(table["estimate"]).all() and table["estimate"].le(table["high"]).all()
    assert all(p.stat().st_size > 1000 for p in out)


def test_iqm_pools_scores_normalised_by_each_tasks_solver_and_flags_degenerate_intervals(spec, tmp_path):
    """Two tasks whose solvers reach 0.5 and 1.0: every run at its solver's level pools to an
    IQM of 1 once normalised (raw, half the runs would sit at 0.5); P(improvement) is the same
    either way, and where every AD run beats every vanilla run its interval is degenerate."""
    import json

    import numpy as np

    from a2.envs import task_spec
    from a2.experiments.aggregate_view import NORMALISED, RAW, aggregate_table, degenerate
    from a2.experiments.claims_spec import load as load_claims

    panels = spec.panels_of("fig4")[:2]
    level = {panels[0].task: 0.5, panels[1].task: 1.0}
    df = per_seed_frame({(p.id, v.id): [level[p.task] * (0.2 if v.id == "vanilla" else 1.0)] * 5
                         for p in panels for v in p.variants})
    _, decl = load_claims(spec)
    normalised = aggregate_table(spec, decl, df, 200, 0, level)
    raw = aggregate_table(spec, decl, df, 200, 0)
    iqm = normalised[(normalised.statistic == "IQM") & (normalised.scope == "all panels") & (normalised.compared == "AD")]
    assert set(iqm.scores) == {NORMALISED} and np.allclose(iqm.estimate, 1.0)
    raw_iqm = raw[(raw.statistic == "IQM") & (raw.scope == "all panels") & (raw.compared == "AD")]
    assert set(raw_iqm.scores) == {RAW} and np.allclose(raw_iqm.estimate, 0.75)
    poi = normalised.statistic == "P(improvement)"
    assert np.allclose(normalised[poi].estimate, raw[poi].estimate)
    ad_vanilla = normalised[poi & (normalised.compared == "AD > vanilla")]
    assert degenerate(ad_vanilla.low, ad_vanilla.high).all()
    for task, ceiling in level.items():  # the ceiling files the rule reads
        (tmp_path / f"{task}.json").write_text(json.dumps(
            {"task": task, "solver_success": ceiling, "success_rule": task_spec(task).success_rule}))
    df.to_csv(tmp_path / "per_seed.csv", index=False)
    table = aggregate_view(REPO / "config/figures.yaml", REPO / "config/claims.yaml", tmp_path / "per_seed.csv",
                           200, 0, "smoke", [tmp_path / "a.png"], sorted(tmp_path.glob("*.json")))
    assert table.equals(normalised)


def test_profiles_show_the_share_of_normalised_runs_above_each_threshold(spec):
    """AD runs at their task's solver level (normalised 1.0) stay in the profile up to 1,
    vanilla runs at a fifth of it drop out past 0.2; without solver lines there is no profile
    (raw success of two tasks is not one scale)."""
    import numpy as np

    from a2.experiments.aggregate_view import profiles
    from a2.experiments.claims_spec import load as load_claims

    panels = spec.panels_of("fig4")[:2]
    level = {panels[0].task: 0.5, panels[1].task: 1.0}
    df = per_seed_frame({(p.id, v.id): [level[p.task] * (0.2 if v.id == "vanilla" else 1.0)] * 5
                         for p in panels for v in p.variants})
    _, decl = load_claims(spec)
    ids = [p.id for p in panels]
    prof = profiles(spec, decl, df, 100, 0, level, ids)
    assert set(prof.variant) == set(decl["variants"])
    ad, vanilla = prof[prof.variant == "AD"], prof[prof.variant == "vanilla"]
    assert np.allclose(ad[ad.threshold < 0.99].share, 1.0) and np.allclose(ad[ad.threshold >= 1.0].share, 0.0)
    assert np.allclose(vanilla[vanilla.threshold >= 0.2].share, 0.0)
    assert ad["color"].iloc[0] == panels[0].variants[[v.id for v in panels[0].variants].index("ad")].color
    assert profiles(spec, decl, df, 100, 0, {}, ids).empty


def test_the_caveat_counts_the_runs_each_panel_holds(spec):
    """A panel of 5 seeds beside panels of one (the early scale while its seeds come in): the
    warning says 1-5 runs, not a fixed 5; a view of 5 everywhere says 5; an empty one, none."""
    import pandas as pd

    from a2.experiments.aggregate_view import aggregate_table, caveat
    from a2.experiments.claims_spec import load as load_claims

    _, decl = load_claims(spec)
    first, second = spec.panels_of("fig4")[:2]
    groups = {(first.id, v.id): [0.5 + 0.1 * i for i in range(5)] for v in first.variants}
    full = aggregate_table(spec, decl, per_seed_frame(groups), 50, 0)
    assert caveat(full).startswith("descriptive: 5 runs per variant and panel")
    groups.update({(second.id, v.id): [0.4] for v in second.variants})
    assert caveat(aggregate_table(spec, decl, per_seed_frame(groups), 50, 0)).startswith("descriptive: 1-5 runs ")
    assert caveat(pd.DataFrame(columns=COLUMNS)) == "descriptive; the verdicts are the claims report's"
