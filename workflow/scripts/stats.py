"""Rule summarise_stats: per-seed final success, AUC and spread, and their summaries per panel
and variant, from the success-curve figures' tidy CSVs (a2.experiments.stats holds how)."""

from pathlib import Path

from a2.experiments.scriptlog import open_log

smk = snakemake  # noqa: F821  (the object Snakemake gives a script)
log = open_log(smk)  # first, so that everything below, an import error too, lands in the rule's log

from a2.experiments.stats import statistics, stats_markdown  # noqa: E402

final_epochs = int(smk.params.final_epochs)
per_seed, summary = statistics(smk.input.tables, final_epochs, float(smk.params.min_effect))
per_seed.to_csv(smk.output.per_seed, index=False)
summary.to_csv(smk.output.csv, index=False, float_format="%.6g")
Path(smk.output.md).write_text(stats_markdown(summary, smk.wildcards.scale, final_epochs))
print(f"{len(summary)} panel-variant rows from {len(per_seed)} runs", file=log)
