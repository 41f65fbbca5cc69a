"""Rule evaluate_claims: every claim of config/claims.yaml checked on the per-seed metrics, as
Markdown, HTML and the sheet's LaTeX table (a2.experiments.claims and claims_report hold how)."""

from pathlib import Path

from a2.experiments.scriptlog import open_log

smk = snakemake  # noqa: F821  (the object Snakemake gives a script)
log = open_log(smk)  # first, so that everything below, an import error too, lands in the rule's log

from a2.experiments.claims_report import claims_report  # noqa: E402

scale = smk.wildcards.scale
report = claims_report(smk.input.spec, smk.input.claims, smk.input.per_seed, smk.input.aggregate, scale,
                       int(smk.params.n_seeds), dict(smk.params.cfg))
Path(smk.output.md).write_text(report.markdown())
Path(smk.output.html).write_text(report.html(f"A2 claims ({scale})"))
Path(smk.output.tex).write_text(report.latex())
for c in report.claims:
    print(f"{c.spec.id}: {c.verdict}", file=log)
