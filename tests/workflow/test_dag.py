"""The Snakemake DAG: run grid size, config validation, and that restyling never retrains."""

import time
from pathlib import Path

from conftest import job_counts, snakemake

import figspec

NO_PROFILE = ("--workflow-profile", "none")


def test_grid_is_derived_from_the_declaration(spec):
    seeds = [11, 22, 33, 44, 55]
    fig3 = spec.runs(seeds, spec.panels_of("fig3"))
    fig4 = spec.runs(seeds, spec.panels_of("fig4"))
    both = spec.runs(seeds)
    assert len(spec.panels_of("fig3")) == 6 and len(spec.panels_of("fig4")) == 9
    assert len(fig3) == 3 * (5 + 6) * 5       # eta and tau ablations on three pairs
    assert len(fig4) == 9 * 3 * 5             # vanilla / AD / ADAE on nine panels
    # Fig. 4's vanilla, AD and ADAE runs on the ablation pairs are the same runs as Fig. 3's
    assert len(set(fig3) & set(fig4)) == 3 * 3 * 5
    assert len(both) == 255
    assert all(r in both for p in spec.panels for r in spec.panel_runs(p, seeds))


def test_variant_colours_are_one_per_variant(spec):
    colours = [v.color for v in spec.variants.values()]
    assert len(set(colours)) == len(colours)
    names = {v.name for p in spec.panels_of("fig4") for v in p.variants}
    assert names == {"vanilla", "AD", "ADAE"}


def test_default_dry_run_plans_255_training_runs(workdir):
    proc = snakemake(workdir, "-n", *NO_PROFILE)
    counts = job_counts(proc.stdout)
    assert counts["train"] == 51  # batch: variant -> one job per task/agent/variant, 5 seeds each
    assert counts["plot_panel"] == 15 and counts["plot_figure"] == 2
    assert "255 training runs planned" in proc.stderr
    assert "--config scale=quick" in proc.stderr  # paper scale suggests a first look
    assert proc.stderr.count("training runs planned") == 1


def test_cost_table_gives_core_hour_estimate(workdir):
    rows = ["task,agent,scale,epochs,seconds_per_epoch,seconds_per_run"]
    for task, agent in {(r.task, r.agent) for r in figspec.load(workdir / "config/figures.yaml").runs([11])}:
        rows.append(f"{task},{agent},quick,6,60,360")
    (workdir / "config" / "cost_table.csv").write_text("\n".join(rows) + "\n")
    proc = snakemake(workdir, "-n", *NO_PROFILE, "--config", "scale=quick")
    assert "255 training runs planned" in proc.stderr
    assert "25.5 core-hours" in proc.stderr  # 255 runs x 360 s
    proc = snakemake(workdir, "-n", *NO_PROFILE)  # paper rows absent
    assert "estimate unavailable" in proc.stderr


