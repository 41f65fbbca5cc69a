"""The aggregate view (rule aggregate_view): rliable's IQM, probability of improvement and
performance profiles.

Reads the per-seed metrics (``stats``) and the ``aggregate`` declaration of config/claims.yaml:
per panel and over every panel that has runs of all the declared variants, the IQM of each
variant and the probability that one variant's run beats another's, each with a stratified
bootstrap interval drawn from its own random stream (``resample.stream``: the statistic, the
metric, what is compared and the panels it spans), so adding runs to one panel changes
only that panel's rows and the all-panel rows. Writes a table and one figure.

As rliable does, scores are normalised per task before they are pooled: each run's AUC and
final success are divided by the scripted solver's success on its task (the ceiling files),
so a task whose solver reaches 0.73 weighs as much as one whose solver reaches 0.98. The
probability of improvement compares runs within a task and is the same either way. The
performance profile (drawn, not tabled) is the share of all pooled runs whose normalised final
success exceeds each threshold, per variant, with its stratified-bootstrap band: where the IQM
gives one number, it shows the whole distribution of the runs' scores.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from a2.experiments import claims_spec  # noqa: E402
from a2.experiments.curves import read_ceiling  # noqa: E402
from a2.experiments.plot import save  # noqa: E402  (the project's deterministic save: no PDF creation date)
from a2.experiments.resample import stream  # noqa: E402
from a2.experiments.rlmetrics import improvement_interval, iqm_interval, profile_band  # noqa: E402
from a2.experiments.spec import FigureSpec, Panel, load  # noqa: E402

METRIC = {"auc": "AUC", "final": "final success"}
COLUMNS = ["statistic", "metric", "scores", "compared", "scope", "panels", "runs", "estimate", "low", "high"]
RAW, NORMALISED = "raw", "/ solver"
"""The ``scores`` column: success as measured, or divided by the task's scripted-solver success."""


def caveat(table: pd.DataFrame) -> str:
    """The view's warning, with the run counts of its single-panel IQM rows (an early-scale panel
    may hold fewer seeds than another)."""
    counts = table.loc[(table["statistic"] == "IQM") & (table["scope"] != "all panels"), "runs"] if len(table) else []
    if not len(counts):
        return "descriptive; the verdicts are the claims report's"
    lo, hi = int(min(counts)), int(max(counts))
    return (f"descriptive: {lo if lo == hi else f'{lo}-{hi}'} runs per variant and panel, and percentile "
            "intervals over so few undercover; the verdicts are the claims report's")


def runs_of(per_seed: pd.DataFrame, panel: Panel, ref: str, metric: str, scale: float = 1.0) -> np.ndarray:
    """The per-seed values of one variant (id or legend name) of a panel, divided by ``scale``."""
    vid = claims_spec.resolve(panel, ref).id
    sel = per_seed[(per_seed["panel"] == panel.id) & (per_seed["variant"] == vid)]
    return sel[metric].dropna().to_numpy(dtype=float) / scale


def _rows(scope: str, panels: list[Panel], per_seed: pd.DataFrame, decl: dict[str, Any], metric: str,
          n_boot: int, seed: int, ceiling: dict[str, float]) -> list[dict]:
    """IQM of every variant (normalised by each task's solver when every task has a ceiling)
    and P(improvement) of every pair over ``panels``."""
    ids = ",".join(p.id for p in panels)
    normalised = all(ceiling.get(p.task, 0) > 0 for p in panels)
    scores = NORMALISED if normalised else RAW
    out = []
    for ref in decl["variants"]:
        strata = [runs_of(per_seed, p, ref, metric, ceiling[p.task] if normalised else 1.0) for p in panels]
        est = iqm_interval(strata, n_boot, stream(seed, "iqm", metric, ref, ids))
        out.append(dict(zip(COLUMNS, ("IQM", metric, scores, ref, scope, len(panels), sum(map(len, strata)), *est))))
    for a, b in decl["pairs"]:
        pairs = [(runs_of(per_seed, p, a, metric), runs_of(per_seed, p, b, metric)) for p in panels]
        est = improvement_interval(pairs, n_boot, stream(seed, "poi", metric, f"{a}>{b}", ids))
        runs = sum(len(x) + len(y) for x, y in pairs)
        out.append(dict(zip(COLUMNS, ("P(improvement)", metric, RAW, f"{a} > {b}", scope, len(panels), runs, *est))))
    return out


