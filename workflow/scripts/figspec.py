"""Read config/figures.yaml and derive everything the workflow needs from it.

This module is imported by the Snakefile (to build the run grid and the
targets), by the workflow scripts (aggregation, plots, statistics) and by the
tests, so that the figure declaration is interpreted in exactly one place.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import yaml

from a2.runs.folder import read_info
from a2.runs.layout import PROGRESS, group_dirname, number, run_relpath, variant_dirname

from a2.config import AGENT_CONFIGS, SCALES as _SCALES  # noqa: E402  (the registries)

SCALES = tuple(_SCALES)
"""The scales' names (one list: ``a2.config.SCALES``)."""

num = number
"""Canonical text of an eta / tau value as it appears in paths and on the command line."""


@dataclass(frozen=True)
class Variant:
    id: str
    eta: float
    tau: float | None
    name: str
    label: str
    color: str

    @property
    def key(self) -> str:
        """Identity of the training setting: two variants with the same key share runs."""
        return variant_dirname(self.eta, self.tau)


@dataclass(frozen=True)
class Panel:
    figure: str
    letter: str
    task: str
    agent: str
    study: str
    variants: tuple[Variant, ...]
    title: str
    kind: str

    @property
    def id(self) -> str:
        return f"{self.figure}{self.letter}"


@dataclass(frozen=True, order=True)
class Run:
    """One training run; the unit Snakemake schedules."""

    task: str
    agent: str
    eta: str
    tau: str
    seed: int

    def dir(self, scale: str) -> str:
        return f"results/{scale}/runs/{run_relpath(self.task, self.agent, self.eta, self.tau, self.seed)}"

    def progress(self, scale: str) -> str:
        return f"{self.dir(scale)}/{PROGRESS}"

    def stem(self) -> str:
        return f"{group_dirname(self.task, self.agent)}-{variant_dirname(self.eta, self.tau)}-seed{self.seed}"


@dataclass(frozen=True)
class TrainGroup:
    """Runs of one task and agent trained together by one ``a2 train`` job (one batch)."""

    task: str
    agent: str
    runs: tuple[Run, ...]
    key: str
    """What the runs share: a variant key (eta..-tau..), a panel id, or a run's own stem."""

    @property
    def name(self) -> str:
        """A Snakemake rule name (an identifier)."""
        return "train_" + "".join(c if c.isalnum() else "_" for c in f"{self.task}_{self.agent}_{self.key}")

    @property
    def stem(self) -> str:
        return f"{self.task}-{self.agent}-{self.key}"

    def out_dir(self, scale: str) -> str:
        """``--out`` of the job: the variant folder (``--seeds``) or the task-agent folder (``--run``)."""
        base = f"results/{scale}/runs/{group_dirname(self.task, self.agent)}"
        variants = {(r.eta, r.tau) for r in self.runs}
        if len(variants) == 1 and len(self.runs) > 1:
            return f"{base}/{variant_dirname(*next(iter(variants)))}"
        return base

    def run_flags(self) -> str:
        """The a2 train flags that select exactly these runs (matching ``out_dir``)."""
        variants = {(r.eta, r.tau) for r in self.runs}
        if len(variants) == 1 and len(self.runs) > 1:
            eta, tau = next(iter(variants))
            tau_flag = "" if tau == "none" else f" --tau {tau}"
            return f"--eta {eta}{tau_flag} --seeds {','.join(str(r.seed) for r in self.runs)}"
        return " ".join(f"--run eta={r.eta},tau={r.tau},seed={r.seed}" for r in self.runs)


