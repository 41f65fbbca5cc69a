"""``a2 status [RESULTS_DIR]``: one table of every run folder under a results tree.

A run folder is a folder holding ``run.partial.json`` (``a2 train`` writes it before the
first epoch) or, once finished, ``run.json``. Each gets one state:

    finished     progress.csv exists (noted "stale" when it was trained with other settings
                 than its flags give now, e.g. by hand with --epochs, or a robot run of an
                 older control period: the workflow will not draw it)
    running      its train.lock is held by a live process (the holder's pid is shown)
    interrupted  no live holder and not finished: rerun its command to resume
                 (from checkpoint.pt, or from the start when no epoch was saved)
    broken       run(.partial).json or checkpoint.pt cannot be read (``a2 train --restart`` for the latter)

plus the epoch reached (of the run's ``epochs``), the last test success by the task's rule
(``release_test_success`` on the robot tasks, ``test_success`` on the grid; the rule is named
beside it, and a run without the release's column shows ours, named so), the core-hours
spent (each epoch's ``wall_s`` x threads / the size of the batch that trained it: a batch
shares its process between its runs) and an estimate of the core-hours left (the run's own
rate per epoch x epochs left). Nothing is written and no lock is taken for longer than a
probe; the command never needs torch.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from a2.runs.folder import read_info
from a2.runs.layout import CHECKPOINT, LOCK_NAME, PROGRESS, PROGRESS_PARTIAL, RUN_JSON, RUN_PARTIAL_JSON
from a2.runs.progress import RULE_WORDS

STATES = ("finished", "running", "interrupted", "broken")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("results_dir", nargs="?", default="results", metavar="RESULTS_DIR",
                   help="folder searched for run folders (default: results)")


@dataclass
class RunStatus:
    path: Path
    state: str
    epoch: int | None = None
    epochs: int | None = None
    success: float | None = None
    rule: str = "last_step"
    """The rule ``success`` was scored by."""
    spent_h: float | None = None
    left_h: float | None = None
    note: str = ""


def lock_holder(folder: Path) -> str | None:
    """The holder's pid when a live process holds the folder's lock, else None.

    The probe takes a shared lock without waiting and drops it at once; it never creates
    the lock file, so folders of older runs are left as they are."""
    import fcntl

    lock = folder / LOCK_NAME
    try:
        fd = os.open(lock, os.O_RDONLY)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        try:
            return str(json.loads(lock.read_text()).get("pid", "?"))
        except (OSError, ValueError, AttributeError):
            return "?"
    finally:
        os.close(fd)  # also drops the probe's lock when it was granted
    return None


def checkpoint_problem(path: Path) -> str | None:
    """A cheap look at checkpoint.pt: torch writes a zip archive, so an empty, truncated or
    foreign file has no readable zip directory (``a2 train`` reads it fully before training)."""
    try:
        with zipfile.ZipFile(path) as z:
            z.namelist()
    except (OSError, zipfile.BadZipFile, ValueError) as err:
        return f"checkpoint.pt unreadable ({type(err).__name__}); a2 train --restart moves it aside"
    return None


def read_progress(path: Path) -> list[dict[str, str]]:
    """The rows of a progress CSV ([] when absent, empty or unreadable)."""
    try:
        with path.open(newline="") as fh:
            return list(csv.DictReader(fh))
    except (OSError, csv.Error, UnicodeDecodeError):
        return []


def costs(info: dict[str, Any], rows: list[dict[str, str]]) -> tuple[float | None, float | None]:
    """(core-hours spent, core-hours left) of one run from its progress rows; None where it
    cannot be told. Spent: each epoch's wall time x threads / the size of the batch that trained
    it (``a2.runs.provenance.core_seconds``); left: the run's own rate per epoch x epochs left."""
    from a2.runs.provenance import core_seconds

    try:
        spent = core_seconds(info, [float(r["wall_s"]) for r in rows]) / 3600.0
    except (KeyError, TypeError, ValueError, AttributeError):
        return None, None
    epochs, done = info.get("epochs"), len(rows)
    if not isinstance(epochs, int) or done == 0:
        return spent, (0.0 if isinstance(epochs, int) and done >= epochs else None)
    return spent, spent / done * max(0, epochs - done)


