"""config/figures.yaml as objects: the variants, the panels and figures, and the run grid.

The figures are declared once, in that file; the Snakefile (run grid and targets), the
aggregation, the plots, the statistics and the claims all read it through ``load``, so the
declaration is interpreted in exactly one place. ``load`` checks it as a whole first
(``spec_checks``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

from a2.runs.key import RunKey
from a2.experiments.spec_checks import check, read_yaml, task_kind
from a2.runs.layout import variant_dirname


@dataclass(frozen=True)
class Variant:
    """One (eta, tau_S) setting of A2 with how figures name and colour it."""

    id: str
    eta: float
    tau: float | None
    name: str
    """The family shown in legends of the general-performance figure (vanilla, AD, ADAE)."""
    label: str
    """The value-level name of the ablations (e.g. "AD, η = 0.25")."""
    color: str

    @property
    def key(self) -> str:
        """Identity of the training setting: two variants with the same key share runs."""
        return variant_dirname(self.eta, self.tau)


@dataclass(frozen=True)
class Panel:
    """One panel: a task, an agent, a study (general, eta, tau, subgoals) and its variants."""

    figure: str
    letter: str
    task: str
    agent: str
    study: str
    variants: tuple[Variant, ...]
    title: str
    kind: str
    """grid | robot: the task registry's kind of the panel's task."""
    subgoal: int | None = None
    """A subgoals panel of one subgoal (0-based), drawn with every seed; None: every subgoal's mean."""

    @property
    def id(self) -> str:
        """figure + letter, e.g. fig4a: the panel's target and file name."""
        return f"{self.figure}{self.letter}"


@dataclass
class FigureSpec:
    """The whole declaration; every view the workflow needs is derived from it here."""

    variants: dict[str, Variant]
    tasks: dict[str, dict[str, Any]]
    figures: dict[str, dict[str, Any]]
    panels: list[Panel]

    def figure_ids(self) -> list[str]:
        """The figures in declaration order (fig3, fig4, subgoals): the figure targets."""
        return list(self.figures)

    def curve_figures(self) -> list[str]:
        """Figures of final-goal success curves (what statistics and claims read): every
        figure without a ``subgoals`` panel."""
        return [f for f in self.figures if all(p.study != "subgoals" for p in self.panels_of(f))]

    def subgoal_names(self, task: str, n: int) -> list[str]:
        """Legend names of a task's n subgoals (the task registry's, else "subgoal i")."""
        return [_subgoal_name(task, i) for i in range(n)]

    def panel(self, panel_id: str) -> Panel:
        """The panel ``panel_id`` (e.g. fig4a); a KeyError names the known ones."""
        for p in self.panels:
            if p.id == panel_id:
                return p
        raise KeyError(f"unknown panel {panel_id!r}; known: {', '.join(p.id for p in self.panels)}")

    def panels_of(self, figure: str) -> list[Panel]:
        """A figure's panels in declaration order."""
        return [p for p in self.panels if p.figure == figure]

    def tasks_of(self, figure: str) -> list[str]:
        """The tasks a figure's panels train (whose ceilings it draws)."""
        return sorted({p.task for p in self.panels_of(figure)})

    def aggregate_tasks(self, panel_has_runs: Callable[[str], bool]) -> list[str]:
        """The tasks whose solver success the aggregate view normalises by: those of the Fig. 4
        (``general`` study) panels for which ``panel_has_runs(panel_id)``, so that a partial
        view never asks for the ceiling of a task it cannot draw."""
        return sorted({p.task for p in self.panels if p.study == "general" and panel_has_runs(p.id)})

    def panel_runs(self, panel: Panel, seeds: Iterable[int]) -> list[RunKey]:
        """Every run a panel draws: its variants x ``seeds``, in declaration order."""
        return [RunKey(panel.task, panel.agent, v.eta, v.tau, int(s))
                for v in panel.variants for s in seeds]

    def runs(self, seeds: Iterable[int], panels: Iterable[Panel] | None = None) -> list[RunKey]:
        """The deduplicated run grid: runs shared between panels appear once."""
        seeds = list(seeds)
        out: set[RunKey] = set()
        for p in (self.panels if panels is None else panels):
            out.update(self.panel_runs(p, seeds))
        return sorted(out)


def _subgoal_name(task: str, i: int) -> str:
    """Subgoal i's (0-based) short name from the task registry, else "subgoal i"."""
    from a2.envs import TASKS  # the registry only

    names = TASKS[task].subgoals if task in TASKS else ()
    return names[i] if i < len(names) else f"subgoal {i}"


def _variants(raw: dict[str, Any], path: str | Path) -> dict[str, Variant]:
    """The variants: section; two variants may not declare the same (eta, tau) setting."""
    variants = {}
    for vid, v in raw.items():
        tau = v.get("tau")
        variants[vid] = Variant(vid, float(v["eta"]), None if tau is None else float(tau),
                                v["name"], v["label"], v["color"])
    keys = [v.key for v in variants.values()]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise ValueError(f"{path}: two variants declare the same (eta, tau) setting: {sorted(dup)}")
    return variants


def load(path: str | Path) -> FigureSpec:
    """The figure declaration, checked as a whole (``spec_checks.check``) before anything uses it."""
    raw = read_yaml(Path(path))
    check(raw, Path(path))
    variants = _variants(raw["variants"], path)
    tasks = raw["tasks"]
    panels = []
    for fig, f in raw["figures"].items():
        for letter, p in f["panels"].items():
            title = f"{tasks[p['task']]['title']}-{p['agent'].upper()}"
            one = p.get("subgoal")
            if one is not None:
                title += f": {one}. {_subgoal_name(p['task'], one - 1)}"
            panels.append(Panel(fig, letter, p["task"], p["agent"], p["study"],
                                tuple(variants[v] for v in p["variants"]), title, task_kind(p["task"]),
                                None if one is None else one - 1))
    return FigureSpec(variants, tasks, raw["figures"], panels)
