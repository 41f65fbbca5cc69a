"""Rules plot_panel and plot_figure: a panel, or a whole figure, of learning curves from its
tidy CSV and the solver ceilings, as PDF and PNG (a2.experiments.plot holds how)."""

from a2.experiments.scriptlog import open_log

smk = snakemake  # noqa: F821  (the object Snakemake gives a script)
log = open_log(smk)  # first, so that everything below, an import error too, lands in the rule's log

from a2.experiments.curves import Style  # noqa: E402
from a2.experiments.plot import draw  # noqa: E402

p = smk.params
style = Style(p.band, int(p.window), int(p.n_seeds), int(p.n_boot), int(p.boot_seed), smk.wildcards.scale)
panel = smk.wildcards.panel if smk.rule == "plot_panel" else None
figure = None if panel else smk.wildcards.fig
rows = draw(smk.input.spec, smk.input.csv, smk.input.get("ceiling", []), style, panel, figure,
            [smk.output.pdf, smk.output.png])
print(f"plotted {panel or figure}: {rows} rows -> {smk.output.pdf}, {smk.output.png}", file=log)
