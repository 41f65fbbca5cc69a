"""One training run of the grid, where it lives, and whether a finished one can still be drawn.

A ``Run`` is the unit the workflow schedules and every figure reads: (task, agent, eta,
tau, seed). Its folder comes from ``a2.runs.layout``, the one owner of the folder rule, so
``a2 train``, ``a2 status`` and the workflow cannot disagree on where a run is. The run grid
itself (which runs a figure needs) is derived from the declaration in ``spec``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from a2.config import SCALES as _SCALES
from a2.runs.identity import stale_fields
from a2.runs.folder import read_info
from a2.runs.layout import PROGRESS, group_dirname, number, run_relpath, variant_dirname

SCALES: tuple[str, ...] = tuple(_SCALES)
"""The scales' names (one list: ``a2.config.SCALES``); the workflow's ``scale`` wildcard."""

num = number
"""Canonical text of an eta / tau value as it appears in paths and on the command line."""

STALE_FIX = "Delete or move them aside and rerun, which trains them anew"
"""The fix for a stale run, in the plan's message (``a2 status`` says the same in its words)."""


@dataclass(frozen=True, order=True)
class Run:
    """One training run; the unit Snakemake schedules. ``eta`` and ``tau`` are path text
    (``num``; tau "none" without adaptive exploration) so that a run is hashable and sorts."""

    task: str
    agent: str
    eta: str
    tau: str
    seed: int

    def dir(self, scale: str) -> str:
        """The run's folder relative to the repository: results/<scale>/runs/<folder rule>."""
        return f"results/{scale}/runs/{run_relpath(self.task, self.agent, self.eta, self.tau, self.seed)}"

    def progress(self, scale: str) -> str:
        """Its progress.csv: written once, at the end, so its presence means 'finished'."""
        return f"{self.dir(scale)}/{PROGRESS}"

    def stem(self) -> str:
        """A flat name for logs: task-agent-variant-seed."""
        return f"{group_dirname(self.task, self.agent)}-{variant_dirname(self.eta, self.tau)}-seed{self.seed}"


def stale_runs(runs: Iterable[Run], scale: str, root: Path = Path(".")) -> list[tuple[Run, list[str]]]:
    """Finished runs whose run.json records other settings than their flags give now, with the
    fields that differ (``a2.runs.identity.stale_fields``: e.g. a ``quick`` run trained before
    its budgets changed, or a robot run of an older control period). The workflow skips
    finished runs, so these would otherwise be drawn as runs of this scale. Runs whose run.json
    records too little are not judged."""
    out = []
    for r in runs:
        if not (root / r.progress(scale)).exists():
            continue
        info, _ = read_info(root / r.dir(scale))
        # judged as the run its folder says it is (run.json may predate some of these fields)
        where = {"task": r.task, "agent": r.agent, "scale": scale, "eta": float(r.eta),
                 "tau": None if r.tau == "none" else float(r.tau), "seed": int(r.seed)}
        diff = stale_fields({**(info or {}), **where})
        if diff:
            out.append((r, diff))
    return out


def stale_message(stale: list[tuple[Run, list[str]]], scale: str) -> str:
    """What to say of finished runs that ``stale_runs`` found: which, how they differ, the fix
    (the same advice ``a2 status`` gives for such a run)."""
    dirs = [r.dir(scale) for r, _ in stale]
    return (f"[a2] error: {len(stale)} finished run(s) of scale={scale} were trained with other "
            f"settings than this scale gives now (e.g. {dirs[0]} differs in {', '.join(stale[0][1])}), so "
            f"they cannot be drawn as its runs. {STALE_FIX}:\n  rm -r " + " ".join(dirs[:3])
            + (f" ... ({len(dirs)} in all)" if len(dirs) > 3 else ""))
