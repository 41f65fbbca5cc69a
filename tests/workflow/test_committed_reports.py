"""The committed reports are what today's code makes of the committed runs.

A change to the statistics or the claims code that is committed without rerunning
``snakemake claims stats`` leaves results/<scale>/claims.md and stats.md describing code that
no longer exists (it happened once: claims.md lacked its "Seeds that learn at all" section).
These tests rebuild both reports in process from the committed runs, through the functions
the workflow's scripts call, and compare them with the committed files byte for byte.
"""

import pytest
import yaml
from workflow_helpers import REPO

from a2.experiments.aggregate_view import aggregate_view
from a2.experiments.claims_report import claims_report
from a2.experiments.spec import load
from a2.experiments.stats import statistics, stats_markdown
from a2.experiments.tidy import aggregate_panel, concat_panels

pytestmark = pytest.mark.slow  # every curve panel aggregated, 10,000 bootstrap resamples: about 30 s

CONFIG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
SPEC_PATH, CLAIMS_PATH = REPO / "config" / "figures.yaml", REPO / "config" / "claims.yaml"
SCALES = [s for s in ("paper", "early") if (REPO / f"results/{s}/claims.md").exists()]
"""The scales whose reports are committed (early's arrive with its 5 seeds)."""


@pytest.fixture(scope="module", params=SCALES)
def rebuilt(request, tmp_path_factory):
    """(scale, stats.md, claims.md), made from the scale's committed runs as the workflow makes
    them with ``allow_partial=true`` and the default config."""
    scale, seeds, out = request.param, CONFIG["seeds"], tmp_path_factory.mktemp("reports")
    spec = load(SPEC_PATH)
    tables = []
    for figure in spec.curve_figures():
        panels = []
        for panel in spec.panels_of(figure):  # as rules aggregate_panel and aggregate_figure write them
            panels.append(out / f"{panel.id}.csv")
            aggregate_panel(spec, panel.id, scale, seeds, True, root=REPO)[0].to_csv(panels[-1], index=False)
        tables.append(out / f"{figure}.csv")
        concat_panels(panels).to_csv(tables[-1], index=False)
    per_seed, summary = statistics(tables, CONFIG["final_epochs"], float(CONFIG["min_effect"]))
    per_seed.to_csv(out / "per_seed.csv", index=False)
    drawn = set(per_seed.panel)  # as rule aggregate_view picks its solver files, from the panels with runs
    ceilings = [str(REPO / f"results/{scale}/ceiling/{task}.json") for task in spec.aggregate_tasks(drawn.__contains__)]
    aggregate = aggregate_view(SPEC_PATH, CLAIMS_PATH, out / "per_seed.csv", CONFIG["bootstrap_samples"],
                               CONFIG["bootstrap_seed"], scale, [out / "aggregate.png"], ceilings)
    aggregate.to_csv(out / "aggregate.csv", index=False, float_format="%.6g")
    cfg = {k: CONFIG[k] for k in ("final_epochs", "bootstrap_samples", "min_effect", "equivalence_margin")}
    claims = claims_report(SPEC_PATH, CLAIMS_PATH, out / "per_seed.csv", out / "aggregate.csv", scale,
                           len(seeds), cfg)
    return scale, stats_markdown(summary, scale, CONFIG["final_epochs"]), claims.markdown()


def rerun(scale: str) -> str:
    return f"rerun: snakemake -j2 stats claims --config scale={scale} allow_partial=true, and commit results/{scale}/"


def test_the_committed_stats_are_what_the_code_makes_of_the_committed_runs(rebuilt):
    scale, stats, _ = rebuilt
    assert stats == (REPO / f"results/{scale}/stats.md").read_text(), rerun(scale)


def test_the_committed_claims_are_what_the_code_makes_of_the_committed_runs(rebuilt):
    scale, _, claims = rebuilt
    assert claims == (REPO / f"results/{scale}/claims.md").read_text(), rerun(scale)
