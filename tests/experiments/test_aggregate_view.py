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
