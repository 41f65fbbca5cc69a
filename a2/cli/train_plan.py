"""What ``a2 train`` settles before it trains: the batch and where each of its runs resumes.

``plan`` makes every check that needs no training (flags, device, folders, locks) and
returns the runs still to train; ``load_states`` reads all their checkpoints before any
training; ``lagging_runs`` says which runs a kill left behind the others, so that
``a2.cli.train.catch_up`` brings them level first. Nothing here trains.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, NamedTuple

from a2.cli.records import identity
from a2.cli.signals import Session
from a2.cli.train_args import planned_runs, validate
from a2.errors import UsageError
from a2.runs.folder import BrokenCheckpoint, RunFolder, acquire_lock, utc_stamp


def resolve_device(name: str) -> str:
    """The torch device of ``--device`` (auto: the GPU where torch sees one)."""
    import torch

    if name == "cuda" and not torch.cuda.is_available():
        raise UsageError("--device cuda asked for, but torch sees no CUDA GPU; use --device cpu or auto")
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return name


def prepare_folders(args: argparse.Namespace, folders: list[RunFolder]) -> None:
    """--out and every run folder exist and are writable (created here), before any work."""
    from a2.files import folder_problem

    problem = folder_problem(Path(args.out))
    for f in folders:
        if problem is None and f.path != Path(args.out):
            problem = folder_problem(f.path, "run folder")
    if problem is not None:
        raise UsageError(problem)


def plan(args: argparse.Namespace, session: Session) -> list[RunFolder]:
    """Every check that needs no training: flags, folders, locks; the runs still to train."""
    validate(args)
    resolve_device(args.device)  # a refused device leaves no folder behind
    folders = [RunFolder(spec, path, identity(args, spec)) for spec, path in planned_runs(args)]
    for f in folders:
        f.check_identity()
    prepare_folders(args, [f for f in folders if not f.finished()])
    for f in folders:
        if not f.finished():
            session.locks.append(acquire_lock(f.path))
    for f in folders:  # checked after locking: another process may have just finished it
        if f.finished():
            print(f"a2 train: {f.path} is already finished ({f.progress.name} exists); nothing to do")
    return [f for f in folders if not f.finished()]


def load_states(todo: list[RunFolder], restart: bool) -> list[dict[str, Any] | None]:
    """Every run's checkpoint, all read before any training; broken ones refused or (--restart) moved."""
    states, broken = [], []
    stamp = utc_stamp()
    for f in todo:
        try:
            states.append(f.load_checkpoint())
        except BrokenCheckpoint as err:
            if not restart:
                broken.append(str(err))
                states.append(None)
                continue
            moved = f.move_aside(stamp)
            print(f"a2 train: {err}; moved aside as {', '.join(m.name for m in moved)}; "
                  f"{f.path} starts again from epoch 0", flush=True)
            states.append(None)
    if broken:
        raise UsageError("; ".join(broken) + ". Rerun the same command with --restart to move the broken "
                         "checkpoint.pt and progress.partial.csv aside (checkpoint.broken-<UTC time>.pt) "
                         "and train those runs again from the start (finished runs are not touched)")
    return states


def epoch_of(state: dict[str, Any] | None) -> int:
    """The epoch a run's checkpoint stands at (0 without one)."""
    return 0 if state is None else int(state["epoch"])


class Lagging(NamedTuple):
    """The runs furthest behind in a batch, and the epoch they are to train to first."""

    epoch: int
    """Where they stand."""
    target: int
    """The next epoch some other run stands at."""
    runs: list[int]
    """Their indices in the batch."""


def lagging_runs(states: list[dict[str, Any] | None]) -> Lagging | None:
    """The runs furthest behind and how far to train them; None once every run stands level."""
    if len({epoch_of(s) for s in states}) <= 1:
        return None
    low = min(epoch_of(s) for s in states)
    target = min(epoch_of(s) for s in states if epoch_of(s) > low)
    return Lagging(low, target, [i for i, s in enumerate(states) if epoch_of(s) == low])
