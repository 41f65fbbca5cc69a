"""a2.experiments.claims_report: the report rendered as Markdown, HTML and LaTeX from the same
tables, and a check with fewer seeds than the scale's named as such."""

import numpy as np
import pandas as pd
import pytest
from synthetic import RULES, per_seed_frame, write_synthetic

from a2.experiments import claims, claims_report, claims_spec, stats
from a2.experiments.aggregate_view import COLUMNS as AGGREGATE_COLUMNS
from a2.experiments.aggregate_view import aggregate_table
from a2.experiments.tidy import aggregate_panel


def test_claims_name_a_check_with_fewer_seeds_than_the_scale():
    """A partial panel (new variants at 3 seeds beside finished ones at 5) must not pass for
    a 5-seed verdict: its rows say how many seeds each curve had, and so does the summary."""
    df = pd.DataFrame([dict(panel="p", variant=v, seed=s, final=f, auc=f, spread=0.0)
                       for v, base, n in (("a", 0.8, 3), ("b", 0.2, 5), ("c", 0.1, 5))
                       for s, f in zip(range(n), base + np.array([0, .01, -.01, .02, -.02])[:n])])
    checks = [claims_spec.CheckSpec(f"X.{a}", "X", "p", "x", "auc", "greater",
                                  ((1.0, claims_spec.Contrast("p", (a,), ("c",))),)) for a in ("a", "b")]
    claim = claims_spec.ClaimSpec("X", "t", "paper", "t", "", tuple(checks))
    results = claims.evaluate([claim], df, claims.Rules(0.05, 0.1))
    assert [r.seeds for r in results[0].checks] == [(3, 5), (5, 5)]
    assert [r.design for r in results[0].checks] == ["unpaired, 3 + 5 seeds", "paired, 5 seeds"]
    cfg = dict(final_epochs=5, bootstrap_samples=500, min_effect=0.05, equivalence_margin=0.1)
    empty = pd.DataFrame(columns=AGGREGATE_COLUMNS)
    md = claims_report.Report(results, "paper", 5, cfg, empty).markdown()
    rows = {r.split("|")[1].strip(): [c.strip() for c in r.split("|")[1:-1]] for r in md.splitlines()
            if r.startswith("| X")}
    assert rows["X.a"][-2:] == ["supports", "3-5 seeds per curve"] and rows["X.b"][-2:] == ["supports", ""]
    assert rows["X"][2] == "supports*"  # the summary marks it too, and the sheet
    assert "X & t & supports* & 2/0/0" in claims_report.Report(results, "paper", 5, cfg, empty).latex()
    assert "supports &" in claims_report.Report(results, "paper", 3, cfg, empty).latex()  # 3 seeds: not partial
    assert claims_report.seed_note((1, 1), 5) == "1 seed per curve" and claims_report.seed_note((5, 5), 5) == ""


def test_report_renders_markdown_html_and_latex_from_the_same_tables(spec):
    df = per_seed_frame({(p.id, v.id): [0.5 + 0.1 * v.eta + 0.01 * i for i in range(5)]
                         for p in spec.panels for v in p.variants})
    claim_specs, agg = claims_spec.load(spec)
    results = claims.evaluate(claim_specs, df, RULES)
    cfg = dict(final_epochs=5, bootstrap_samples=200, min_effect=0.05, equivalence_margin=0.1)
    report = claims_report.Report(results, "smoke", 5, cfg, aggregate_table(spec, agg, df, 200, 0))
    md, page = report.markdown(), report.html("t")
    assert md.count("\n## C") == 10 and "\n## F1:" in md and claims_report.SCALE_CAVEATS["smoke"] in md
    assert "so its grid 'vanilla' ran our AD setting" in md[md.index("## C1:"):md.index("## C2:")]
    assert "Caveat" not in md[md.index("## C5:"):md.index("## C6:")]
    assert page.count("<table") == md.count("\n|:") and "&lt;" not in md
    assert report.latex().count("\\\\") == 11  # header + the ten claims of the paper
    assert "first 12 epochs" in claims_report.Report(results, "quick", 5, cfg, report.aggregate).markdown()


@pytest.mark.slow
def test_stats_and_claims_end_to_end(tree, spec):
    write_synthetic(tree, "smoke", [11, 22, 33, 44, 55], epochs=12)
    tidy = pd.concat([aggregate_panel(spec, p.id, "smoke", [11, 22, 33, 44, 55], False, tree)[0]
                      for p in spec.panels], ignore_index=True)
    seeds = stats.per_seed(tidy, 5)
    assert len(seeds) == sum(len(p.variants) for p in spec.panels) * 5
    summary = stats.summarise(tidy, seeds)
    assert len(summary) == sum(len(p.variants) for p in spec.panels)
    assert (summary.final_ci_low <= summary.final_mean).all() and (summary.final_mean <= summary.final_ci_high).all()
    md = stats.stats_markdown(summary, "smoke", 5)
    assert md.count("## fig") == 15
    claim_specs, agg = claims_spec.load(spec)
    results = claims.evaluate(claim_specs, seeds, claims.Rules(0.05, 0.1))
    verdict = {c.spec.id: c.verdict for c in results}
    # the synthetic curves are built so that demonstrations clearly help and tau does nothing
    assert verdict["C1"] == "supports" and verdict["C2"] == "supports"
    assert verdict["C7"] == "supports"
    assert all(v in ("supports", "contradicts", "cannot tell") for v in verdict.values())
    cfg = dict(final_epochs=5, bootstrap_samples=200, min_effect=0.05, equivalence_margin=0.1)
    report = claims_report.Report(results, "paper", 5, cfg, aggregate_table(spec, agg, seeds, 200, 0))
    assert not any(c in report.markdown() for c in claims_report.SCALE_CAVEATS.values())
