"""Learning-curve plots: one panel (rule plot_panel) or a whole figure (rule plot_figure).

Each variant is a mean line with its band (``curves``): the raw per-epoch mean faintly
beneath a centred running mean, a line style of its own, so that variants that coincide
(several at 0) stay apart; a figure's optional ``bands`` list (figures.yaml) limits the bands
to the variants it compares. A curve of at most ``curves.SHORT_CURVE`` epochs has markers and,
instead of a band, every seed drawn thin under its mean.
A ``subgoals`` panel draws instead,
per variant (colour) and subgoal (line style), the mean demonstration-guided success of that
subgoal; one that names a ``subgoal`` draws that subgoal alone, each seed a thin line under the
variant's mean, so that it shows where each seed of each variant stalls. Colours and legend labels come from config/figures.yaml, so a variant looks the same
everywhere. Reads only the tidy table and the ceiling files, so restyling never retrains;
``save`` writes the same bytes for the same data, so a redraw leaves committed figures as
they are.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any, Iterable, Sequence

import matplotlib

matplotlib.use("Agg")  # files only: no display on a cluster node or in CI
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import pandas as pd  # noqa: E402
import seaborn as sns  # noqa: E402

from a2.experiments.curves import (RULE_WORDS, SHORT_CURVE, SOLVER_NOTE, Style,  # noqa: E402
                                   band_note, ceiling_label_spot, curve, draws_seeds, fitted,
                                   line_width, provenance, read_ceiling, success_label)
from a2.experiments.spec import FigureSpec, Panel, load  # noqa: E402
from a2.experiments.tidy import task_success_rule  # noqa: E402

SUBGOAL_STYLES = (("-", "o"), ((0, (5, 2)), "s"), (":", "^"), ("-.", "D"))
"""Line style and marker of subgoal i (colour = variant)."""
VARIANT_STYLES = ("-", (0, (6, 2)), (0, (1.5, 1.5)), (0, (5, 1.5, 1.5, 1.5)), (0, (3, 1)), (0, (1, 3)))
"""Line style of a panel's i-th variant: with the widths of ``line_width``, curves that coincide
stay distinguishable in colour and in pattern."""
VARIANT_MARKERS = ("o", "s", "^", "D", "v", "P")


def drawn_variants(ax: Any, panel: Panel, rows: pd.DataFrame, legend_key: str
                   ) -> Iterable[tuple[int, Any, pd.DataFrame, str]]:
    """(index, variant, its rows, legend text) of each variant of ``panel`` that has rows; one
    without gets a legend entry saying so and is skipped, so a missing variant is never silent."""
    for k, v in enumerate(panel.variants):
        sub, text = rows[rows["variant"] == v.id], getattr(v, legend_key)
        if sub.empty:
            ax.plot([], [], color=v.color, label=f"{text} (no runs yet)")
            continue
        yield k, v, sub, text


def draw_subgoals(ax: Any, spec: FigureSpec, panel: Panel, data: pd.DataFrame, legend_key: str,
                  st: Style) -> None:
    """Mean demonstration-guided success of each subgoal, per variant (no band: many lines).

    Colour is the variant and line style the subgoal, so the legend lists each once
    (variants first, then the subgoals in a neutral grey) instead of every pair.
    """
    sub_all = data[data["panel"] == panel.id]
    n_sub = int(sub_all["subgoal"].max()) + 1 if len(sub_all) else 0
    names = spec.subgoal_names(panel.task, n_sub)
    for k, v, sub, text in drawn_variants(ax, panel, sub_all, legend_key):
        width = line_width(k, len(panel.variants))
        ax.plot([], [], color=v.color, linewidth=width, label=legend_text(text, sub, st))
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


def legend_text(text: str, sub: pd.DataFrame, st: Style) -> str:
    """A variant's legend entry, with how many of the configured seeds it has if not all."""
    n = int(sub["seed"].nunique())
    return f"{text} ({n}/{st.n_seeds} seeds)" if n < st.n_seeds else text


def note_flat_seeds(ax: Any, flat: list[str]) -> None:
    """Where seeds are drawn, say in the panel how many of each variant never leave 0: their
    thin lines lie under a curve at 0 or on the frame. In the panel, not the legend, since a
    figure shows one legend per row and the counts differ from panel to panel."""
    if flat:
        ax.text(0.98, 0.06, "seeds at 0 throughout: " + ", ".join(flat), transform=ax.transAxes, ha="right",
                va="bottom", fontsize=5.5, color="0.25",
                bbox=dict(facecolor="white", edgecolor="none", alpha=0.75, pad=1.0))


def flat_count(name: str, sub: pd.DataFrame) -> list[str]:
    """'AD 2/5' when some (not one alone) of the variant's seeds stay at 0 in every epoch."""
    best = sub.groupby("seed")["success"].max()
    return [f"{name} {int((best == 0).sum())}/{len(best)}"] if len(best) > 1 and (best == 0).any() else []


