"""Per-panel, per-variant statistics of the learning curves (rule stats).

Per seed (raw, unsmoothed curves):
  final = mean test success over the last ``final_epochs`` epochs,
  auc   = normalised area under the success curve (trapezoid / (E - 1); in [0, 1]).
Across seeds, per panel and variant: mean, interquartile mean (25 % trimmed from each
end, as scipy's trim_mean(0.25)), percentile-bootstrap 95 % CI of the mean, the std
across seeds, and the mean per-epoch min-max width of the seed band.
"""


import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from resample import percentile_ci, seed_resamples  # noqa: E402
from scriptlog import open_log  # noqa: E402


def iqm(x) -> float:
    x = np.sort(np.asarray(x, dtype=float))
    cut = int(0.25 * len(x))
    return float(x[cut:len(x) - cut].mean()) if len(x) else float("nan")


def bootstrap_ci(x, n_boot: int, rng: np.random.Generator) -> tuple[float, float]:
    """95 % percentile-bootstrap CI of the mean of x over its seeds (``resample``)."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return float("nan"), float("nan")
    lo, hi = percentile_ci(x[seed_resamples(len(x), n_boot, rng)].mean(axis=1))
    return float(lo), float(hi)


def auc(success: np.ndarray) -> float:
    s = np.asarray(success, dtype=float)
    if len(s) == 1:
        return float(s[0])
    return float(((s[1:] + s[:-1]) / 2).sum() / (len(s) - 1))


def per_seed(tidy: pd.DataFrame, final_epochs: int) -> pd.DataFrame:
    rows = []
    keys = ["figure", "panel", "task", "agent", "variant", "name", "label", "eta", "tau", "seed"]
    for key, g in tidy.groupby(keys, dropna=False, sort=False):  # declaration order is kept
        s = g.sort_values("epoch")["success"].to_numpy(dtype=float)
        rows.append(dict(zip(keys, key), epochs=len(s), final=float(s[-final_epochs:].mean()),
                         auc=auc(s)))
    return pd.DataFrame(rows, columns=keys + ["epochs", "final", "auc"])


def summarise(tidy: pd.DataFrame, seeds_df: pd.DataFrame, n_boot: int, boot_seed: int) -> pd.DataFrame:
    rng = np.random.default_rng(boot_seed)
    rows = []
    keys = ["figure", "panel", "task", "agent", "variant", "name", "label", "eta", "tau"]
    for key, g in seeds_df.groupby(keys, dropna=False, sort=False):
        f, a = g["final"].to_numpy(), g["auc"].to_numpy()
        fl, fh = bootstrap_ci(f, n_boot, rng)
        al, ah = bootstrap_ci(a, n_boot, rng)
        curves = tidy[(tidy["panel"] == key[1]) & (tidy["variant"] == key[4])]
        width = curves.groupby("epoch")["success"].agg(lambda s: s.max() - s.min()).mean()
        rows.append(dict(zip(keys, key), n_seeds=len(g), epochs=int(g["epochs"].max()),
                         final_mean=f.mean(), final_iqm=iqm(f), final_ci_low=fl, final_ci_high=fh,
                         final_std=f.std(ddof=1) if len(f) > 1 else 0.0,
                         auc_mean=a.mean(), auc_iqm=iqm(a), auc_ci_low=al, auc_ci_high=ah,
                         auc_std=a.std(ddof=1) if len(a) > 1 else 0.0, band_width=float(width)))
    return pd.DataFrame(rows)


def markdown_table(df: pd.DataFrame, cols: list[str], headers: list[str], fmt: str = "{:.3f}") -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            cells.append(fmt.format(v) if isinstance(v, (float, np.floating)) and not pd.isna(v) else
                         ("-" if v is None or (isinstance(v, float) and pd.isna(v)) else str(v)))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def stats_markdown(stats: pd.DataFrame, scale: str, final_epochs: int) -> str:
    out = [f"# Learning-curve statistics ({scale} scale)", "",
           f"Final = mean test success of a seed over its last {final_epochs} epochs; AUC = normalised "
           "area under its success curve (1 = solved from the first epoch). Mean, IQM (25 % trimmed "
           "mean) and percentile-bootstrap 95 % CI are across seeds; std = spread across seeds; "
           "band = mean per-epoch min-max width across seeds.", ""]
    view = stats.assign(
        final_ci=[f"[{lo:.2f}, {hi:.2f}]" for lo, hi in zip(stats.final_ci_low, stats.final_ci_high)],
        auc_ci=[f"[{lo:.2f}, {hi:.2f}]" for lo, hi in zip(stats.auc_ci_low, stats.auc_ci_high)])
    for panel, g in view.groupby("panel", sort=False):
        first = g.iloc[0]
        out += [f"## {panel}: {first['task']} / {first['agent']}", "",
                markdown_table(g, ["label", "n_seeds", "final_mean", "final_iqm", "final_ci", "final_std",
                                   "auc_mean", "auc_ci", "auc_std", "band_width"],
                               ["variant", "seeds", "final", "final IQM", "final 95% CI", "final std",
                                "AUC", "AUC 95% CI", "AUC std", "band"]), ""]
    return "\n".join(out)


def _main(smk) -> None:
    log = open_log(smk)
    tidy = pd.concat([pd.read_csv(p) for p in smk.input], ignore_index=True)
    seeds_df = per_seed(tidy, int(smk.params.final_epochs))
    stats = summarise(tidy, seeds_df, int(smk.params.n_boot), int(smk.params.boot_seed))
    seeds_df.to_csv(smk.output.per_seed, index=False)
    stats.to_csv(smk.output.csv, index=False, float_format="%.6g")
    Path(smk.output.md).write_text(stats_markdown(stats, smk.wildcards.scale, int(smk.params.final_epochs)))
    print(f"{len(stats)} panel-variant rows from {len(seeds_df)} runs", file=log)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
