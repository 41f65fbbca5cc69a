"""What a learning-curve panel shows, as numbers and words; ``plot`` draws them.

x = epoch, y = test success rate on the final goal without demonstrations, by the task's
success rule; the line is the mean over seeds, the band min-max across seeds (or a 95 %
bootstrap CI of the mean; a curve of a few epochs draws each seed instead), both smoothed
with a centred running mean (a trailing one would move every rise half a window later:
Fig. 4a's AD crossed 0.8 three epochs late), the raw per-epoch mean drawn faintly beneath
(curves shorter than two windows are drawn unsmoothed); the scripted solver's success share
is a dashed line. Kept apart from matplotlib so that the summaries, the solver label's place
and the notes under every figure can be tested as plain data.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Iterable

import numpy as np
import pandas as pd

from a2.experiments.resample import percentile_ci, seed_resamples


@dataclass(frozen=True)
class Style:
    """How curves are summarised and labelled (from config/config.yaml and the rule)."""

    band: str
    """minmax | bootstrap95."""
    window: int
    """Centred running-mean window in epochs (1 = no smoothing)."""
    n_seeds: int
    """Seeds configured: a curve with fewer says so in its legend."""
    n_boot: int
    boot_seed: int
    scale: str


def fitted(st: Style, data: pd.DataFrame) -> Style:
    """The style for curves of these epochs: a centred mean over a window as long as the curve
    flattens it into its average (3 early epochs, window 5: 0.63, 0.93, 0.93 drawn as one level
    line at 0.83), so curves shorter than two windows are drawn unsmoothed, and say so."""
    epochs = int(data["epoch"].nunique()) if len(data) else 0
    return st if epochs >= 2 * st.window else replace(st, window=1)


def curve(sub: pd.DataFrame, band: str, window: int, n_boot: int, seed: int) -> pd.DataFrame:
    """Per-epoch mean / low / high across seeds, smoothed (centred); columns epoch, mean, low, high, n."""
    wide = sub.pivot_table(index="epoch", columns="seed", values="success").sort_index()
    vals = wide.to_numpy(dtype=float)
    mean = np.nanmean(vals, axis=1)
    if band == "minmax":
        low, high = np.nanmin(vals, axis=1), np.nanmax(vals, axis=1)
    else:  # bootstrap95: percentile CI of the mean across seeds, per epoch
        idx = seed_resamples(vals.shape[1], n_boot, np.random.default_rng(seed))
        low, high = percentile_ci(np.nanmean(vals[:, idx], axis=2), axis=1)  # epochs x n_boot
    out = pd.DataFrame({"epoch": wide.index.to_numpy(), "mean": mean, "low": low, "high": high})
    roll = out[["mean", "low", "high"]].rolling(window, min_periods=1, center=True).mean()
    out[["mean", "low", "high"]] = roll
    out["n"] = int(vals.shape[1])
    return out


def read_ceiling(paths: Iterable[str | Path]) -> dict[str, float]:
    """task -> the scripted solver's success share, from the ``a2 ceiling`` files.

    The line must be scored by the rule the curves under it are (the task's); a file that
    names another rule, or names none for a task scored by the release's (a file written
    before the ceiling followed the task's rule), is refused with the fix."""
    from a2.envs import task_spec  # the task's rule, as a2.experiments.tidy draws its curves by

    out = {}
    for p in paths:
        d = json.loads(Path(p).read_text())
        rule, scored = task_spec(d["task"]).success_rule, d.get("success_rule", "last_step")
        if scored != rule:
            raise ValueError(f"{p}: the ceiling was scored by the {scored!r} rule but {d['task']}'s curves are "
                             f"drawn by the {rule!r} rule; delete the file and rerun (snakemake remakes it with "
                             f"`a2 ceiling`, which scores by the task's rule)")
        out[d["task"]] = float(d["solver_success"])
    return out


def line_width(i: int, n_variants: int) -> float:
    """Line width of the i-th of a panel's variants: earlier ones are drawn wider and first, so
    curves that coincide (e.g. several variants at 0) stay visible under the later, narrower ones."""
    return 1.0 + 1.8 * (n_variants - 1 - i) / max(n_variants - 1, 1)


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


RULE_WORDS = {"last_step": "final goal at the episode's last step",
              "release": "final goal held >= 3 steps, the 2021 release's rule"}
"""How a figure names each success rule (``a2.success.SuccessRule``)."""


def success_label(rule: str, test: str = "test") -> str:
    """The y label of a task's panels: what counts as a success of its ``test`` tests there
    (``guided`` for the demonstration-guided ones)."""
    return f"{test} success" if rule == "last_step" else f"{test} success (release's rule)"


SHORT_CURVE = 5
"""A curve of at most this many epochs (the early scale's 3) is drawn with markers, since 2-3
points joined by straight lines are otherwise read as a measured curve between them, and with
every seed as a thin line instead of a band: early robot seeds either learn (0.8-1.0) or stay at
0, so a min-max band spans the whole axis, covers the other variants and hides that split, and
the mean runs where no seed is; the seeds themselves show it."""


def draws_seeds(data: pd.DataFrame) -> bool:
    """Whether curves over these epochs are short enough (``SHORT_CURVE``) to draw every seed."""
    return 0 < int(data["epoch"].nunique()) <= SHORT_CURVE


def band_note(st: Style, subgoals: bool = False, seeds: int | None = None, banded: str = "",
              thin_seeds: bool = False) -> str:
    """How the lines were made. Subgoal panels draw no band (too many lines), and neither does
    a curve of one seed (its min-max is the line itself), so they say none; ``banded``: the
    variants that have a band where not all do; ``thin_seeds``: panels that draw each seed
    instead of a band (one subgoal's panels, and curves of at most ``SHORT_CURVE`` epochs)."""
    smooth = f"{st.window}-epoch centred running mean" if st.window > 1 else "no smoothing"
    if not subgoals and st.window > 1:
        smooth += " (faint: per-epoch mean)"
    if seeds == 1:
        return f"line: one seed, no band; {smooth}"
    if thin_seeds:
        return f"line: mean over seeds; thin: each seed, unsmoothed; no band; {smooth}"
    if subgoals:
        return f"line: mean over seeds, no band; {smooth}"
    what = "min-max across seeds" if st.band == "minmax" else "95% bootstrap CI of the mean"
    return f"line: mean over seeds; band{' (' + banded + ' only)' if banded else ''}: {what}; {smooth}"


SOLVER_NOTE = "dashed: the scripted solver's success, a reference, not a bound for learners"


def provenance(data: pd.DataFrame, st: Style) -> str:
    """What the curves are made of: scale, seeds and epochs actually present."""
    from a2.config import SCALES
    from a2.runs.budget import paper_epochs

    seeds = sorted({int(s) for s in data["seed"]}) if len(data) else []
    epochs = int(data["epoch"].max()) if len(data) else 0
    short = f" ({len(seeds)} of {st.n_seeds} configured)" if len(seeds) < st.n_seeds else ""
    # a scale that trains some tasks at the paper's epoch size (quick: GridDoorKey15) says which
    sized = sorted(t for t in set(data["task"]) if paper_epochs(t, st.scale)) if st.scale in SCALES else []
    sized_note = f" ({', '.join(sized)}: the paper's epochs)" if sized else ""
    return (f"scale {st.scale}{sized_note}, seeds {', '.join(map(str, seeds)) or 'none'}{short}, "
            f"up to {epochs} epochs")
