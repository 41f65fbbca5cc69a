"""a2.experiments.sheet: the results sheet's settings, and latexmk run where the sheet is built."""

import json
import os
import sys

from a2.experiments.sheet import build_sheet, settings_tex


def test_settings_name_the_figures_scale_seeds_band_and_claims(tmp_path):
    tex = settings_tex(tmp_path / "figs", "paper", 5, "minmax", 5, tmp_path / "claims_table.tex")
    assert f"\\newcommand{{\\figdir}}{{{tmp_path / 'figs'}/}}" in tex
    assert "\\newcommand{\\bandname}{min-max across seeds}" in tex and "\\newcommand{\\nseeds}{5}" in tex
    assert "95\\% bootstrap CI" in settings_tex(tmp_path, "quick", 3, "bootstrap95", 1, tmp_path / "c.tex")


def test_latexmk_builds_beside_the_output_with_the_sheet_on_texinputs(tmp_path, monkeypatch):
    """A stand-in latexmk records how it was called: output folder, TEXINPUTS, the sheet."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    fake = bindir / "latexmk"
    fake.write_text(f"#!{sys.executable}\nimport json, os, sys\n"
                    f"json.dump({{'argv': sys.argv[1:], 'texinputs': os.environ['TEXINPUTS']}}, "
                    f"open({str(tmp_path / 'call.json')!r}, 'w'))\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{os.environ['PATH']}")
    (tmp_path / "paper").mkdir()
    sheet = tmp_path / "paper" / "a2_sheet.tex"
    sheet.write_text("")
    out = tmp_path / "results/paper/paper/a2_sheet.pdf"
    with open(tmp_path / "latexmk.log", "w") as log:
        build_sheet(sheet, out, tmp_path / "figures/paper/fig4a.pdf", tmp_path / "claims_table.tex", "paper",
                    5, "minmax", 5, log)
    call = json.loads((tmp_path / "call.json").read_text())
    assert call["argv"][-1] == str(sheet) and f"-outdir={out.parent}" in call["argv"]
    assert call["texinputs"] == f"{out.parent}:{sheet.parent}:"
    assert "\\newcommand{\\scalename}{paper}" in (out.parent / "a2config.tex").read_text()
