# Shared set-up: config validation, the figure declaration, the run grid and
# the helpers every rule file uses. Included first by the top-level Snakefile.

import math
import re
import shutil
import sys
from pathlib import Path

import yaml
from snakemake.utils import validate

# The workflow's logic is the package layer a2.experiments (installed with the package:
# pip install -e ".[workflow]"); these rule files only hand it what Snakemake knows.
from a2.config import AGENT_CONFIGS  # the one list of agents
from a2.experiments import estimates, plan_checks  # plan_checks: the checks made before the first job
from a2.experiments.batches import train_groups
from a2.experiments.grid import SCALES, stale_message, stale_runs
from a2.experiments.sources import sources as experiment_code
from a2.experiments.spec import load as load_figures
from a2.runs.layout import PROGRESS, RUN_JSON, scale_runs_dir

SCHEMA = Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"


def _check_config(cfg):
    """Stop before any job with one line per wrong key, naming the allowed values (and the
    key meant, for a misspelt one); a message, not a traceback, and exit status 1."""
    lines = plan_checks.config_problems(cfg, yaml.safe_load(SCHEMA.read_text()))
    if lines:
        print(
            "[a2] error: invalid configuration (config/config.yaml or --config):\n"
            + "\n".join(f"  {line}" for line in lines),
            file=sys.stderr,
            flush=True,
        )
        sys.exit(1)


# `--config seeds=[11,22]` arrives as a list of strings and `seeds=11` as one int: normalise.
if isinstance(config.get("seeds"), (int, str)):
    config["seeds"] = [config["seeds"]]
if isinstance(config.get("seeds"), list):
    # a signed number becomes an int too, so that `seeds=[-3]` fails as a negative seed, not as text
    config["seeds"] = [
        int(s) if isinstance(s, str) and s.strip().lstrip("+-").isdigit() else s for s in config["seeds"]
    ]
# `--config allow_partial=true` arrives as the string 'true' (only True/False become booleans).
for _key, _prop in yaml.safe_load(SCHEMA.read_text())["properties"].items():
    if _prop.get("type") == "boolean" and isinstance(config.get(_key), str):
        _word = config[_key].strip().lower()
        if _word in ("true", "yes", "1", "false", "no", "0"):
            config[_key] = _word in ("true", "yes", "1")
_check_config(config)
validate(config, str(SCHEMA))  # snakemake's own check; also fills schema defaults

SCALE = config["scale"]
SEEDS = [int(s) for s in config["seeds"]]
SPEC = load_figures(Path(workflow.basedir) / "config" / "figures.yaml")
FIGURES = SPEC.figure_ids()
PANELS = [p.id for p in SPEC.panels]
RUNS = SPEC.runs(SEEDS)
# Finished runs trained with other loop settings than the scale has now (stale_runs):
# they stop only the targets that would draw them (run_inputs), so one stale run does not
# block the rest of its scale. Jobs need not re-read them.
_STALE = dict(stale_runs(RUNS, SCALE)) if workflow.is_main_process else {}
COST_TABLE_PATH = Path(workflow.basedir) / "config" / "cost_table.csv"
COST_TABLE = estimates.read_cost_table(COST_TABLE_PATH)
BATCH_SPEEDUPS = estimates.read_speedups(Path(workflow.basedir) / "config" / "batch_speedup.csv")
HAVE_LATEXMK = shutil.which("latexmk") is not None


wildcard_constraints:
    scale="|".join(SCALES),
    task="[a-z0-9]+",
    agent="|".join(AGENT_CONFIGS),
    eta=r"[0-9.]+",
    tau=r"none|[0-9.]+",
    seed=r"\d+",
    panel="|".join(PANELS),
    fig="|".join(FIGURES),


# -- report-only invocations ------------------------------------------------------


def _report_only():
    """True when this invocation only writes a report (``--report`` without running jobs).

    Snakemake stops a report at the first file marked for it that does not exist, and it
    tells the Snakefile nothing of the report (that is built after parsing, from the DAG
    of the targets), so the command line is read; ``--report-after-run`` runs the jobs
    first, so everything exists by then and nothing is filtered."""
    args = sys.argv[1:]
    asked = any(a == "--report" or a.startswith("--report=") for a in args)
    return asked and "--report-after-run" not in args and workflow.is_main_process


REPORT_ONLY = _report_only()
if REPORT_ONLY:
    print(
        "[a2] --report: the report embeds the results of the target(s) that exist now; "
        "build the others first (snakemake -j2 TARGET), then rerun --report.",
        file=sys.stderr,
    )


def built(*groups):
    """Target files; in a report-only invocation only the groups whose files all exist.

    A group is the files one job writes together (a panel's PDF and PNG), so that no job
    whose report file is missing enters the report's DAG."""
    out = {}
    for group in groups:
        files = [group] if isinstance(group, str) else list(group)
        if not REPORT_ONLY or all(Path(f).exists() for f in files):
            out.update(dict.fromkeys(files))  # a file shared by two groups is listed once
    return list(out)


def built_figures(scale, ids, exts=("pdf", "png")):
    """``figure_outputs`` of the panels or figures ``ids``, each kept or dropped whole (``built``)."""
    return built(*[figure_outputs(scale, [i], exts) for i in ids])


# -- resources and paths --------------------------------------------------------