def aggregate_table(spec: FigureSpec, decl: dict[str, Any], per_seed: pd.DataFrame, n_boot: int,
                    seed: int, ceiling: dict[str, float] | None = None) -> pd.DataFrame:
    """Rows per panel with runs of every declared variant, then over all of those panels;
    ``ceiling``: task -> solver success, by which IQM scores are normalised (``NORMALISED``)."""
    ceiling = ceiling or {}
    panels = [p for p in claims_spec.select(spec.panels, decl["panels"])
              if all(len(runs_of(per_seed, p, v, "auc")) for v in decl["variants"])]
    rows = []
    for metric in decl["metrics"]:
        for p in panels:
            rows += _rows(p.id, [p], per_seed, decl, metric, n_boot, seed, ceiling)
        if len(panels) > 1:
            rows += _rows("all panels", panels, per_seed, decl, metric, n_boot, seed, ceiling)
    return pd.DataFrame(rows, columns=COLUMNS)


PROFILE_METRIC = "final"
THRESHOLDS = np.linspace(0.0, 1.2, 241)
"""Normalised scores may pass 1 (a learner above its task's solver), hence up to 1.2."""


def profiles(spec: FigureSpec, decl: dict[str, Any], per_seed: pd.DataFrame, n_boot: int, seed: int,
             ceiling: dict[str, float], panels: Sequence[str]) -> pd.DataFrame:
    """Each declared variant's performance profile over ``panels`` (the table's all-panel
    scope): columns variant, color (its curves' colour), threshold, share, low, high; empty unless every task has a solver
    line (raw success of tasks with different solvers is not one scale)."""
    chosen = [spec.panel(p) for p in panels]
    if not chosen or not all(ceiling.get(p.task, 0) > 0 for p in chosen):
        return pd.DataFrame(columns=["variant", "color", "threshold", "share", "low", "high"])
    ids = ",".join(panels)
    frames = []
    for ref in decl["variants"]:
        strata = [runs_of(per_seed, p, ref, PROFILE_METRIC, ceiling[p.task]) for p in chosen]
        share, lo, hi = profile_band(strata, THRESHOLDS, n_boot, stream(seed, "profile", PROFILE_METRIC, ref, ids))
        color = claims_spec.resolve(chosen[0], ref).color
        frames.append(pd.DataFrame({"variant": ref, "color": color, "threshold": THRESHOLDS, "share": share,
                                    "low": lo, "high": hi}))
    return pd.concat(frames, ignore_index=True)


def degenerate(low: Any, high: Any) -> Any:
    """An interval of zero width: every resample gave the same value (e.g. P = 1 when every run
    of one variant beats every run of the other), which says nothing about its uncertainty."""
    return np.isclose(low, high, rtol=0, atol=1e-12)


def _interval_plot(ax: Any, rows: pd.DataFrame, label_col: str, title: str, xlim: tuple[float, float]) -> None:
    """Points with horizontal 95 % interval bars, one line per row (top to bottom), each with its
    numbers written beside it (intervals narrower than a marker stay readable); a degenerate
    interval is drawn hollow and says so."""
    y = np.arange(len(rows))[::-1]
    flat = np.asarray(degenerate(rows["low"], rows["high"]))
    ax.errorbar(rows["estimate"], y, xerr=[rows["estimate"] - rows["low"], rows["high"] - rows["estimate"]],
                fmt="none", ecolor="#555555", elinewidth=2.2, capsize=4)
    est = rows["estimate"].to_numpy()
    ax.scatter(est[~flat], y[~flat], s=22, color="#222222", zorder=3)
    ax.scatter(est[flat], y[flat], s=40, facecolors="white", edgecolors="#222222", zorder=3)
    for yi, (est, lo, hi, f) in zip(y, zip(rows["estimate"], rows["low"], rows["high"], flat)):
        text = f"{est:.2f} (degenerate interval)" if f else f"{est:.2f} [{lo:.2f}, {hi:.2f}]"
        right = est < 0.55 * (xlim[0] + xlim[1])
        ax.annotate(text, (hi if right else lo, yi), xytext=(6 if right else -6, 0), textcoords="offset points",
                    ha="left" if right else "right", va="center", fontsize=6.5, color="#333333")
    ax.set_yticks(y, rows[label_col])
    ax.set_xlim(*xlim)
    ax.set_title(title, fontsize=10)
    ax.grid(axis="x", alpha=0.3)


