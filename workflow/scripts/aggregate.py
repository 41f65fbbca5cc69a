"""Collect the progress.csv files of training runs into tidy per-panel / per-figure CSVs.

One row per (panel, variant, seed, epoch[, subgoal]). Columns:
figure, panel, task, agent, variant, name, label, eta, tau, seed, epoch, env_steps, subgoal, success.
In panels of every study but ``subgoals``, success = test_success (the final goal reached
without demonstrations) and subgoal is empty. In ``subgoals`` panels there is one row per
subgoal i with success = demo_success_i (the demonstration-guided test of subgoal i). A run
whose run.json names ``success_rule: release`` is drawn from its release_* columns instead
(the 2021 release's test-success rule, docs/method.md section 9).

Run as a Snakemake script (rules aggregate_panel / aggregate_figure) or import
``aggregate_panel`` from tests.
"""


import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import figspec  # noqa: E402
from scriptlog import open_log  # noqa: E402

from a2.runs.folder import read_info  # noqa: E402

COLUMNS = ["figure", "panel", "task", "agent", "variant", "name", "label", "eta", "tau",
           "seed", "epoch", "env_steps", "subgoal", "success"]


class MissingRunsError(RuntimeError):
    """Raised when declared runs are absent or unreadable and partial results are not allowed."""

    def __init__(self, panel: str, missing: list[str]):
        self.missing = missing
        listing = "\n".join(f"  - {m}" for m in missing)
        super().__init__(
            f"panel {panel}: {len(missing)} of its training runs are missing or unreadable:\n{listing}\n"
            "Train them first (snakemake trains missing runs itself), or aggregate what exists with "
            "--config allow_partial=true (curves are then marked with their number of seeds).")


SUCCESS_COLUMNS = {"last_step": ("test_success", "demo_success_"),
                   "release": ("release_test_success", "release_demo_success_")}
"""Per test-success rule (docs/method.md section 9): the final-goal column and the prefix of
the guided columns that a figure draws for a run whose run.json names that ``success_rule``."""


def run_success_rule(path: Path) -> str:
    """The success rule a run's figures follow: its run.json's ``success_rule`` (runs from
    before both rules were recorded were scored by ours, ``last_step``)."""
    info, _ = read_info(Path(path).parent)
    rule = (info or {}).get("success_rule", "last_step")
    if rule not in SUCCESS_COLUMNS:
        raise ValueError(f"{path}: run.json names an unknown success_rule {rule!r}")
    return rule


def read_progress(path: Path, subgoals: bool = False, rule: str = "last_step") -> pd.DataFrame:
    """epoch, env_steps, subgoal, success of one run (``subgoals``: one row per subgoal and
    epoch from the guided columns), scored by ``rule``; raises ValueError when the file is unusable."""
    final, guided = SUCCESS_COLUMNS[rule]
    df = pd.read_csv(path)
    for col in ("epoch", final):
        if col not in df.columns:
            raise ValueError(f"{path}: no column {col!r} (has {', '.join(df.columns)})")
    if df.empty:
        raise ValueError(f"{path}: no epochs")
    if df["epoch"].astype(int).tolist() != list(range(1, len(df) + 1)):
        raise ValueError(f"{path}: epochs are not 1..{len(df)} in order")
    base = {"epoch": df["epoch"].astype(int),
            "env_steps": df["env_steps"] if "env_steps" in df.columns else pd.NA}
    if not subgoals:
        return pd.DataFrame({**base, "subgoal": pd.NA, "success": df[final].astype(float)})
    cols = sorted((c for c in df.columns if c.startswith(guided)), key=lambda c: int(c.rsplit("_", 1)[1]))
    if not cols:
        raise ValueError(f"{path}: no {guided}<i> columns for a subgoals panel")
    return pd.concat([pd.DataFrame({**base, "subgoal": int(c.rsplit("_", 1)[1]), "success": df[c].astype(float)})
                      for c in cols], ignore_index=True)


def aggregate_panel(spec: figspec.FigureSpec, panel_id: str, scale: str, seeds, allow_partial: bool,
                    root: str | Path = ".") -> tuple[pd.DataFrame, list[str]]:
    """Tidy frame of one panel and the list of missing runs (empty unless allow_partial)."""
    panel = spec.panel(panel_id)
    root = Path(root)
    frames, missing = [], []
    for variant in panel.variants:
        for seed in seeds:
            run = figspec.Run(panel.task, panel.agent, figspec.num(variant.eta),
                              figspec.num(variant.tau), int(seed))
            path = root / run.progress(scale)
            if not path.exists():
                missing.append(f"{run.progress(scale)} (not there)")
                continue
            try:
                df = read_progress(path, subgoals=panel.study == "subgoals", rule=run_success_rule(path))
            except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
                missing.append(f"{run.progress(scale)} (unreadable: {err})")
                continue
            df.insert(0, "seed", int(seed))
            for col, val in reversed([("figure", panel.figure), ("panel", panel.id),
                                      ("task", panel.task), ("agent", panel.agent),
                                      ("variant", variant.id), ("name", variant.name),
                                      ("label", variant.label), ("eta", variant.eta),
                                      ("tau", variant.tau)]):
                df.insert(0, col, val)
            frames.append(df)
    if missing and not allow_partial:
        raise MissingRunsError(panel.id, missing)
    tidy = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=COLUMNS)
    lengths = tidy.groupby(["variant", "seed"])["epoch"].max() if len(tidy) else pd.Series(dtype=int)
    if len(lengths) and lengths.nunique() > 1 and not allow_partial:
        short = [f"{v} seed {s}: {n} epochs" for (v, s), n in lengths.items() if n < lengths.max()]
        raise MissingRunsError(panel.id, [f"runs shorter than {lengths.max()} epochs: " + "; ".join(short)])
    return tidy[COLUMNS], missing


def concat_panels(paths) -> pd.DataFrame:
    frames = [pd.read_csv(p) for p in paths]
    frames = [f for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True)[COLUMNS] if frames else pd.DataFrame(columns=COLUMNS)


def _main(smk) -> None:
    log = open_log(smk)
    if smk.rule == "aggregate_panel":
        spec = figspec.load(smk.input.spec)
        tidy, missing = aggregate_panel(spec, smk.wildcards.panel, smk.wildcards.scale,
                                        smk.params.seeds, smk.params.allow_partial)
        if missing:
            print(f"allow_partial: {len(missing)} runs missing:", *missing, sep="\n  ", file=log)
    else:
        tidy = concat_panels(smk.input)
    tidy.to_csv(smk.output[0], index=False)
    n_runs = tidy.groupby(["panel", "variant", "seed"]).ngroups if len(tidy) else 0
    print(f"wrote {smk.output[0]}: {len(tidy)} rows from {n_runs} runs", file=log)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
