"""Rules aggregate_panel and aggregate_figure: the runs of one panel, or the panels of one
figure, as one tidy CSV (a2.experiments.tidy holds how)."""

from a2.experiments.scriptlog import open_log

smk = snakemake  # noqa: F821  (the object Snakemake gives a script)
log = open_log(smk)  # first, so that everything below, an import error too, lands in the rule's log

from a2.experiments.spec import load  # noqa: E402
from a2.experiments.tidy import aggregate_panel, concat_panels, runs_in  # noqa: E402

if smk.rule == "aggregate_panel":
    tidy, missing = aggregate_panel(load(smk.input.spec), smk.wildcards.panel, smk.wildcards.scale,
                                    smk.params.seeds, smk.params.allow_partial)
    if missing:
        print(f"allow_partial: {len(missing)} runs missing:", *missing, sep="\n  ", file=log)
else:
    tidy = concat_panels(smk.input.tables)
tidy.to_csv(smk.output[0], index=False)
print(f"wrote {smk.output[0]}: {len(tidy)} rows from {runs_in(tidy)} runs", file=log)
