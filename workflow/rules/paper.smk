# The LaTeX results sheet (paper/a2_sheet.tex) built from the regenerated figures.
# Built only where latexmk exists; elsewhere `all` gets a short note on how to get it.


rule paper_pdf:
    input:
        tex="paper/a2_sheet.tex",
        figures=lambda wc: figure_outputs(wc.scale, PANELS + FIGURES, exts=("pdf",)),
        claims="results/{scale}/claims_table.tex",
        strips=lambda wc: render_outputs(wc.scale),
        code=experiment_code("sheet"),
    output:
        "results/{scale}/paper/a2_sheet.pdf",
    log:
        "results/{scale}/logs/paper.log",
    params:
        n_seeds=len(SEEDS),
        band=config["band"],
        window=config["smoothing_window"],
    threads: 1
    resources:
        runtime=10,
        mem_mb=config["mem_mb_default"],
    script:
        "../scripts/paper.py"


rule paper_note:
    output:
        "results/{scale}/paper/HOW_TO_BUILD.txt",
    log:
        "results/{scale}/logs/paper_note.log",
    threads: 1
    run:
        text = (
            "latexmk was not found, so the results sheet (paper/a2_sheet.tex) was not built.\n"
            "Install it, e.g. on Debian/Ubuntu:\n"
            "    sudo apt-get install -y latexmk texlive-latex-recommended\n"
            f"then run:  snakemake -j2 paper --config scale={wildcards.scale}\n"
            f"(the PDF lands in results/{wildcards.scale}/paper/a2_sheet.pdf).\n"
        )
        Path(output[0]).write_text(text)
        Path(log[0]).write_text(text)
        print(text, file=sys.stderr)
