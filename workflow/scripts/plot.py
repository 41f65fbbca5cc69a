"""Learning-curve plots: one panel (rule plot_panel) or a whole figure (rule plot_figure).

x = epoch, y = test success rate on the final goal without demonstrations; the line is
the mean over seeds, the band min-max across seeds (or a 95% bootstrap CI of the mean),
both smoothed with a trailing running mean; the dashed grey line is the scripted
solver's success share. A ``subgoals`` panel draws instead, per variant (colour) and
subgoal (line style), the mean demonstration-guided success of that subgoal. Colours and legend labels come from config/figures.yaml, so a
variant looks the same everywhere. Reads only the tidy CSV and the ceiling files.
"""


import json
import math
import sys
from dataclasses import dataclass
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
from resample import percentile_ci, seed_resamples  # noqa: E402
from scriptlog import open_log  # noqa: E402


def curve(sub: pd.DataFrame, band: str, window: int, n_boot: int, seed: int) -> pd.DataFrame:
    """Per-epoch mean / low / high across seeds, smoothed; columns epoch, mean, low, high, n."""
    wide = sub.pivot_table(index="epoch", columns="seed", values="success").sort_index()
    vals = wide.to_numpy(dtype=float)
    mean = np.nanmean(vals, axis=1)
    if band == "minmax":
        low, high = np.nanmin(vals, axis=1), np.nanmax(vals, axis=1)
    else:  # bootstrap95: percentile CI of the mean across seeds, per epoch
        idx = seed_resamples(vals.shape[1], n_boot, np.random.default_rng(seed))
        low, high = percentile_ci(np.nanmean(vals[:, idx], axis=2), axis=1)  # epochs x n_boot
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


@dataclass(frozen=True)
class Style:
    """How curves are summarised and labelled (from config/config.yaml and the rule)."""

    band: str
    window: int
    n_seeds: int
    n_boot: int
    boot_seed: int
    scale: str


def line_width(i: int, n_variants: int) -> float:
    """Line width of the i-th of a panel's variants: earlier ones are drawn wider and first, so
    curves that coincide (e.g. several variants at 0) stay visible under the later, narrower ones."""
    return 1.0 + 1.8 * (n_variants - 1 - i) / max(n_variants - 1, 1)


SUBGOAL_STYLES = (("-", "o"), ((0, (5, 2)), "s"), (":", "^"), ("-.", "D"))
"""Line style and marker of subgoal i (colour = variant)."""


def draw_subgoals(ax, spec: figspec.FigureSpec, panel: figspec.Panel, data: pd.DataFrame,
                  legend_key: str, st: Style) -> None:
    """Mean demonstration-guided success of each subgoal, per variant (no band: many lines).

    Colour is the variant and line style the subgoal, so the legend lists each once
    (variants first, then the subgoals in a neutral grey) instead of every pair.
    """
    sub_all = data[data["panel"] == panel.id]
    n_sub = int(sub_all["subgoal"].max()) + 1 if len(sub_all) else 0
    names = spec.subgoal_names(panel.task, n_sub)
    for k, v in enumerate(panel.variants):
        sub = sub_all[sub_all["variant"] == v.id]
        text = getattr(v, legend_key)
        if sub.empty:
            ax.plot([], [], color=v.color, label=f"{text} (no runs yet)")
            continue
        n = sub["seed"].nunique()
        width = line_width(k, len(panel.variants))
        ax.plot([], [], color=v.color, linewidth=width,
                label=f"{text} ({n}/{st.n_seeds} seeds)" if n < st.n_seeds else text)
        for i in range(n_sub):
            c = curve(sub[sub["subgoal"] == i], "minmax", st.window, st.n_boot, st.boot_seed)
            style, marker = SUBGOAL_STYLES[i % len(SUBGOAL_STYLES)]
            ax.plot(c["epoch"], c["mean"], color=v.color, linestyle=style, linewidth=width, marker=marker,
                    markersize=2.0 + 1.5 * width)
    for i in range(n_sub):
        style, marker = SUBGOAL_STYLES[i % len(SUBGOAL_STYLES)]
        ax.plot([], [], color="0.45", linestyle=style, linewidth=1.2, marker=marker, markersize=3.5,
                label=f"{i + 1}. {names[i]}")
    ax.set_ylabel("demo-guided success")


