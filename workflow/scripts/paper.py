"""Build the results sheet (rule paper_pdf): write the sheet's settings file, run latexmk."""


import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from scriptlog import open_log  # noqa: E402


def _main(smk) -> None:
    log = open_log(smk)
    out = Path(smk.output[0]).resolve()
    build = out.parent
    build.mkdir(parents=True, exist_ok=True)
    figdir = Path(smk.input.figures[0]).resolve().parent
    band = "min-max across seeds" if smk.params.band == "minmax" else "a 95\\% bootstrap CI of the mean"
    (build / "a2config.tex").write_text(
        f"\\newcommand{{\\figdir}}{{{figdir}/}}\n"
        f"\\newcommand{{\\scalename}}{{{smk.wildcards.scale}}}\n"
        f"\\newcommand{{\\nseeds}}{{{smk.params.n_seeds}}}\n"
        f"\\newcommand{{\\bandname}}{{{band}}}\n"
        f"\\newcommand{{\\smoothing}}{{{smk.params.window}}}\n"
        f"\\newcommand{{\\claimstable}}{{{Path(smk.input.claims).resolve()}}}\n")
    env = dict(os.environ, TEXINPUTS=f"{build}:{Path(smk.input.tex).resolve().parent}:")
    cmd = ["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error", f"-outdir={build}",
           str(Path(smk.input.tex).resolve())]
    subprocess.run(cmd, check=True, env=env, stdout=log, stderr=subprocess.STDOUT)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
