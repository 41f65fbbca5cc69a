"""Collect the progress.csv files of training runs into tidy per-panel / per-figure CSVs.

One row per (panel, variant, seed, epoch). Columns:
figure, panel, task, agent, variant, name, label, eta, tau, seed, epoch, env_steps, success
(success = test_success: the final goal reached without demonstrations).

Run as a Snakemake script (rules aggregate_panel / aggregate_figure) or import
``aggregate_panel`` from tests.
"""


import sys
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
import figspec  # noqa: E402
from scriptlog import open_log  # noqa: E402

COLUMNS = ["figure", "panel", "task", "agent", "variant", "name", "label", "eta", "tau",
           "seed", "epoch", "env_steps", "success"]


class MissingRunsError(RuntimeError):
    """Raised when declared runs are absent or unreadable and partial results are not allowed."""

    def __init__(self, panel: str, missing: list[str]):
        self.missing = missing
        listing = "\n".join(f"  - {m}" for m in missing)
        super().__init__(
            f"panel {panel}: {len(missing)} of its training runs are missing or unreadable:\n{listing}\n"
            "Train them first (snakemake trains missing runs itself), or aggregate what exists with "
            "--config allow_partial=true (curves are then marked with their number of seeds).")


def read_progress(path: Path) -> pd.DataFrame:
    """epoch, env_steps, success of one run; raises ValueError when the file is unusable."""
    df = pd.read_csv(path)
    for col in ("epoch", "test_success"):
        if col not in df.columns:
            raise ValueError(f"{path}: no column {col!r} (has {', '.join(df.columns)})")
    if df.empty:
        raise ValueError(f"{path}: no epochs")
    out = pd.DataFrame({
        "epoch": df["epoch"].astype(int),
        "env_steps": df["env_steps"] if "env_steps" in df.columns else pd.NA,
        "success": df["test_success"].astype(float),
    })
    expected = list(range(1, len(out) + 1))
    if out["epoch"].tolist() != expected:
        raise ValueError(f"{path}: epochs are not 1..{len(out)} in order")
    return out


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
                df = read_progress(path)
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