def draw_panel(ax, panel: figspec.Panel, data: pd.DataFrame, legend_key: str, st: Style,
               ceiling: dict[str, float], spec: figspec.FigureSpec) -> None:
    if panel.study == "subgoals":
        draw_subgoals(ax, spec, panel, data, legend_key, st)
        frame_axes(ax, panel, data[data["panel"] == panel.id])
        return
    sub_all = data[data["panel"] == panel.id]
    drawn = []
    for i, v in enumerate(panel.variants):
        width = line_width(i, len(panel.variants))
        text = getattr(v, legend_key)
        sub = sub_all[sub_all["variant"] == v.id]
        if sub.empty:
            ax.plot([], [], color=v.color, label=f"{text} (no runs yet)")
            continue
        c = curve(sub, st.band, st.window, st.n_boot, st.boot_seed)
        n = int(c["n"].iloc[0])
        if n < st.n_seeds:
            text = f"{text} ({n}/{st.n_seeds} seeds)"
        sns.lineplot(x=c["epoch"], y=c["mean"], ax=ax, color=v.color, label=text, linewidth=width,
                     legend=False)
        ax.fill_between(c["epoch"], c["low"], c["high"], color=v.color, alpha=0.25, linewidth=0)
        drawn.append(c)
    if panel.task in ceiling:
        level = ceiling[panel.task]
        ax.axhline(level, color="0.35", linestyle="--", linewidth=1.0, label="scripted solver")
        x, ha, va = ceiling_label_spot(drawn, level)
        ax.annotate(f"solver {level:.2f}", (x, level), xycoords=("axes fraction", "data"),
                    xytext=(2 if ha == "left" else -2, 2 if va == "bottom" else -2),
                    textcoords="offset points", ha=ha, va=va, fontsize=6, color="0.35")
    ax.set_ylabel("test success rate")
    frame_axes(ax, panel, sub_all)


LABEL_HEIGHT, LABEL_WIDTH = 0.08, 0.2
"""Room the solver label takes: success-rate units above or below its line, share of the x range."""


def ceiling_label_spot(curves: list[pd.DataFrame], level: float) -> tuple[float, str, str]:
    """Where the solver label goes (x in axes fraction, ha, va): the first of right-above,
    right-below, left-above, left-below whose box no curve's band enters, so the label never
    sits on a curve that plateaus at the solver's level (right-above if every spot is taken)."""
    spots = [(1.0, "right", "bottom"), (1.0, "right", "top"), (0.0, "left", "bottom"), (0.0, "left", "top")]
    if not curves:
        return spots[0]
    first = min(float(c["epoch"].min()) for c in curves)
    last = max(float(c["epoch"].max()) for c in curves)
    span = max(last - first, 1.0)
    for x, ha, va in spots:
        lo_x, hi_x = (last - LABEL_WIDTH * span, last) if x == 1.0 else (first, first + LABEL_WIDTH * span)
        lo_y, hi_y = (level, level + LABEL_HEIGHT) if va == "bottom" else (level - LABEL_HEIGHT, level)
        if not any(((c["epoch"] >= lo_x) & (c["epoch"] <= hi_x) & (c["high"] >= lo_y) & (c["low"] <= hi_y)).any()
                   for c in curves):
            return x, ha, va
    return spots[0]


def frame_axes(ax, panel: figspec.Panel, sub_all: pd.DataFrame) -> None:
    """Title, x label, limits and integer epoch ticks shared by every kind of panel."""
    ax.set_title(f"({panel.letter}) {panel.title}", fontsize=9)
    ax.set_xlabel("epoch")
    ax.set_ylim(-0.03, 1.05)
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True, min_n_ticks=3))
    if not sub_all.empty:
        first, last = int(sub_all["epoch"].min()), int(sub_all["epoch"].max())
        ax.set_xlim(first, max(last, first + 1))
        if last - first < 10:  # few epochs: one tick per epoch (the locator would add fractions)
            ax.set_xticks(range(first, max(last, first + 1) + 1))
    else:
        ax.text(0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center", va="center",
                color="0.4")


def save(fig, out: str) -> None:
    """Write a figure so that the same data give the same bytes: a PDF's creation date is left
    out, or every redraw would change the committed figures."""
    meta = {"CreationDate": None} if str(out).endswith(".pdf") else {}
    fig.savefig(out, dpi=150, metadata=meta)