def test_bad_config_value_stops_before_any_job(workdir):
    proc = snakemake(workdir, "-n", *NO_PROFILE, "--config", "scale=huge", check=False)
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert "config key 'scale'" in out and "paper, quick, smoke" in out
    assert "Job stats" not in out
    proc = snakemake(workdir, "-j1", *NO_PROFILE, "--config", "band=wide", "smoothing_window=0", check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "config key 'band'" in out and "minmax, bootstrap95" in out
    assert "config key 'smoothing_window'" in out
    assert not (workdir / "results").exists()


def test_restyling_never_retrains(workdir, fake_a2):
    """Train a small grid for real (fake a2), then edit the plotting code and labels."""
    cfg = ("--config", "scale=smoke", "seeds=[11,22]")
    snakemake(workdir, "-j2", *NO_PROFILE, "fig4a", "fig3d", *cfg)
    assert (workdir / "figures/smoke/fig4a.png").stat().st_size > 0
    # the resume file the trainer leaves behind is not an output: Snakemake keeps it
    assert (workdir / "results/smoke/runs/griddoorkey15-dqn/eta0-taunone/seed11/checkpoint.pt").exists()
    time.sleep(1.1)
    plot = workdir / "workflow/scripts/plot.py"
    plot.write_text(plot.read_text() + "\n# restyled\n")
    labels = workdir / "config/figures.yaml"
    labels.write_text(labels.read_text().replace('label: "AD, η = 0.75"', 'label: "AD (η 0.75)"'))
    agg = workdir / "workflow/scripts/aggregate.py"
    agg.touch()
    proc = snakemake(workdir, "-n", *NO_PROFILE, "fig4a", "fig3d", *cfg)
    counts = job_counts(proc.stdout)
    assert counts.get("plot_panel", 0) == 2, proc.stdout[-3000:]
    assert counts.get("train", 0) == 0, proc.stdout[-3000:]
    # also after the change ran, nothing is left to do and still no training
    snakemake(workdir, "-j2", *NO_PROFILE, "fig4a", "fig3d", *cfg)
    proc = snakemake(workdir, "-n", *NO_PROFILE, "fig4a", "fig3d", *cfg)
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_partial_mode_trains_nothing_new(workdir, fake_a2):
    cfg = ("--config", "scale=smoke", "seeds=[11,22]")
    snakemake(workdir, "-j2", *NO_PROFILE, "results/smoke/runs/griddoorkey15-dqn/eta0-taunone/seed11/progress.csv",
              *cfg, "batch=none")  # one run alone (in a batch its group's seeds would come along)
    strict = job_counts(snakemake(workdir, "-n", *NO_PROFILE, "fig4a", *cfg).stdout)
    assert strict["train"] == 3  # vanilla {22}, AD {11, 22}, ADAE {11, 22}
    partial = job_counts(snakemake(workdir, "-n", *NO_PROFILE, "fig4a", *cfg[:-1], "seeds=[11,22]",
                                   "allow_partial=true").stdout)
    assert partial.get("train", 0) == 0 and partial["plot_panel"] == 1
    snakemake(workdir, "-j2", *NO_PROFILE, "fig4a", *cfg, "allow_partial=true")
    tidy = (workdir / "results/smoke/tidy/fig4a.csv").read_text()
    assert tidy.count("\n") == 1 + 4  # header + 4 epochs of the single finished run


def test_named_targets_exist(workdir, spec):
    rules = set(snakemake(workdir, "--list-rules", *NO_PROFILE).stdout.split())
    wanted = {"all", "fig3", "fig4", "stats", "claims", "cost", "report_assets", "paper", "runs", "ceilings"}
    assert wanted | {p.id for p in spec.panels} <= rules
    proc = snakemake(workdir, "-n", *NO_PROFILE, "fig3a", "--config", "seeds=[11]", "scale=smoke")
    assert job_counts(proc.stdout)["train"] == 5  # a panel needs only its own runs
    proc = snakemake(workdir, "-n", *NO_PROFILE, "fig4", "claims", "--config", "seeds=[11]", "scale=smoke")
    counts = job_counts(proc.stdout)
    assert counts["plot_panel"] == 9 and counts["aggregate_panel"] == 15  # claims need Fig. 3 data too


def test_paper_sheet_falls_back_to_a_note_without_latexmk(workdir):
    proc = snakemake(workdir, "-n", *NO_PROFILE, "paper", "--config", "seeds=[11]", "scale=smoke")
    counts = job_counts(proc.stdout)
    import shutil
    if shutil.which("latexmk"):
        assert counts["paper_pdf"] == 1
    else:
        assert counts["paper_note"] == 1 and "paper_pdf" not in counts


def test_profiles_parse():
    import yaml
    root = Path(__file__).resolve().parents[2]
    default = yaml.safe_load((root / "profiles/default/config.yaml").read_text())
    assert default["cores"] == 2 and default["rerun-incomplete"] is True
    slurm = yaml.safe_load((root / "profiles/slurm/config.yaml").read_text())
    assert slurm["executor"] == "slurm" and slurm["default-resources"]["cpus_per_task"] == 1


def test_batch_modes_and_adding_a_seed_trains_only_the_new_runs(workdir, fake_a2):
    cfg = ("--config", "scale=smoke")
    for mode, jobs in (("variant", 3), ("panel", 1), ("none", 6)):
        proc = snakemake(workdir, "-n", *NO_PROFILE, "fig4a", *cfg, "seeds=[11,22]", f"batch={mode}")
        assert job_counts(proc.stdout)["train"] == jobs, mode
    snakemake(workdir, "-j2", *NO_PROFILE, "fig4a", *cfg, "seeds=[11,22]")
    runs = workdir / "results/smoke/runs/griddoorkey15-dqn"
    before = {p: p.stat().st_mtime_ns for p in runs.glob("*/seed*/progress.csv")}
    assert len(before) == 6
    proc = snakemake(workdir, "-j2", "-p", *NO_PROFILE, "fig4a", *cfg, "seeds=[11,22,33]")
    out = proc.stdout + proc.stderr
    assert job_counts(out)["train"] == 3 and "--seeds" not in out  # three batches of one run
    assert all(p.stat().st_mtime_ns == t for p, t in before.items())  # finished runs untouched
    assert len(list(runs.glob("*/seed33/progress.csv"))) == 3


def test_a_batch_job_trains_all_its_runs_with_one_command(workdir, fake_a2):
    proc = snakemake(workdir, "-n", "-p", *NO_PROFILE, "fig4a", "--config", "scale=smoke", "seeds=[11,22]")
    out = proc.stdout
    assert "--eta 0.75 --tau 0.3 --seeds 11,22 --scale smoke" in out
    assert "--out results/smoke/runs/griddoorkey15-dqn/eta0.75-tau0.3 " in out
