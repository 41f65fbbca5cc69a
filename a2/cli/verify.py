"""``a2 verify RUN [--epochs N]``: re-train the first N epochs of a finished run from its
run.json, in a temporary folder, and compare them with its progress.csv.

    a2 verify results/paper/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11            # epoch 1
    a2 verify results/early/runs/chestpush-ddpg/eta0.75-taunone/seed11 --epochs 2

The retraining is ``a2 train`` itself, run as a child process with the run's task, agent,
scale, variant, seed, epochs and control period, stopped after epoch N (``--stop-after``), and
with the numerics the run recorded (``a2.numerics.environment_for``): a run made under the
pinned numerics is retrained under them, one made before they existed under the native paths
and whatever kernel variables it recorded. Every column but ``wall_s`` is compared as written.

Prints "reproduced" and exits 0 when all N rows agree; otherwise the first epoch and column
that differ, with both values, and exits 1. Exit 2: not a finished run, or the retraining
failed. Warnings (stderr) say when the code commit, the code's digest, the run's settings
or the numerics differ from today's, or the CPU is another: each a reason a difference may
be expected. The retraining's own epoch lines are passed on to stderr as progress.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from a2 import numerics
from a2.errors import UsageError
from a2.runs.folder import read_info
from a2.runs.identity import stale_fields
from a2.runs.key import RunKey
from a2.runs.layout import PROGRESS, PROGRESS_PARTIAL, RUN_JSON, seed_dirname
from a2.runs.progress import first_difference, read_rows


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("run", metavar="RUN", help="a finished run's folder (it holds run.json and progress.csv)")
    p.add_argument("--epochs", type=int, default=1, help="how many of its first epochs to re-train (default 1)")
    p.add_argument("--keep", metavar="DIR", default=None,
                   help="re-train into DIR (new or empty) and keep it, instead of a temporary folder")


def read_run(folder: Path, epochs: int) -> tuple[dict[str, Any], list[dict[str, str]]]:
    """The run's description and rows, checked before any work."""
    if epochs < 1:
        raise UsageError(f"--epochs must be at least 1, got {epochs}")
    if not (folder / RUN_JSON).is_file() or not (folder / PROGRESS).is_file():
        raise UsageError(f"{folder} is not a finished run (it needs {RUN_JSON} and {PROGRESS}); give a run "
                         "folder such as results/paper/runs/griddoorkey15-dqn/eta0.75-tau0.3/seed11")
    info, why = read_info(folder)
    if info is None:
        raise UsageError(f"{folder}: {why}")
    rows = read_rows(folder / PROGRESS)
    if epochs > len(rows):
        raise UsageError(f"{folder} has {len(rows)} epochs; --epochs {epochs} asks for more")
    return info, rows


def train_argv(info: dict[str, Any], out: Path, epochs: int) -> list[str]:
    """The ``a2 train`` command that re-trains the run's first ``epochs`` epochs into ``out``."""
    try:
        run = RunKey.from_info(info).flag()
        argv = [sys.executable, "-m", "a2", "train", "--task", str(info["task"]), "--agent", str(info["agent"]),
                "--scale", str(info["scale"]), "--epochs", str(int(info["epochs"])), "--run", run,
                "--threads", str(int(info.get("threads", 1))), "--device", "cpu",
                "--out", str(out), "--stop-after", str(epochs)]
    except (KeyError, TypeError, ValueError) as err:
        raise UsageError(f"run.json lacks what a retraining needs ({err}); it was written by an older a2") from None
    substeps = (info.get("env") or {}).get("n_substeps")
    return argv + (["--substeps", str(int(substeps))] if substeps is not None else [])


def warnings_for(info: dict[str, Any], wanted: dict[str, Any]) -> list[str]:
    """Why a difference may be expected: what of the run's record is not today's."""
    from a2.runs.provenance import code_state, cpu_description

    here, cpu, out = code_state(), cpu_description(), []
    if "numerics" not in info:
        out.append("the run recorded no numerics (it was trained before a2 pinned them), so it is re-trained "
                   "on the native paths, which depend on the CPU: expect it to reproduce only on a machine "
                   "like the one that made it")
    elif wanted.get("settings") != numerics.settings():
        out.append(f"its numerics {wanted.get('settings')} are not today's default {numerics.settings()}")
    if info.get("git_commit") != here["git_commit"]:
        out.append(f"it was trained by commit {str(info.get('git_commit'))[:12]}, this code is "
                   f"{str(here['git_commit'])[:12]}")
    elif info.get("code_digest") and info.get("code_digest") != here["code_digest"]:
        out.append("its code digest differs from this code's (uncommitted changes on one side)")
    stale = stale_fields(info)
    if stale:
        out.append(f"its settings differ from what today's code gives the same flags: {', '.join(stale)}")
    was = info.get("cpu") if isinstance(info.get("cpu"), dict) else {}
    if was.get("model") != cpu["model"]:
        out.append(f"it was trained on {was.get('model', 'an unrecorded CPU')}, this is {cpu['model']}")
    return out


def retrain(info: dict[str, Any], out: Path, epochs: int) -> Path:
    """Run the retraining, passing its epoch lines on as progress; the retrained run's folder."""
    argv = train_argv(info, out, epochs)
    env = numerics.environment_for(numerics.recorded(info))
    log = out / "verify-train.log"
    out.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as fh, subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                                text=True) as proc:
        for line in proc.stdout:
            fh.write(line)
            if line.startswith("epoch "):
                print(f"a2 verify: {line.rstrip()}", file=sys.stderr, flush=True)
    if proc.returncode != 0:
        tail = "".join(log.read_text().splitlines(keepends=True)[-15:])
        raise RuntimeError(f"the retraining failed (exit {proc.returncode}); its last lines:\n{tail}")
    key = RunKey.from_info(info)
    return out / key.variant_dirname / seed_dirname(key.seed)  # a2 train --run's folder below --out


def run(args: argparse.Namespace) -> int:
    folder = Path(args.run)
    try:
        info, rows = read_run(folder, args.epochs)
        if args.keep and Path(args.keep).exists() and any(Path(args.keep).iterdir()):
            raise UsageError(f"--keep {args.keep} is not empty; give a new or empty folder")
        for w in warnings_for(info, numerics.recorded(info)):
            print(f"a2 verify: warning: {w}", file=sys.stderr, flush=True)
        print(f"a2 verify: re-training epoch{'s 1-' if args.epochs > 1 else ' '}{args.epochs} of {folder}",
              file=sys.stderr, flush=True)
        with tempfile.TemporaryDirectory(prefix="a2-verify-") as tmp:
            new = retrain(info, Path(args.keep or tmp), args.epochs)
            done = new / PROGRESS if (new / PROGRESS).exists() else new / PROGRESS_PARTIAL  # all epochs: finished
            diff = first_difference(rows, read_rows(done), args.epochs)
    except UsageError as err:
        print(f"a2 verify: error: {err}", file=sys.stderr)
        return 2
    except RuntimeError as err:
        print(f"a2 verify: {err}", file=sys.stderr)
        return 2
    if diff is None:
        print("reproduced")
        return 0
    print(f"a2 verify: {folder} differs: {diff}", file=sys.stderr)
    return 1