def train_runtime_of(task, agent, scale):
    """Minutes for one solo run: cost-table seconds_per_run x runtime_safety + 5 (or the default)."""
    return estimates.runtime_minutes(
        task, agent, scale, COST_TABLE, config["runtime_safety"], config["default_runtime_min"]
    )


def panel_runs(panel_id):
    return SPEC.panel_runs(SPEC.panel(panel_id), SEEDS)


def run_inputs(scale, runs):
    """progress.csv files a figure needs; with allow_partial only those already there. A stale
    run among them stops the plan here, naming it and the fix, before any job."""
    stale = [(r, _STALE[r]) for r in runs if r in _STALE]
    if stale:
        raise ValueError(stale_message(stale, scale))
    files = [r.progress(scale) for r in runs]
    if config["allow_partial"]:
        files = [f for f in files if Path(f).exists()]
    return files


def ceiling_files(scale, tasks):
    if not config["ceiling"]:
        return []
    return [f"results/{scale}/ceiling/{t}.json" for t in sorted(set(tasks))]


def aggregate_ceilings(scale):
    """The solver files by which the aggregate view normalises (``FigureSpec.aggregate_tasks``),
    a panel having runs where they are planned or, with allow_partial, already there."""
    return ceiling_files(scale, SPEC.aggregate_tasks(lambda panel_id: bool(run_inputs(scale, panel_runs(panel_id)))))


def figure_outputs(scale, ids, exts=("pdf", "png")):
    return [f"figures/{scale}/{i}.{e}" for i in ids for e in exts]


def analysis_outputs(scale):
    return [f"results/{scale}/{f}.csv" for f in FIGURES] + [
        f"results/{scale}/stats.csv",
        f"results/{scale}/stats.md",
        f"results/{scale}/claims.md",
        f"results/{scale}/cost.csv",
        f"results/{scale}/cost.md",
    ]


def render_outputs(scale):
    if not config["render"]:
        return []
    return [f"figures/{scale}/tasks/{t}_strip.png" for t in sorted(SPEC.tasks)]


def paper_output(scale):
    return f"results/{scale}/paper/a2_sheet.pdf" if HAVE_LATEXMK else f"results/{scale}/paper/HOW_TO_BUILD.txt"


# What each target needs, through ``built``: in a report-only invocation a group is kept
# only when its files and the report files of the jobs upstream of it all exist.


def _figure_tables(scale):
    """The tidy tables that statistics and claims read (success-curve figures only)."""
    return [f"results/{scale}/{f}.csv" for f in SPEC.curve_figures()]


def built_stats(scale):
    return built([f"results/{scale}/stats.csv", f"results/{scale}/stats.md", *_figure_tables(scale)])


def built_claims(scale):
    return built(
        [
            f"results/{scale}/claims.md",
            f"results/{scale}/claims.html",
            f"figures/{scale}/aggregate.png",
            *_figure_tables(scale),
        ]
    )


def built_analysis(scale):
    if not REPORT_ONLY:
        return analysis_outputs(scale)
    return (
        built(*_figure_tables(scale))
        + built_stats(scale)
        + built_claims(scale)
        + built([f"results/{scale}/cost.csv", f"results/{scale}/cost.md"])
    )


def built_paper(scale):
    if not HAVE_LATEXMK:
        return built(paper_output(scale))
    pngs = [f"figures/{scale}/{i}.png" for i in PANELS + FIGURES]
    return built([paper_output(scale), f"results/{scale}/claims.html", *_figure_tables(scale), *pngs])


# -- training and verify jobs (train.smk, verify.smk) -------------------------


def group_runtime(group):
    """Minutes for a group: the sum of its runs' solo estimates (batching only shortens it)."""
    return sum(train_runtime_of(r.task, r.agent, SCALE) for r in group.runs)


def group_seconds(group):
    """Estimated CPU seconds of a group: the cost table's solo runs summed, or, where the table
    has no usable row, its runtime budget (so an unknown batch is taken for a long one)."""
    rows = [estimates.cost_row(COST_TABLE, r.task, r.agent, SCALE) or {} for r in group.runs]
    secs = [row.get("seconds_per_run", math.nan) for row in rows]
    if any(not math.isfinite(x) for x in secs):
        return 60 * group_runtime(group)
    return int(sum(secs))


def train_out_dir(group):
    """params.out of a train job: ``a2 train --out`` of ``group``, as a function of the job
    (one made per group, so that each rule keeps its own group)."""
    return lambda wildcards, output: group.out_dir(SCALE)


VERIFIABLE = {str(r.relpath()): r for r in RUNS if Path(r.progress(SCALE)).exists()}
"""Every finished run of the grid, by its folder below results/<scale>/runs/."""
RUN_FILES = {
    "progress": f"{scale_runs_dir(SCALE)}/{{run}}/{PROGRESS}",
    "info": f"{scale_runs_dir(SCALE)}/{{run}}/{RUN_JSON}",
}
"""A run's two result files as a pattern of its folder (wildcard ``run``): the folder rule is a2.runs.layout's."""


def verify_runtime(run_rel):
    """Minutes for re-training verify_epochs of a run: that share of its solo estimate, + 10."""
    from a2.runs.budget import task_epochs

    r = VERIFIABLE[run_rel]
    share = config["verify_epochs"] / task_epochs(r.task, SCALE)
    return 10 + int(train_runtime_of(r.task, r.agent, SCALE) * share)


def verify_outputs(runs):
    return [f"results/{SCALE}/verify/{rel}.txt" for rel, r in VERIFIABLE.items() if r in runs]