def draw_seeds(ax: Any, sub: pd.DataFrame, color: str, k: int) -> None:
    """Every seed of one variant's rows as a thin, unsmoothed line in the variant's colour and
    line style, so a seed that never learns shows as a flat line at 0 beside those that do."""
    for _, seed in sub.groupby("seed"):
        seed = seed.sort_values("epoch")
        ax.plot(seed["epoch"], seed["success"], color=color, linewidth=0.6, alpha=0.35,
                linestyle=VARIANT_STYLES[k % len(VARIANT_STYLES)])


def draw_one_subgoal(ax: Any, panel: Panel, data: pd.DataFrame, legend_key: str, st: Style) -> None:
    """One subgoal's demonstration-guided success: per variant, every seed thin, the mean over
    them thick (markers where a curve is short), the legend counting the seeds."""
    sub_all = data[(data["panel"] == panel.id) & (data["subgoal"] == panel.subgoal)]
    flat = []
    for k, v, sub, text in drawn_variants(ax, panel, sub_all, legend_key):
        draw_seeds(ax, sub, v.color, k)
        flat += flat_count(text, sub)
        c = curve(sub, "minmax", st.window, st.n_boot, st.boot_seed)
        width = line_width(k, len(panel.variants))
        marker = VARIANT_MARKERS[k % len(VARIANT_MARKERS)] if len(c) <= SHORT_CURVE else None
        ax.plot(c["epoch"], c["mean"], color=v.color, linewidth=width, marker=marker, markersize=3 + width,
                linestyle=VARIANT_STYLES[k % len(VARIANT_STYLES)], label=legend_text(text, sub, st))
    note_flat_seeds(ax, flat)
    ax.set_ylabel(success_label(task_success_rule(panel.task), "guided"))


def _draw_ceiling(ax: Any, level: float, drawn: list[pd.DataFrame]) -> None:
    """The scripted solver's dashed line, labelled where no curve runs (``ceiling_label_spot``)."""
    ax.axhline(level, color="0.35", linestyle="--", linewidth=1.0, label="scripted solver's success")
    x, ha, va = ceiling_label_spot(drawn, level)
    ax.annotate(f"scripted solver {level:.2f}", (x, level), xycoords=("axes fraction", "data"),
                xytext=(2 if ha == "left" else -2, 2 if va == "bottom" else -2),
                textcoords="offset points", ha=ha, va=va, fontsize=6, color="0.35")


def draw_panel(ax: Any, panel: Panel, data: pd.DataFrame, legend_key: str, st: Style,
               ceiling: dict[str, float], spec: FigureSpec) -> None:
    """One panel on ``ax``: every variant's mean and band (or, on a short curve, its seeds),
    the solver's line, the frame."""
    if panel.study == "subgoals":
        if panel.subgoal is None:
            draw_subgoals(ax, spec, panel, data, legend_key, st)
        else:
            draw_one_subgoal(ax, panel, data, legend_key, st)
        frame_axes(ax, panel, data[data["panel"] == panel.id])
        return
    sub_all = data[data["panel"] == panel.id]
    banded = spec.figures[panel.figure].get("bands")
    seeds_drawn = draws_seeds(sub_all)
    drawn, flat = [], []
    for i, v, sub, text in drawn_variants(ax, panel, sub_all, legend_key):
        width = line_width(i, len(panel.variants))
        # drawn seeds: the min-max is where they run, so the solver's label keeps clear of them
        c = curve(sub, "minmax" if seeds_drawn else st.band, st.window, st.n_boot, st.boot_seed)
        n = int(c["n"].iloc[0])
        text = legend_text(text, sub, st)
        if st.window > 1:
            raw = curve(sub, st.band, 1, st.n_boot, st.boot_seed)
            ax.plot(raw["epoch"], raw["mean"], color=v.color, linewidth=0.7, alpha=0.45)
        marker = VARIANT_MARKERS[i % len(VARIANT_MARKERS)] if len(c) <= SHORT_CURVE else None
        if seeds_drawn and n > 1:
            draw_seeds(ax, sub, v.color, i)
            flat += flat_count(getattr(v, legend_key), sub)
        sns.lineplot(x=c["epoch"], y=c["mean"], ax=ax, color=v.color, label=text, linewidth=width,
                     linestyle=VARIANT_STYLES[i % len(VARIANT_STYLES)], marker=marker,
                     markersize=3 + width, errorbar=None, legend=False)
        if n > 1 and not seeds_drawn and (banded is None or v.id in banded):
            ax.fill_between(c["epoch"], c["low"], c["high"], color=v.color, alpha=0.2, linewidth=0)
        drawn.append(c)
    note_flat_seeds(ax, flat)
    if panel.task in ceiling:
        _draw_ceiling(ax, ceiling[panel.task], drawn)
    ax.set_ylabel(success_label(task_success_rule(panel.task)))
    frame_axes(ax, panel, sub_all)