def band_note(st: Style, subgoals: bool = False) -> str:
    """How the lines were made; subgoal panels draw no band (too many lines), so they say none."""
    smooth = f"{st.window}-epoch running mean" if st.window > 1 else "no smoothing"
    if subgoals:
        return f"line: mean over seeds, no band; {smooth}"
    what = "min-max across seeds" if st.band == "minmax" else "95% bootstrap CI of the mean"
    return f"line: mean over seeds; band: {what}; {smooth}"


def provenance(data: pd.DataFrame, st: Style) -> str:
    """What the curves are made of: scale, seeds and epochs actually present."""
    seeds = sorted({int(s) for s in data["seed"]}) if len(data) else []
    epochs = int(data["epoch"].max()) if len(data) else 0
    short = f" ({len(seeds)} of {st.n_seeds} configured)" if len(seeds) < st.n_seeds else ""
    from a2.config import SCALES

    # a scale that trains some tasks at the paper's epoch size (quick: GridDoorKey15) says which
    sized = sorted(set(data["task"]) & set(SCALES[st.scale].paper_epoch_tasks)) if st.scale in SCALES else []
    sized_note = f" ({', '.join(sized)}: the paper's epochs)" if sized else ""
    return (f"scale {st.scale}{sized_note}, seeds {', '.join(map(str, seeds)) or 'none'}{short}, "
            f"up to {epochs} epochs")


def plot_panel(spec, panel_id, data, st: Style, ceiling, outputs):
    panel = spec.panel(panel_id)
    legend_key = spec.figures[panel.figure].get("legend", "label")
    fig, ax = plt.subplots(figsize=(5.6, 3.2), layout="constrained")
    draw_panel(ax, panel, data, legend_key, st, ceiling, spec)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False)
    sub = data[data["panel"] == panel_id]
    note = f"{provenance(sub, st)}; {band_note(st, panel.study == 'subgoals')}"
    fig.text(0.01, 0.005, note, fontsize=5.5, color="0.3",
             ha="left", va="bottom")
    fig.get_layout_engine().set(h_pad=0.12)
    for out in outputs:
        save(fig, out)
    plt.close(fig)


def plot_figure(spec, fig_id, data, st: Style, ceiling, outputs):
    panels = spec.panels_of(fig_id)
    decl = spec.figures[fig_id]
    cols = int(decl.get("columns", 3))
    rows = math.ceil(len(panels) / cols)
    legend_key = decl.get("legend", "label")
    fig, axes = plt.subplots(rows, cols, figsize=(3.3 * cols + 1.9, 2.6 * rows + 0.6),
                             squeeze=False, layout="constrained")
    last_set = None
    for i, panel in enumerate(panels):
        ax = axes[i // cols][i % cols]
        draw_panel(ax, panel, data, legend_key, st, ceiling, spec)
        if i % cols:
            ax.set_ylabel("")
        if panel.study == "subgoals":  # every panel has its own subgoals: a legend each
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
            continue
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
                 f"({provenance(data, st)}; {band_note(st, fig_id not in spec.curve_figures())})", fontsize=9)
    for out in outputs:
        save(fig, out)
    plt.close(fig)


def _main(smk) -> None:
    log = open_log(smk)
    sns.set_theme(style="whitegrid", context="paper")
    spec = figspec.load(smk.input.spec)
    data = pd.read_csv(smk.input.csv)
    ceiling = read_ceiling(smk.input.ceiling) if "ceiling" in smk.input.keys() else {}
    st = Style(smk.params.band, int(smk.params.window), int(smk.params.n_seeds), int(smk.params.n_boot),
               int(smk.params.boot_seed), smk.wildcards.scale)
    outputs = [smk.output.pdf, smk.output.png]
    if smk.rule == "plot_panel":
        plot_panel(spec, smk.wildcards.panel, data, st, ceiling, outputs)
        what = smk.wildcards.panel
    else:
        plot_figure(spec, smk.wildcards.fig, data, st, ceiling, outputs)
        what = smk.wildcards.fig
    print(f"plotted {what}: {len(data)} rows -> {smk.output.pdf}, {smk.output.png}", file=log)


if "snakemake" in globals():
    _main(snakemake)  # noqa: F821
