"""Rule paper_pdf: the results sheet's settings file, then latexmk (a2.experiments.sheet holds how)."""

from a2.experiments.scriptlog import open_log

smk = snakemake  # noqa: F821  (the object Snakemake gives a script)
log = open_log(smk)  # first, so that everything below, an import error too, lands in the rule's log

from a2.experiments.sheet import build_sheet  # noqa: E402

build_sheet(smk.input.tex, smk.output[0], smk.input.figures[0], smk.input.claims, smk.wildcards.scale,
            smk.params.n_seeds, smk.params.band, smk.params.window, log)
