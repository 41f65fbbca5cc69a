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


# Named targets:  snakemake fig3 | fig4 | fig3a .. fig4i | stats | claims | cost |
#                 report_assets | paper | ceilings | runs


rule fig3:
    input:
        figure_outputs(SCALE, ["fig3"] + [p.id for p in SPEC.panels_of("fig3")]),


rule fig4:
    input:
        figure_outputs(SCALE, ["fig4"] + [p.id for p in SPEC.panels_of("fig4")]),


for _panel in PANELS:

    rule:
        name:
            _panel
        input:
            figure_outputs(SCALE, [_panel]),


rule runs:
    """Train every run of the grid (no plotting)."""
    input:
        [r.progress(SCALE) for r in RUNS],


rule ceilings:
    input:
        ceiling_files(SCALE, SPEC.tasks) if config["ceiling"] else [],


rule stats:
    input:
        f"results/{SCALE}/stats.csv",
        f"results/{SCALE}/stats.md",


rule claims:
    input:
        f"results/{SCALE}/claims.md",


rule cost:
    input:
        f"results/{SCALE}/cost.md",


rule report_assets:
    """Everything `snakemake --report` embeds."""
    input:
        [f"figures/{SCALE}/{i}.png" for i in PANELS + FIGURES],
        [f"results/{SCALE}/{f}.csv" for f in FIGURES],
        f"results/{SCALE}/claims.html",


rule paper:
    input:
        paper_output(SCALE),
