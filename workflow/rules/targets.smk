# Cheap bookkeeping rules: on a cluster they run where snakemake itself runs.
localrules:
    aggregate_panel,
    aggregate_figure,
    plot_panel,
    plot_figure,
    summarise_stats,
    evaluate_claims,
    tabulate_cost,
    paper_pdf,
    paper_note,


# Named targets:  snakemake fig3 | fig4 | subgoals | fig3a .. fig4i, subgoalsa .. | stats | claims | cost |
#                 report_assets | paper | ceilings | runs
# Their inputs go through built*() (common.smk): all of them when jobs run; with
# `--report` alone only what exists, so a report of any target embeds what was built.


for _fig in FIGURES:  # fig3, fig4, subgoals: the figure and each of its panels

    rule:
        name:
            _fig
        input:
            built_figures(SCALE, [_fig] + [p.id for p in SPEC.panels_of(_fig)]),


for _panel in PANELS:

    rule:
        name:
            _panel
        input:
            built_figures(SCALE, [_panel]),


rule runs:
    """Train every run of the grid (no plotting)."""
    input:
        [r.progress(SCALE) for r in RUNS],


rule ceilings:
    input:
        ceiling_files(SCALE, SPEC.tasks) if config["ceiling"] else [],


rule stats:
    input:
        built_stats(SCALE),


rule claims:
    input:
        built_claims(SCALE),


rule cost:
    input:
        f"results/{SCALE}/cost.md",


rule report_assets:
    """Everything `snakemake --report` embeds."""
    input:
        built(*[f"figures/{SCALE}/{i}.png" for i in PANELS + FIGURES]),
        built(*[f"results/{SCALE}/{f}.csv" for f in FIGURES]),
        built_claims(SCALE),


rule paper:
    input:
        built_paper(SCALE),