def stale_note(info: dict[str, Any]) -> str:
    """For a finished run trained with other settings than its flags give now: what differs
    and the fix, as the workflow says it (it will not draw such a run); else ""."""
    from a2.runs.identity import stale_fields

    diff = stale_fields(info)
    if not diff:
        return ""
    return (f"stale: trained with other settings than scale {info['scale']} gives now (differs in "
            f"{', '.join(diff)}); the workflow will not draw it: delete or move it aside and rerun")


def inspect(folder: Path) -> RunStatus:
    """The state of one run folder (one holding run.json or run.partial.json)."""
    info, problem = read_info(folder)
    if info is None:
        return RunStatus(folder, "broken", note=problem)
    epochs = info.get("epochs") if isinstance(info.get("epochs"), int) else None
    if (folder / PROGRESS).exists():
        rows = read_progress(folder / PROGRESS)
        state, note = "finished", stale_note(info)
    else:
        rows = read_progress(folder / PROGRESS_PARTIAL)
        holder = lock_holder(folder)
        ckpt = folder / CHECKPOINT
        problem = checkpoint_problem(ckpt) if holder is None and ckpt.exists() else None
        if holder is not None:
            state, note = "running", f"pid {holder}"
        elif problem is not None:
            state, note = "broken", problem
        elif stale_note(info):  # a2 train would refuse to resume it
            state, note = "interrupted", stale_note(info).replace("the workflow will not draw it", "a2 train will not resume it")
        else:
            state = "interrupted"
            note = "rerun its command to resume" if ckpt.exists() else "no epoch saved; rerun its command"
    done, row = len(rows), (rows[-1] if rows else None)
    spent, left = costs(info, rows)
    if state == "finished":
        left = 0.0
    success, rule = last_success(info, row)
    return RunStatus(folder, state, done, epochs, success, rule, spent, left, note)


def last_success(info: dict[str, Any], row: dict[str, str] | None) -> tuple[float | None, str]:
    """The last row's test success by the run's task's rule, and that rule; by ours where the
    row has no value in the rule's column (a run from before the release's was recorded)."""
    from a2.runs.progress import task_test_column

    column, rule = task_test_column(str(info.get("task", "")))
    for col, r in ((column, rule), ("test_success", "last_step")):
        try:
            return float((row or {})[col]), r
        except (TypeError, KeyError, ValueError):  # no row, no such column, or an empty cell
            continue
    return None, rule


def find_runs(root: Path) -> list[Path]:
    """Every folder under ``root`` (itself included) that holds run.json or run.partial.json, sorted."""
    found = []
    for here, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if RUN_JSON in files or RUN_PARTIAL_JSON in files:
            found.append(Path(here))
    return sorted(found)


def hours(x: float | None) -> str:
    return "?" if x is None else f"{x:.2f}"


def table(statuses: list[RunStatus], root: Path) -> str:
    """The table, then one line of totals per state and of core-hours."""
    head = ("run", "state", "epoch", "test (rule)", "core-h spent", "core-h left", "note")
    rows = [head]
    for s in statuses:
        rel = str(s.path.relative_to(root)) if s.path != root else "."
        epoch = "" if s.epoch is None else f"{s.epoch}/{'?' if s.epochs is None else s.epochs}"
        succ = "" if s.success is None else f"{s.success:.2f} ({RULE_WORDS[s.rule]})"
        rows.append((rel, s.state, epoch, succ, hours(s.spent_h), hours(s.left_h), s.note))
    widths = [max(len(r[i]) for r in rows) for i in range(len(head) - 1)]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1] for r in rows]
    counts = ", ".join(f"{sum(s.state == st for s in statuses)} {st}" for st in STATES)
    spent = sum(s.spent_h or 0.0 for s in statuses)
    left = sum(s.left_h or 0.0 for s in statuses)
    unknown = sum(s.left_h is None for s in statuses)
    lines.append(f"{len(statuses)} runs under {root}: {counts}")
    lines.append(f"core-hours: {spent:.2f} spent, about {left:.2f} left"
                 + (f" (not counting {unknown} run(s) with no finished epoch to time)" if unknown else ""))
    return "\n".join(line.rstrip() for line in lines)


def run(args: argparse.Namespace) -> int:
    root = Path(args.results_dir)
    if not root.is_dir():
        print(f"a2 status: error: {root} is not a folder; give the results folder "
              "(default: results, as the workflow writes it)", file=sys.stderr)
        return 2
    statuses = [inspect(folder) for folder in find_runs(root)]
    if not statuses:
        print(f"a2 status: no run folders (folders holding run.json or run.partial.json) under {root}")
        return 0
    print(table(statuses, root))
    return 0