def footer(spec: FigureSpec, panels: list[Panel], data: pd.DataFrame, st: Style, ceiling: dict[str, float]) -> str:
    """What the lines of these panels are: provenance, band (one seed: none), success rule, solver."""
    curves_ = [p for p in panels if p.study != "subgoals"]
    sub = data[data["panel"].isin([p.id for p in panels])]
    seeds = int(sub["seed"].nunique()) if len(sub) else None
    names = {v for p in curves_ for v in p.variants}
    banded = [v for v in names if v.id in (spec.figures[curves_[0].figure].get("bands") or [])] if curves_ else []
    thin = bool(panels) and all(p.subgoal is not None for p in panels) or bool(curves_) and draws_seeds(sub)
    band = band_note(st, not curves_, seeds, ", ".join(sorted({v.label for v in banded})), thin)
    rules = sorted({task_success_rule(p.task) for p in panels})
    parts = [provenance(sub, st), band, "success: " + "; ".join(RULE_WORDS[r] for r in rules)]
    if any(p.task in ceiling for p in curves_):
        parts.append(SOLVER_NOTE)
    return "; ".join(parts)


def frame_axes(ax: Any, panel: Panel, sub_all: pd.DataFrame) -> None:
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
    else:  # no epochs to count: no ticks (the locator would number a unit interval around 0)
        ax.set_xticks([])
        ax.text(0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center", va="center",
                color="0.4")


def save(fig: Any, out: str | Path) -> None:
    """Write a figure so that the same data give the same bytes: a PDF's creation date is left
    out, or every redraw would change the committed figures."""
    meta = {"CreationDate": None} if str(out).endswith(".pdf") else {}
    fig.savefig(out, dpi=150, metadata=meta)


def plot_panel(spec: FigureSpec, panel_id: str, data: pd.DataFrame, st: Style, ceiling: dict[str, float],
               outputs: Iterable[str | Path]) -> None:
    """One panel as its own figure, legend at the right, provenance note underneath."""
    panel = spec.panel(panel_id)
    legend_key = spec.figures[panel.figure].get("legend", "label")
    fig, ax = plt.subplots(figsize=(5.6, 3.2), layout="constrained")
    draw_panel(ax, panel, data, legend_key, st, ceiling, spec)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False)
    lines = textwrap.wrap(footer(spec, [panel], data, st, ceiling), 135)
    fig.text(0.01, 0.005, "\n".join(lines), fontsize=5.5, color="0.3", ha="left", va="bottom")
    room = 0.03 * len(lines) + 0.01  # the footer's lines, in figure height, kept clear of the axes
    fig.get_layout_engine().set(rect=(0, room, 1, 1 - room))
    for out in outputs:
        save(fig, out)
    plt.close(fig)


def _row_legend(ax: Any, last_set: tuple[str, ...] | None) -> tuple[str, ...]:
    """A legend at a row's end wherever the row's variants differ from the row above."""
    handles, labels = ax.get_legend_handles_labels()
    row_set = tuple(labels)
    if row_set != last_set:
        ax.legend(handles, labels, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    return row_set


def plot_figure(spec: FigureSpec, fig_id: str, data: pd.DataFrame, st: Style, ceiling: dict[str, float],
                outputs: Iterable[str | Path]) -> None:
    """Every panel of a figure on a grid of ``columns`` (figures.yaml), one title for all."""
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
        if panel.study == "subgoals" and panel.subgoal is None:  # its own subgoals: a legend each
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
            continue
        if (i % cols == cols - 1) or i == len(panels) - 1:
            last_set = _row_legend(ax, last_set)
    for j in range(len(panels), rows * cols):
        axes[j // cols][j % cols].set_visible(False)
    note = textwrap.wrap(f"({footer(spec, panels, data, st, ceiling)})", int(13 * (3.3 * cols + 1.9)))
    fig.suptitle(f"{fig_id.replace('fig', 'Fig. ')}: {decl.get('title', '')}\n" + "\n".join(note), fontsize=8)
    for out in outputs:
        save(fig, out)
    plt.close(fig)


def draw(spec_path: str | Path, table: str | Path, ceilings: Sequence[str | Path], st: Style,
         panel: str | None, figure: str | None, outputs: Sequence[str | Path]) -> int:
    """What the plot rules run: the tidy ``table`` of ``panel`` (or of ``figure``) drawn in the
    project's theme to ``outputs``; returns the rows drawn (for the rule's log)."""
    sns.set_theme(style="whitegrid", context="paper")
    spec = load(spec_path)
    data = pd.read_csv(table)
    st = fitted(st, data)
    ceiling = read_ceiling(ceilings)
    if panel is not None:
        plot_panel(spec, panel, data, st, ceiling, outputs)
    else:
        plot_figure(spec, str(figure), data, st, ceiling, outputs)
    return len(data)