def train_groups(spec: "FigureSpec", runs: Iterable[Run], mode: str, max_runs: int = 0) -> list[TrainGroup]:
    """Group ``runs`` into batches: ``variant``, ``panel`` (first panel that declares a run) or ``none``.

    ``max_runs > 0`` splits a larger group into the fewest near-equal parts of at most that
    many runs (e.g. a 15-run panel into 8 + 7), so that a few big batches can fill the cores.
    """
    runs = sorted(runs)
    groups: dict[tuple[str, str, str], list[Run]] = {}
    for r in runs:
        if mode == "none":
            key = f"{variant_dirname(r.eta, r.tau)}-seed{r.seed}"
        elif mode == "variant":
            key = variant_dirname(r.eta, r.tau)
        elif mode == "panel":
            key = next(p.id for p in spec.panels if p.task == r.task and p.agent == r.agent
                       and any(num(v.eta) == r.eta and num(v.tau) == r.tau for v in p.variants))
        else:
            raise ValueError(f"unknown batch mode {mode!r}; choose variant, panel or none")
        groups.setdefault((r.task, r.agent, key), []).append(r)
    out = []
    for (t, a, k), rs in sorted(groups.items()):
        parts = max(1, -(-len(rs) // max_runs)) if max_runs > 0 else 1
        for i in range(parts):
            chunk = rs[i::parts]  # round robin: sizes differ by at most one
            out.append(TrainGroup(t, a, tuple(chunk), k if parts == 1 else f"{k}-part{i + 1}of{parts}"))
    return out


@dataclass
class FigureSpec:
    variants: dict[str, Variant]
    tasks: dict[str, dict]
    figures: dict[str, dict]
    panels: list[Panel]

    # -- derived views ---------------------------------------------------
    def figure_ids(self) -> list[str]:
        return list(self.figures)

    def curve_figures(self) -> list[str]:
        """Figures of final-goal success curves (what statistics and claims read): every
        figure without a ``subgoals`` panel."""
        return [f for f in self.figures if all(p.study != "subgoals" for p in self.panels_of(f))]

    def subgoal_names(self, task: str, n: int) -> list[str]:
        """Legend names of a task's n subgoals (the task registry's, else "subgoal i")."""
        from a2.envs import TASKS

        names = list(TASKS[task].subgoals) if task in TASKS else []
        return [names[i] if i < len(names) else f"subgoal {i}" for i in range(n)]

    def panel(self, panel_id: str) -> Panel:
        for p in self.panels:
            if p.id == panel_id:
                return p
        raise KeyError(f"unknown panel {panel_id!r}; known: {', '.join(p.id for p in self.panels)}")

    def panels_of(self, figure: str) -> list[Panel]:
        return [p for p in self.panels if p.figure == figure]

    def tasks_of(self, figure: str) -> list[str]:
        return sorted({p.task for p in self.panels_of(figure)})

    def panel_runs(self, panel: Panel, seeds: Iterable[int]) -> list[Run]:
        return [Run(panel.task, panel.agent, num(v.eta), num(v.tau), int(s))
                for v in panel.variants for s in seeds]

    def runs(self, seeds: Iterable[int], panels: Iterable[Panel] | None = None) -> list[Run]:
        """The deduplicated run grid: runs shared between panels appear once."""
        seeds = list(seeds)
        out: set[Run] = set()
        for p in (self.panels if panels is None else panels):
            out.update(self.panel_runs(p, seeds))
        return sorted(out)


# -- reading and checking config/figures.yaml ----------------------------------

SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "figures.schema.yaml"


def task_kind(task: str) -> str:
    """grid | robot: the task registry's word for it (``a2.envs.TASKS``), read nowhere else."""
    from a2.envs import TASKS

    return TASKS[task].kind


def agents_for(task: str) -> list[str]:
    """The agents that can act in ``task``: their action kind (``a2.config``) is the task's."""
    from a2.envs import TASKS

    return [a for a, cfg in AGENT_CONFIGS.items() if cfg.discrete == TASKS[task].discrete]


class UniqueKeyLoader(yaml.SafeLoader):
    """A SafeLoader that refuses a key repeated in one mapping (PyYAML keeps the last one
    silently, so a copy-pasted variant or panel would replace the first without a word)."""

    def construct_mapping(self, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise ValueError(f"{self.name}: line {line}: key {key!r} appears twice in one mapping "
                                 f"(first on line {seen[key]}); keep one of them")
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: Path) -> object:
    with Path(path).open(encoding="utf-8") as fh:
        loader = UniqueKeyLoader(fh)
        loader.name = str(path)
        try:
            return loader.get_single_data()
        finally:
            loader.dispose()


def schema_problems(raw: object) -> list[str]:
    """One line per place where ``raw`` breaks workflow/schemas/figures.schema.yaml."""
    import jsonschema

    schema = yaml.safe_load(SCHEMA.read_text())
    errors = jsonschema.Draft202012Validator(schema).iter_errors(raw)
    lines = []
    for e in sorted(errors, key=lambda e: [str(x) for x in e.absolute_path]):
        key = ".".join(str(x) for x in e.absolute_path) or "(top level)"
        sub = e.schema if isinstance(e.schema, dict) else {}
        if e.validator == "required":
            missing = [f for f in e.validator_value if not isinstance(e.instance, dict) or f not in e.instance]
            field = missing[0] if missing else "?"
            allowed = sub.get("properties", {}).get(field, {}).get("description", "")
            lines.append(f"{key}: the field {field!r} is missing" + (f"; give {allowed}" if allowed else ""))
        elif e.validator == "additionalProperties" and sub.get("additionalProperties") is False:
            extra = sorted(set(e.instance) - set(sub.get("properties", {})))
            lines.append(f"{key}: unknown field(s) {', '.join(map(repr, extra))}; allowed: "
                         f"{', '.join(sub.get('properties', {}))}")
        else:
            allowed = sub.get("description")
            lines.append(f"{key}: {e.instance!r} is not allowed" + (f"; allowed: {allowed}" if allowed else
                                                                    f" ({e.message})"))
    return lines


def link_problems(raw: dict) -> list[str]:
    """Rules between sections: known variants and tasks, the agent fits the task's kind."""
    from a2.envs import PAPER_TASKS

    lines = [f"tasks.{t}: not a task of the paper's; allowed: {', '.join(PAPER_TASKS)} (a2.envs.TASKS)"
             for t in raw["tasks"] if t not in PAPER_TASKS]
    for fig, f in raw["figures"].items():
        studies = {p["study"] == "subgoals" for p in f["panels"].values()}
        if len(studies) > 1:
            lines.append(f"figures.{fig}: mixes subgoals panels with success-curve panels; put the "
                         "subgoals panels in a figure of their own (statistics and claims read only "
                         "figures of success curves)")
        for letter, p in f["panels"].items():
            key = f"figures.{fig}.panels.{letter}"
            unknown = [v for v in p["variants"] if v not in raw["variants"]]
            if unknown:
                lines.append(f"{key}.variants: unknown variant(s) {unknown}; allowed: the ids of the "
                             f"variants: section ({', '.join(raw['variants'])})")
            task = raw["tasks"].get(p["task"])
            if task is None or p["task"] not in PAPER_TASKS:
                lines.append(f"{key}.task: unknown task {p['task']!r}; allowed: {', '.join(raw['tasks'])}")
            elif p["agent"] not in agents_for(p["task"]):
                fits = agents_for(p["task"])
                lines.append(f"{key}.agent: {p['agent']} cannot train {p['task']} (a {task_kind(p['task'])} "
                             f"task); allowed: {' or '.join(fits)}")
    return lines


def check(raw: object, path: Path) -> None:
    """Raise one ValueError listing every problem of the declaration, naming file and key."""
    problems = schema_problems(raw)
    if not problems:
        problems = link_problems(raw)  # only meaningful once the shape is right
    if problems:
        raise ValueError(f"Invalid figure declaration {path}:\n" + "\n".join(f"  {x}" for x in problems))


def load(path: str | Path) -> FigureSpec:
    """The figure declaration, checked as a whole (see ``check``) before anything uses it."""
    raw = read_yaml(Path(path))
    check(raw, Path(path))
    variants = {}
    for vid, v in raw["variants"].items():
        tau = v.get("tau")
        variants[vid] = Variant(vid, float(v["eta"]), None if tau is None else float(tau),
                                v["name"], v["label"], v["color"])
    keys = [v.key for v in variants.values()]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise ValueError(f"{path}: two variants declare the same (eta, tau) setting: {sorted(dup)}")
    tasks = raw["tasks"]
    panels = []
    for fig, f in raw["figures"].items():
        for letter, p in f["panels"].items():
            t = tasks[p["task"]]
            panels.append(Panel(fig, letter, p["task"], p["agent"], p["study"],
                                tuple(variants[v] for v in p["variants"]),
                                f"{t['title']}-{p['agent'].upper()}", task_kind(p["task"])))
    return FigureSpec(variants, tasks, raw["figures"], panels)


# -- compute-cost table (config/cost_table.csv, written by the benchmark) ----

def read_cost_table(path: str | Path) -> dict[tuple[str, str, str], dict[str, float]]:
    """(task, agent, scale) -> {epochs, seconds_per_epoch, seconds_per_run}; {} if absent."""
    path = Path(path)
    if not path.exists():
        return {}
    table = {}
    with path.open(newline="") as fh:
        for row in csv.DictReader(fh):
            try:
                table[(row["task"], row["agent"], row["scale"])] = {
                    k: float(row[k]) for k in ("epochs", "seconds_per_epoch", "seconds_per_run")
                    if row.get(k) not in (None, "")}
            except (KeyError, ValueError):
                continue
    return table


def stale_runs(runs: Iterable[Run], scale: str, root: Path = Path(".")) -> list[tuple[Run, list[str]]]:
    """Finished runs whose run.json records other loop settings than ``scale`` gives now, with
    the fields that differ (``a2.config.stale_fields``; e.g. a ``quick`` run trained before its
    budgets changed). The workflow skips finished runs, so these would otherwise be drawn as
    runs of this scale. Runs whose run.json records no ``loop`` are not judged."""
    from a2.config import stale_fields

    out = []
    for r in runs:
        if not (root / r.progress(scale)).exists():
            continue
        info, _ = read_info(root / r.dir(scale))
        diff = stale_fields((info or {}).get("loop"), r.task, scale, float(r.eta),
                            None if r.tau == "none" else float(r.tau))
        if diff:
            out.append((r, diff))
    return out


def stale_message(stale: list[tuple[Run, list[str]]], scale: str) -> str:
    """What to say of finished runs that ``stale_runs`` found: which, how they differ, the fix
    (the same words ``a2 status`` uses for such a run)."""
    dirs = [r.dir(scale) for r, _ in stale]
    return (f"[a2] error: {len(stale)} finished run(s) of scale={scale} were trained with other loop "
            f"settings than this scale has now (e.g. {dirs[0]} differs in {', '.join(stale[0][1])}), so "
            f"they cannot be drawn as its runs. {STALE_FIX}:\n  rm -r " + " ".join(dirs[:3])
            + (f" ... ({len(dirs)} in all)" if len(dirs) > 3 else ""))


STALE_FIX = "Delete or move them aside and rerun, which trains them anew"
"""The fix for a stale run, in the plan's message and in ``a2 status``."""


def cost_row(table: dict, task: str, agent: str, scale: str) -> dict[str, float] | None:
    """The cost-table row of (task, agent, scale). Where the scale's epochs of the task are the
    paper's (``Scale.paper_sized``: all of ``early``, GridDoorKey15 at ``quick``) and the table
    has no row of its own, it is the paper row's seconds per epoch times the scale's epochs."""
    from a2.config import get_scale

    row = table.get((task, agent, scale))
    paper = table.get((task, agent, "paper"))
    sized = scale in SCALES and get_scale(scale).paper_sized(task)
    if row is not None or not sized or not paper or "seconds_per_epoch" not in paper:
        return row
    epochs = get_scale(scale).epochs_for(task)
    startup = max(0.0, paper.get("seconds_per_run", 0.0) - paper.get("epochs", 0.0) * paper["seconds_per_epoch"])
    return {"epochs": float(epochs), "seconds_per_epoch": paper["seconds_per_epoch"],
            "seconds_per_run": epochs * paper["seconds_per_epoch"] + startup}


def estimate_core_hours(runs: Iterable[Run], scale: str, table: dict, threads: int = 1):
    """(core_hours or None, list of (task, agent) pairs the table lacks)."""
    total, missing = 0.0, set()
    for r in runs:
        row = cost_row(table, r.task, r.agent, scale)
        if row is None or "seconds_per_run" not in row:
            missing.add((r.task, r.agent))
            continue
        total += row["seconds_per_run"] * threads / 3600.0
    return (None if missing else total), sorted(missing)


def runtime_minutes(task: str, agent: str, scale: str, table: dict, safety: float,
                    default: int) -> int:
    row = cost_row(table, task, agent, scale)
    if row is None or "seconds_per_run" not in row:
        return int(default)
    return max(5, int(math.ceil(row["seconds_per_run"] * safety / 60.0)) + 5)
