"""Learning-curve plots: one panel (rule plot_panel) or a whole figure (rule plot_figure).

x = epoch, y = test success rate on the final goal without demonstrations; the line is
the mean over seeds, the band min-max across seeds (or a 95% bootstrap CI of the mean),
both smoothed with a trailing running mean; the dashed grey line is the scripted
solver's success share. Colours and legend labels come from config/figures.yaml, so a
variant looks the same everywhere. Reads only the tidy CSV and the ceiling files.
"""


import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import seaborn as sns  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import figspec  # noqa: E402


def curve(sub: pd.DataFrame, band: str, window: int, n_boot: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Per-epoch mean / low / high across seeds, smoothed; columns epoch, mean, low, high, n."""
    wide = sub.pivot_table(index="epoch", columns="seed", values="success").sort_index()
    vals = wide.to_numpy(dtype=float)
    mean = np.nanmean(vals, axis=1)
    if band == "minmax":
        low, high = np.nanmin(vals, axis=1), np.nanmax(vals, axis=1)
    else:  # bootstrap95: percentile CI of the mean across seeds, per epoch
        rng = np.random.default_rng(seed)
        n = vals.shape[1]
        idx = rng.integers(0, n, size=(n_boot, n))
        boot = np.nanmean(vals[:, idx], axis=2)  # epochs x n_boot
        low, high = np.percentile(boot, [2.5, 97.5], axis=1)
    out = pd.DataFrame({"epoch": wide.index.to_numpy(), "mean": mean, "low": low, "high": high})
    roll = out[["mean", "low", "high"]].rolling(window, min_periods=1).mean()
    out[["mean", "low", "high"]] = roll
    out["n"] = int(vals.shape[1])
    return out


def read_ceiling(paths) -> dict[str, float]:
    out = {}
    for p in paths:
        d = json.loads(Path(p).read_text())
        out[d["task"]] = float(d["solver_success"])
    return out


def draw_panel(ax, panel: figspec.Panel, data: pd.DataFrame, legend_key: str, band: str,
               window: int, n_seeds: int, ceiling: dict[str, float]) -> None:
    sub_all = data[data["panel"] == panel.id]
    n_var = len(panel.variants)
    for i, v in enumerate(panel.variants):
        # earlier variants are drawn wider, so curves that coincide (e.g. all at 0) stay visible
        width = 1.0 + 1.8 * (n_var - 1 - i) / max(n_var - 1, 1)
        text = getattr(v, legend_key)
        sub = sub_all[sub_all["variant"] == v.id]
        if sub.empty:
            ax.plot([], [], color=v.color, label=f"{text} (no runs yet)")
            continue
        c = curve(sub, band, window)
        n = int(c["n"].iloc[0])
        if n < n_seeds:
            text = f"{text} ({n}/{n_seeds} seeds)"
        sns.lineplot(x=c["epoch"], y=c["mean"], ax=ax, color=v.color, label=text, linewidth=width,
                     legend=False)
        ax.fill_between(c["epoch"], c["low"], c["high"], color=v.color, alpha=0.18, linewidth=0)
    if panel.task in ceiling:
        ax.axhline(ceiling[panel.task], color="0.35", linestyle="--", linewidth=1.0,
                   label="scripted solver")
    ax.set_title(f"({panel.letter}) {panel.title}", fontsize=9)
    ax.set_xlabel("epoch")
    ax.set_ylabel("test success rate")
    ax.set_ylim(-0.03, 1.03)
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    if not sub_all.empty:
        ax.set_xlim(sub_all["epoch"].min(), max(sub_all["epoch"].max(), sub_all["epoch"].min() + 1))
    else:
        ax.text(0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center", va="center",
                color="0.4")


def band_note(band: str, window: int) -> str:
    what = "min-max across seeds" if band == "minmax" else "95% bootstrap CI of the mean"
    smooth = f"{window}-epoch running mean" if window > 1 else "no smoothing"
    return f"line: mean over seeds; band: {what}; {smooth}"


def plot_panel(spec, panel_id, data, band, window, n_seeds, ceiling, outputs):
    panel = spec.panel(panel_id)
    legend_key = spec.figures[panel.figure].get("legend", "label")
    fig, ax = plt.subplots(figsize=(4.2, 3.2), layout="constrained")
    draw_panel(ax, panel, data, legend_key, band, window, n_seeds, ceiling)
    ax.legend(fontsize=7, loc="best", frameon=True, title=band_note(band, window), title_fontsize=5.5)
    for out in outputs:
        fig.savefig(out, dpi=150)
    plt.close(fig)


def plot_figure(spec, fig_id, data, band, window, n_seeds, ceiling, outputs):
    panels = spec.panels_of(fig_id)
    decl = spec.figures[fig_id]
    cols = int(decl.get("columns", 3))
    rows = math.ceil(len(panels) / cols)
    legend_key = decl.get("legend", "label")
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols + 1.9, 2.6 * rows + 0.5),
                             squeeze=False, layout="constrained")
    last_set = None
    for i, panel in enumerate(panels):
        ax = axes[i // cols][i % cols]
        draw_panel(ax, panel, data, legend_key, band, window, n_seeds, ceiling)
        if i % cols:
            ax.set_ylabel("")
        row_end = (i % cols == cols - 1) or i == len(panels) - 1
        if row_end:
            handles, labels = ax.get_legend_handles_labels()
            row_set = tuple(labels)
            if row_set != last_set:  # a legend wherever the row's variants differ from the row above
                ax.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
                last_set = row_set
    for j in range(len(panels), rows * cols):
        axes[j // cols][j % cols].set_visible(False)
    fig.suptitle(f"{fig_id.replace('fig', 'Fig. ')}: {decl.get('title', '')}\n"
                 f"({band_note(band, window)})", fontsize=10)
    for out in outputs:
        fig.savefig(out, dpi=150)
    plt.close(fig)


def _main(smk) -> None:
    sns.set_theme(style="whitegrid", context="paper")
    spec = figspec.load(smk.input.spec)
    data = pd.read_csv(smk.input.csv)
    ceiling = read_ceiling(smk.input.ceiling) if "ceiling" in smk.input.keys() else {}
    args = (data, smk.params.band, int(smk.params.window), int(smk.params.n_seeds), ceiling,
            [smk.output.pdf, smk.output.png])
    if smk.rule == "plot_panel":
        plot_panel(spec, smk.wildcards.panel, *args)
        what = smk.wildcards.panel
    else:
        plot_figure(spec, smk.wildcards.fig, *args)
        what = smk.wildcards.fig
    with open(smk.log[0], "w") as log:
        print(f"plotted {what}: {len(data)} rows -> {smk.output.pdf}, {smk.output.png}", file=log)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