def _profile_plot(ax: Any, prof: pd.DataFrame, panels: str) -> None:
    """Each variant's share of runs above each normalised final success, with its band."""
    for variant, rows in prof.groupby("variant", sort=False):
        color = rows["color"].iloc[0]
        ax.step(rows["threshold"], rows["share"], where="post", color=color, lw=1.8, label=variant)
        ax.fill_between(rows["threshold"], rows["low"], rows["high"], step="post", color=color, alpha=0.15, lw=0)
    ax.set_xlabel("final success / task's solver success")
    ax.set_ylabel("share of runs above")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"Performance profile over {panels}", fontsize=10)
    ax.legend(fontsize=7, frameon=False)
    ax.grid(alpha=0.3)


def draw(table: pd.DataFrame, scale: str, out: Sequence[str | Path], prof: pd.DataFrame | None = None) -> None:
    """One figure: IQM per variant and metric (all panels), P(improvement) per pair and scope,
    and the performance profile where ``prof`` has one."""
    drawn = prof is not None and not prof.empty
    fig, axes = plt.subplots(1, 4 if drawn else 3, figsize=(18.5 if drawn else 14, 4.2), constrained_layout=True)
    if table.empty:
        for ax in axes:
            ax.axis("off")
        axes[1].text(0.5, 0.5, "no panel has runs of every variant yet", ha="center")
    else:
        last = table["scope"].iloc[-1]  # 'all panels' when there are several, else the one panel
        panels = ", ".join(dict.fromkeys(s for s in table["scope"] if s != "all panels"))
        iqm_rows = table[(table["statistic"] == "IQM") & (table["scope"] == last)]
        unit = "success / task's solver success" if (iqm_rows["scores"] == NORMALISED).all() else "raw success"
        _interval_plot(axes[0], iqm_rows.assign(what=iqm_rows["compared"] + ", " + iqm_rows["metric"].map(METRIC)),
                       "what", f"IQM over {panels}\n({unit})", (-0.02, 1.25))
        for ax, metric in zip(axes[1:], ("auc", "final")):
            poi = table[(table["statistic"] == "P(improvement)") & (table["metric"] == metric)]
            _interval_plot(ax, poi.assign(what=poi["compared"] + ", " + poi["scope"]), "what",
                           f"P(improvement), {METRIC[metric]}", (-0.02, 1.25))
            ax.axvline(0.5, color="#bbbbbb", lw=1, ls="--")
        if drawn:
            _profile_plot(axes[3], prof, panels)
    fig.suptitle(f"Aggregate view ({scale} scale): stratified-bootstrap 95 % intervals over seeds; {caveat(table)}",
                 fontsize=9)
    for path in out:
        save(fig, path)
    plt.close(fig)


def aggregate_view(spec_path: str | Path, claims_path: str | Path, per_seed: str | Path, n_boot: int,
                   boot_seed: int, scale: str, figures: Sequence[str | Path],
                   ceilings: Sequence[str | Path] = ()) -> pd.DataFrame:
    """What rule aggregate_view runs: the table of config/claims.yaml's ``aggregate``
    declaration over the per-seed metrics (IQM normalised by the ``ceilings`` files' solver
    success), drawn to ``figures``; returns the table."""
    spec = load(spec_path)
    _, decl = claims_spec.load(spec, claims_path)
    metrics, ceiling = pd.read_csv(per_seed), read_ceiling(ceilings)
    table = aggregate_table(spec, decl, metrics, int(n_boot), int(boot_seed), ceiling)
    panels = list(dict.fromkeys(s for s in table["scope"] if s != "all panels"))
    draw(table, scale, figures, profiles(spec, decl, metrics, int(n_boot), int(boot_seed), ceiling, panels))
    return table
