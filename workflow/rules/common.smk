# Shared set-up: config validation, the figure declaration, the run grid and
# the helpers every rule file uses. Included first by the top-level Snakefile.

import shutil
import sys
from pathlib import Path

import jsonschema
import yaml
from snakemake.utils import validate

sys.path.insert(0, str(Path(workflow.basedir) / "workflow" / "scripts"))
import figspec  # noqa: E402  (workflow/scripts/figspec.py)

SCHEMA = Path(workflow.basedir) / "workflow" / "schemas" / "config.schema.yaml"


def _check_config(cfg):
    """Stop before any job with one line per wrong key, naming the allowed values."""
    schema = yaml.safe_load(SCHEMA.read_text())
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(cfg), key=lambda e: list(e.absolute_path))
    if not errors:
        return
    lines = []
    for e in errors:
        key = ".".join(str(p) for p in e.absolute_path) or "(top level)"
        if e.validator == "enum":
            msg = f"{e.instance!r} is not allowed; allowed values: {', '.join(map(str, e.validator_value))}"
        else:
            msg = e.message
        lines.append(f"  config key '{key}': {msg}")
    raise ValueError("Invalid configuration (config/config.yaml or --config):\n" + "\n".join(lines))


# `--config seeds=[11,22]` arrives as a list of strings and `seeds=11` as one int: normalise.
if isinstance(config.get("seeds"), (int, str)):
    config["seeds"] = [config["seeds"]]
if isinstance(config.get("seeds"), list):
    config["seeds"] = [int(s) if isinstance(s, str) and s.strip().isdigit() else s for s in config["seeds"]]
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
SPEC = figspec.load(Path(workflow.basedir) / "config" / "figures.yaml")
FIGURES = SPEC.figure_ids()
PANELS = [p.id for p in SPEC.panels]
RUNS = SPEC.runs(SEEDS)
COST_TABLE_PATH = Path(workflow.basedir) / "config" / "cost_table.csv"
COST_TABLE = figspec.read_cost_table(COST_TABLE_PATH)
HAVE_LATEXMK = shutil.which("latexmk") is not None

wildcard_constraints:
    scale="|".join(figspec.SCALES),
    task="[a-z0-9]+",
    agent="dqn|ddpg|sac",
    eta=r"[0-9.]+",
    tau=r"none|[0-9.]+",
    seed=r"\d+",
    panel="|".join(PANELS),
    fig="|".join(FIGURES),


def _announce():
    core_hours, lacking = figspec.estimate_core_hours(RUNS, SCALE, COST_TABLE, config["train_threads"])
    msg = [f"[a2] scale={SCALE}: {len(RUNS)} training runs planned "
           f"({len(SPEC.panels)} panels, {len(SEEDS)} seeds, shared runs counted once)."]
    if core_hours is not None:
        msg.append(f"[a2] estimated compute from config/cost_table.csv: {core_hours:,.1f} core-hours.")
    elif not COST_TABLE:
        msg.append("[a2] core-hour estimate unavailable: config/cost_table.csv is missing.")
    else:
        msg.append("[a2] core-hour estimate unavailable: config/cost_table.csv has no "
                   f"{SCALE} row for " + ", ".join(f"{t}-{a}" for t, a in lacking) + ".")
    if SCALE == "paper":
        msg.append("[a2] paper scale is cluster-sized; for a first look run:  "
                   "snakemake -j2 --config scale=quick")
    print("\n".join(msg), file=sys.stderr)


if workflow.is_main_process:
    _announce()


# -- resources and paths --------------------------------------------------------


def train_runtime_of(task, agent, scale):
    """Minutes for one solo run: cost-table seconds_per_run x runtime_safety + 5 (or the default)."""
    return figspec.runtime_minutes(task, agent, scale, COST_TABLE, config["runtime_safety"],
                                   config["default_runtime_min"])


def panel_runs(panel_id):
    return SPEC.panel_runs(SPEC.panel(panel_id), SEEDS)


def run_inputs(scale, runs):
    """progress.csv files a figure needs; with allow_partial only those already there."""
    files = [r.progress(scale) for r in runs]
    if config["allow_partial"]:
        files = [f for f in files if Path(f).exists()]
    return files


def ceiling_files(scale, tasks):
    if not config["ceiling"]:
        return []
    return [f"results/{scale}/ceiling/{t}.json" for t in sorted(set(tasks))]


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
