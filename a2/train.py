"""``a2 train``: train runs of one task and one agent; write progress.csv, run.json, resume.

    a2 train --task chestpush --agent ddpg --eta 0.75 --tau 0.3 --seed 11 --scale quick --out DIR
    a2 train --task griddoorkey15 --agent dqn --eta 0.75 --tau 0.3 --seeds 11,22,33 --scale paper --out DIR
    a2 train --task griddoorkey15 --agent dqn --run eta=0,seed=11 --run eta=0.75,tau=0.3,seed=11 --scale paper --out DIR

A *batch* is a set of runs of one task and agent trained in lockstep in one process
(``a2.loop``): one stacked network computation per gradient step for all of them. Each
run is still its own experiment with its own folder, and its progress.csv is the same,
byte for byte apart from ``wall_s``, as when it is trained alone. Folders:

    --seed N (default 11)     DIR is the run's folder (a batch of one)
    --seeds 11,22,33          DIR/seed<N>/ for each seed (one --eta/--tau for all)
    --run eta=E,tau=T,seed=N  DIR/eta<E>-tau<T>/seed<N>/ (tau omitted or "none": no AE);
                              repeat --run for each run; variants may differ

The last two are the workflow's layout (results/<scale>/runs/<task>-<agent>/...).

Per run folder: while training, one row per finished epoch goes to
``progress.partial.csv`` and the run's full training state to ``checkpoint.pt`` (both
written atomically after every epoch), its description to ``run.partial.json``.
``run.json`` and then ``progress.csv`` appear (atomic writes) only when every epoch is
done, so a folder holding progress.csv is a finished run and nothing else is; once every
run of the batch has it, the checkpoints are removed (``--keep-checkpoint`` keeps them).
Rerunning the same command after a kill resumes every run from its checkpoint, first
bringing level any runs a SIGKILL left an epoch behind the others; finished runs are
skipped (all finished: exit 0 at once); a folder of a different configuration is an
error (exit 2). Bad flags fail with exit 2 before any work.

Safety: each run folder holds ``train.lock``, locked (``flock``) by the process training
it for as long as it lives, so a second ``a2 train`` on the same folder stops at once
(exit 2, naming the holder); the kernel drops the lock when the holder dies, even by
SIGKILL. A checkpoint that cannot be read stops the command before any training;
``--restart`` moves it (and progress.partial.csv) aside as ``*.broken-<UTC time>.*`` and
trains that run from the start. Ctrl-C exits 130 and SIGTERM (kill, SLURM's scancel)
143, both also for a background job started with SIGINT ignored: the epoch in progress is
lost, and rerunning the same command resumes from the last finished epoch.

progress.csv columns (one row per epoch, N = number of subgoals, i = 0..N-1):
    epoch            epochs completed, 1..E
    env_steps        training env steps so far (tests not counted)
    grad_steps       gradient steps so far
    wall_s           wall-clock seconds of training so far (the only wall-clock column;
                     in a batch, the batch's time)
    test_success     final goal, no demonstrations, deterministic policy, K episodes
    demo_success_i   demonstration-guided ([0..i]) tests: subgoal i achieved at the last step
    ae_rate_i        polyak-averaged S_i after this epoch (Eq. 4); empty (NaN) without --tau
    eps_i            DQN: epsilon; DDPG: random-action probability } the exploration parameters
    sigma_i          DDPG: Gaussian noise std                       } for subgoal i after this
    std_scale_i      SAC: factor on the policy std                  } epoch's AE update
    loss_critic      mean critic (DQN: Q) loss over the epoch's gradient steps
    loss_actor       DDPG / SAC: mean actor loss (SAC: over its delayed steps)
    alpha            SAC: entropy temperature at the end of the epoch
    buffer_size      transitions in the replay buffer
    release_test_success, release_demo_success_i
                     the same tests scored by the 2021 release's rule: the goal held on at least
                     1 (DQN) or 3 (DDPG, SAC; 4 in guided tests) steps of the episode
                     (docs/method.md section 9); run.json's success_rule names the rule AE used
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import math
import os
import platform
import signal
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from a2.files import write_json, write_text, write_torch

WALL_COLUMNS = ("wall_s",)
"""Columns of progress.csv that depend on the wall clock: a run's rows are reproducible
(solo or in any batch) in every other column; run.json lists them under ``wall_columns``."""


class UsageError(Exception):
    """A bad flag or a mismatching output folder: reported before any work, exit 2."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--task", required=True,
                   help="task: griddoorkey15|25|35 (dqn), chestpush, chestpickandplace, blockstack "
                        "(ddpg, sac); toy tasks pointgrid (dqn), pointreach (ddpg, sac)")
    p.add_argument("--agent", required=True, help="dqn (grid tasks) | ddpg | sac (robot tasks)")
    p.add_argument("--eta", type=float, default=0.0,
                   help="share of demonstrated episodes per cycle in [0, 1]; 0 = vanilla (default 0)")
    p.add_argument("--tau", type=float, default=None,
                   help="adaptive-exploration rate tau_S in (0, 1]; omit for no adaptive exploration")
    p.add_argument("--seed", type=int, default=None, help="one run's seed (default 11; paper: 11 22 33 44 55)")
    p.add_argument("--seeds", default=None,
                   help="comma-separated seeds trained as one batch; runs go to DIR/seed<N>/")
    p.add_argument("--run", action="append", default=None, metavar="eta=E,tau=T,seed=N",
                   help="one run of a batch (repeat for each); runs go to DIR/eta<E>-tau<T>/seed<N>/")
    p.add_argument("--scale", required=True,
                   help="budget: paper | early | quick | smoke (required: the workflow's default is paper, "
                        "so a silent default here would train a different budget)")
    p.add_argument("--out", required=True,
                   help="output folder: with --seed the run's own folder; with --seeds DIR/seed<N>/ "
                        "per seed; with --run DIR/eta<E>-tau<T>/seed<N>/ per run")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda (default auto)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--epochs", type=int, default=None,
                   help="override the scale's number of epochs (short trials and tests)")
    p.add_argument("--substeps", type=int, default=None,
                   help="robot tasks: physics steps of 2 ms per env step, 20 (default: 0.04 s) or 100 "
                        "(the 2021 release's 0.2 s); recorded in run.json")
    p.add_argument("--keep-checkpoint", action="store_true",
                   help="keep each run's checkpoint.pt after it has finished")
    p.add_argument("--restart", action="store_true",
                   help="a run whose checkpoint.pt cannot be read: move checkpoint.pt and "
                        "progress.partial.csv aside (*.broken-<UTC time>.*) and train it from the "
                        "start; finished runs are never touched")


# ---------------------------------------------------------------------------- validation


def check_task_agent(task: str, agent: str) -> None:
    """The task exists and the agent can act in it (DQN: discrete; DDPG, SAC: continuous)."""
    from a2.agents import AGENTS, agent_class
    from a2.envs import PAPER_TASKS, TASKS

    if task not in TASKS:
        raise UsageError(f"unknown --task {task!r}; choose one of: {', '.join(PAPER_TASKS)}")
    if agent not in AGENTS:
        raise UsageError(f"unknown --agent {agent!r}; choose one of: {', '.join(AGENTS)}")
    discrete = TASKS[task].discrete
    if agent_class(agent).discrete != discrete:
        fits = [a for a in AGENTS if agent_class(a).discrete == discrete]
        kind = "discrete" if discrete else "continuous"
        raise UsageError(f"--agent {agent} cannot act in {task}, which has {kind} actions; use "
                         + " or ".join(f"--agent {a}" for a in fits)
                         + (" for grid tasks" if discrete else " for robot tasks"))


def validate(args: argparse.Namespace) -> None:
    from a2.config import SCALES

    check_task_agent(args.task, args.agent)
    if args.scale not in SCALES:
        raise UsageError(f"unknown --scale {args.scale!r}; choose one of: {', '.join(SCALES)}")
    if args.device not in ("auto", "cpu", "cuda"):
        raise UsageError(f"unknown --device {args.device!r}; choose auto, cpu or cuda")
    if getattr(args, "epochs", None) is not None and args.epochs < 1:
        raise UsageError(f"--epochs must be at least 1, got {args.epochs}")
    if args.threads < 1:
        raise UsageError(f"--threads must be at least 1, got {args.threads}")
    check_substeps(args)
    chosen = [f for f, v in (("--seed", args.seed), ("--seeds", args.seeds), ("--run", args.run)) if v is not None]
    if len(chosen) > 1:
        raise UsageError(f"{' and '.join(chosen)} cannot be combined; give one run (--seed), "
                         "seeds of one variant (--seeds) or a list of runs (--run)")
    if args.run is not None and (args.eta != 0.0 or args.tau is not None):
        raise UsageError("with --run, give eta and tau inside each --run (eta=E,tau=T,seed=N), "
                         "not as --eta/--tau")


def check_substeps(args: argparse.Namespace) -> None:
    """--substeps: robot tasks only, a whole number >= 1."""
    from a2.envs import TASKS

    n = getattr(args, "substeps", None)
    if n is None:
        return
    if TASKS[args.task].kind != "robot":
        raise UsageError(f"--substeps sets the control period of the robot tasks; {args.task} has none, "
                         "leave it out")
    if n < 1:
        raise UsageError(f"--substeps must be at least 1, got {n} (20: ours, 100: the 2021 release's)")


SEED_MAX = 2**32 - 1


def check_variant(eta: float, tau: float | None, where: str) -> None:
    if not 0.0 <= eta <= 1.0:
        raise UsageError(f"{where}eta must be in [0, 1] (0 = vanilla), got {eta}")
    if tau is not None and not 0.0 < tau <= 1.0:
        raise UsageError(f"{where}tau must be in (0, 1], got {tau}; omit tau to switch adaptive "
                         "exploration off")


def parse_seed(text: Any, where: str) -> int:
    try:
        seed = int(str(text).strip())
    except ValueError:
        raise UsageError(f"{where}seed must be a whole number, got {text!r}") from None
    if not 0 <= seed <= SEED_MAX:
        raise UsageError(f"{where}seed must be in [0, {SEED_MAX}], got {seed}")
    return seed


def run_dirname(eta: float, tau: float | None) -> str:
    """The variant's folder name, ``eta<E>-tau<T>`` (the workflow's layout)."""
    return f"eta{float(eta):g}-tau{'none' if tau is None else format(float(tau), 'g')}"


def parse_run_spec(text: str) -> tuple[float, float | None, int]:
    where = f"--run {text!r}: "
    fields: dict[str, str] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        key, sep, val = part.partition("=")
        if not sep or key.strip() not in ("eta", "tau", "seed") or key.strip() in fields:
            raise UsageError(f"{where}expected eta=E,tau=T,seed=N (each key once; tau optional)")
        fields[key.strip()] = val.strip()
    if "seed" not in fields:
        raise UsageError(f"{where}seed=N is missing")
    try:
        eta = float(fields.get("eta", "0"))
        tau = None if fields.get("tau", "none").lower() == "none" else float(fields["tau"])
    except ValueError:
        raise UsageError(f"{where}eta and tau must be numbers (tau may be none)") from None
    check_variant(eta, tau, where)
    return eta, tau, parse_seed(fields["seed"], where)


def planned_runs(args: argparse.Namespace) -> list[tuple[Any, Path]]:
    """The batch: (RunSpec, run folder) of every run the flags ask for, duplicates refused."""
    from a2.loop import RunSpec

    out = Path(args.out)
    if args.run is not None:
        runs = [(RunSpec(s, e, t), out / run_dirname(e, t) / f"seed{s}")
                for e, t, s in map(parse_run_spec, args.run)]
    else:
        check_variant(args.eta, args.tau, "--")
        if args.seeds is not None:
            seeds = [parse_seed(x, "--seeds: ") for x in args.seeds.split(",") if x.strip()]
            if not seeds:
                raise UsageError("--seeds needs at least one seed, e.g. --seeds 11,22,33")
            runs = [(RunSpec(s, args.eta, args.tau), out / f"seed{s}") for s in seeds]
        else:
            seed = 11 if args.seed is None else parse_seed(args.seed, "--")
            runs = [(RunSpec(seed, args.eta, args.tau), out)]
    dirs = [str(d) for _, d in runs]
    dup = sorted({d for d in dirs if dirs.count(d) > 1})
    if dup:
        raise UsageError(f"the same run is asked for twice: {', '.join(dup)}")
    return runs


def resolve_device(name: str) -> str:
    import torch

    if name == "cuda" and not torch.cuda.is_available():
        raise UsageError("--device cuda asked for, but torch sees no CUDA GPU; use --device cpu or auto")
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return name


def task_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of the task's env that differ from its defaults (``--substeps``)."""
    n = getattr(args, "substeps", None)
    if n is None:
        return {}
    from a2.envs.robot.base import RobotGoalEnv

    return {} if n == RobotGoalEnv.n_substeps else {"n_substeps": int(n)}


def make_env(task: str, **options: Any):
    from a2.envs import make

    return make(task, **options)


# ---------------------------------------------------------------------------- records


def run_loop_config(args: argparse.Namespace, spec):
    from a2.config import loop_config

    over = {} if getattr(args, "epochs", None) is None else {"epochs": int(args.epochs)}
    return loop_config(args.task, args.scale, spec.eta, spec.tau, **over)


def identity(args: argparse.Namespace, spec) -> dict[str, Any]:
    """Everything that defines a run's results (compared on resume); batch-independent."""
    from a2.config import agent_config, get_scale, to_dict
    from a2.envs import task_spec

    scale = get_scale(args.scale)
    # settings added after runs were committed enter only where they differ from their
    # default, so that those runs keep their identity (and resume and are skipped as before)
    later = {"task_options": task_options(args), "success_rule": task_spec(args.task).success_rule}
    later = {k: v for k, v in later.items() if v not in ({}, "last_step")}
    return {
        "task": args.task, "agent": args.agent, "eta": spec.eta, "tau": spec.tau,
        "seed": spec.seed, "scale": args.scale,
        # the scale's own budgets (the run's effective ones are "loop"); the fields that name
        # per-task exceptions stay out, so adding one never changes the identity of older runs
        "scale_budgets": {k: v for k, v in to_dict(scale).items()
                          if k not in ("epochs", "note", "paper_epoch_tasks")},
        "loop": to_dict(run_loop_config(args, spec)),
        "agent_config": to_dict(agent_config(args.agent)),
        **later,
    }


CODE_PATHS = (":/a2", ":/pyproject.toml")
"""What counts as the code of a run: the package and its dependency pins."""


def _git(*args: str) -> str | None:
    """Standard output of ``git args`` in this checkout; None without git or when it fails."""
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


def git_commit() -> str | None:
    out = _git("rev-parse", "HEAD")
    return (out.strip() or None) if out is not None else None


def git_dirty() -> bool | None:
    """Whether the code that trains (``a2/`` of this checkout) differs from its commit: a run
    trained from uncommitted code must not pass for one of ``git_commit``. None without git."""
    out = _git("status", "--porcelain", "--", *CODE_PATHS)
    return None if out is None else bool(out.strip())


def code_digest() -> str:
    """SHA-256 (first 16 hex digits) of the code as it is on disk: every ``*.py`` of the package
    and the ``pyproject.toml`` beside it, by path and content. Two states of uncommitted code at
    the same commit share ``git_commit`` and ``git_dirty`` but not this; it needs no git."""
    root = Path(__file__).resolve().parent
    files = sorted(root.rglob("*.py")) + [p for p in [root.parent / "pyproject.toml"] if p.is_file()]
    h = hashlib.sha256()
    for p in files:
        h.update(p.relative_to(root.parent).as_posix().encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def code_changed_since(commit: Any) -> list[str] | None:
    """Files of the code (CODE_PATHS) in which this checkout, uncommitted and untracked files
    included, differs from ``commit``; None when git cannot tell (no git, a value that is no
    commit hash, a commit this clone does not hold)."""
    if not isinstance(commit, str) or not all(c in "0123456789abcdef" for c in commit) or len(commit) < 7:
        return None
    changed = _git("diff", "--name-only", commit, "--", *CODE_PATHS)
    new = _git("ls-files", "--others", "--exclude-standard", "--full-name", "--", *CODE_PATHS)
    return None if changed is None or new is None else sorted(set(changed.split()) | set(new.split()))


_warned: dict[tuple, Path] = {}
"""Code changes already reported by this process, with the first run folder named."""


def warn_if_code_changed(f: RunFolder, last: dict[str, Any], resumed: int, digest: str | None) -> None:
    """Say so when a run resumes under code that differs from the code that trained its earlier
    epochs (``last``, an entry of code_history; ``digest``: code_digest of this code). Not
    refused: a commit that only adds results or prose changes no number, and code_history
    records every start; but a changed ``a2/`` may change the curve mid-run. A digest recorded
    for the earlier code decides (same digest, same code, whatever the commits); entries from
    before digests were recorded are compared by git. The runs of a batch usually share their
    history: the message is given in full once."""
    commit, dirty, old = last.get("git_commit"), bool(last.get("git_dirty")), last.get("code_digest")
    if old is not None and old == digest:
        return
    changed = code_changed_since(commit)
    if old is None and changed == [] and not dirty:
        return
    key = (str(commit), dirty, str(old), tuple(changed or ()))
    if key in _warned:
        print(f"a2 train: warning: {f.path} too (same code change as {_warned[key]})", file=sys.stderr,
              flush=True)
        return
    _warned[key] = f.path
    print(f"a2 train: warning: {f.path} was trained up to epoch {resumed} by commit "
          f"{str(commit)[:12]}; the code resuming it {_how_code_differs(commit, dirty, old, changed)}. "
          "Its later epochs come from other code (run.json's code_history lists both); resume with "
          "the earlier code to keep one code base per run.", file=sys.stderr, flush=True)


def _how_code_differs(commit: Any, dirty: bool, old: str | None, changed: list[str] | None) -> str:
    """The clause of warn_if_code_changed's message that says what is known of the change."""
    if changed:
        return f"differs in {', '.join(changed)}"
    if old is not None:
        had = ", and that code had uncommitted changes" if dirty else ""
        return f"differs (its code digest {old} is not this code's{had})"
    if dirty:
        return "may differ (that code had uncommitted changes)"
    if not isinstance(commit, str):
        return "cannot be compared (no commit was recorded for it)"
    return "cannot be compared (git is missing here or this clone does not hold that commit)"


def versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {"python": platform.python_version()}
    for pkg in ("a2", "torch", "numpy", "gymnasium", "minigrid", "pybullet"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, in MB (Linux reports KiB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def fmt(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


def rows_to_csv(rows: list[dict[str, Any]]) -> str:
    """The rows as CSV; its columns: every row's, in order of first appearance (a run resumed
    from a checkpoint written by older code has early rows without the newer columns, which
    stay empty there)."""
    buf = io.StringIO()
    if rows:
        w = csv.writer(buf, lineterminator="\n")
        cols = list(dict.fromkeys(c for r in rows for c in r))
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(c, float("nan"))) for c in cols])
    return buf.getvalue()


# ---------------------------------------------------------------------------- folders

LOCK_NAME = "train.lock"
"""File in each run folder that the training process holds an exclusive ``flock`` on."""


class BrokenCheckpoint(UsageError):
    """checkpoint.pt exists but cannot be read back (empty, truncated, corrupted)."""


def read_holder(lock: Path) -> str:
    """Who holds a lock file, in words, from what the holder wrote into it."""
    try:
        info = json.loads(Path(lock).read_text())
        return (f"pid {info['pid']} on {info['host']}, since {info['started']}, "
                f"running: {info['command']}")
    except (OSError, ValueError, KeyError, TypeError):
        return "a process that has not written its details yet"


def take_lock(fd: int, patience: float = 1.0) -> bool:
    """Lock ``fd`` exclusively, retrying for ``patience`` seconds: ``a2 status`` takes a shared
    lock for an instant to see whether a run is alive, which must not make a start fail."""
    import fcntl

    deadline = time.monotonic() + patience
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.05)


def acquire_lock(folder: Path) -> int:
    """Lock ``folder`` for this process (its open descriptor); UsageError naming the holder.

    ``flock`` locks belong to the open file and vanish when the process dies, so no kill
    can leave a stale lock; the file itself is left in place (deleting it would race)."""
    lock = Path(folder) / LOCK_NAME
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise UsageError(f"cannot create the lock file {lock} ({err.strerror}); choose an --out "
                         "folder you can write to") from None
    if not take_lock(fd):
        os.close(fd)
        raise UsageError(f"{folder} is being trained by another process ({read_holder(lock)}); "
                         "wait for it to finish, or stop it and rerun this command to resume") from None
    me = {"pid": os.getpid(), "host": platform.node(), "command": " ".join(sys.argv),
          "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    os.ftruncate(fd, 0)
    os.pwrite(fd, (json.dumps(me) + "\n").encode(), 0)
    return fd


def utc_stamp() -> str:
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())


class RunFolder:
    """The files of one run: progress (partial / final), checkpoint, run.json, lock."""

    def __init__(self, spec, path: Path, ident: dict[str, Any]) -> None:
        self.spec, self.path, self.ident = spec, Path(path), ident
        self.progress = self.path / "progress.csv"
        self.partial = self.path / "progress.partial.csv"
        self.ckpt = self.path / "checkpoint.pt"
        self.runjson = self.path / "run.json"
        self.partial_json = self.path / "run.partial.json"
        """The run's description while it trains; ``finish`` writes it, completed, as run.json
        and deletes it."""

    @property
    def info_file(self) -> Path:
        """run.json of a finished run, else run.partial.json."""
        return self.runjson if self.runjson.exists() else self.partial_json

    def check_identity(self) -> None:
        """Refuse a folder that holds another configuration's run."""
        if not self.info_file.exists():
            return
        try:
            old = json.loads(self.info_file.read_text()).get("identity")
        except (OSError, ValueError, AttributeError):
            old = None
        if old is not None and old != self.ident:
            diff = []
            for k in sorted(set(old) | set(self.ident)):
                a, b = old.get(k), self.ident.get(k)
                if isinstance(a, dict) and isinstance(b, dict):
                    diff += [f"{k}.{f}" for f in sorted(set(a) | set(b)) if a.get(f) != b.get(f)]
                elif a != b:
                    diff.append(k)
            raise UsageError(f"{self.path} holds a run of a different configuration (differs in: "
                             f"{', '.join(diff)}); use another --out or delete the folder")

    def finished(self) -> bool:
        return self.progress.exists()

    def load_checkpoint(self) -> dict[str, Any] | None:
        """The run's trainer state, None without a checkpoint; BrokenCheckpoint if unreadable."""
        if not self.ckpt.exists():
            return None
        import torch

        try:
            state = torch.load(self.ckpt, map_location="cpu", weights_only=False)
            ok = isinstance(state, dict) and isinstance(state.get("trainer"), dict) \
                and "epoch" in state["trainer"]
            why = "" if ok else "it does not hold a training state"
        except Exception as err:  # torch raises many types for bad files; all mean the same here
            why = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else 'no details'}"
        if why:
            raise BrokenCheckpoint(f"{self.ckpt} cannot be read ({why})")
        if state.get("identity") != self.ident:
            raise UsageError(f"{self.ckpt} was written by a different configuration; use another "
                             "--out or delete the folder")
        return state["trainer"]

    def move_aside(self, stamp: str) -> list[Path]:
        """Rename the resume files to ``*.broken-<stamp>.*``; the finished progress.csv is never moved."""
        moved = []
        for src, stem, ext in ((self.ckpt, "checkpoint", ".pt"), (self.partial, "progress.partial", ".csv")):
            if src.exists():
                dst = src.with_name(f"{stem}.broken-{stamp}{ext}")
                os.replace(src, dst)
                moved.append(dst)
        return moved


def prepare_folders(args: argparse.Namespace, folders: list[RunFolder]) -> None:
    """--out and every run folder exist and are writable (created here), before any work."""
    from a2.cli import folder_problem

    problem = folder_problem(Path(args.out))
    for f in folders:
        if problem is None and f.path != Path(args.out):
            problem = folder_problem(f.path, "run folder")
    if problem is not None:
        raise UsageError(problem)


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


# ---------------------------------------------------------------------------- run


@dataclass
class Session:
    """What ``run`` needs to release and to report, whatever way the command ends."""

    locks: list[int] = field(default_factory=list)
    runs: int = 0
    saved_epoch: int | None = None
    """Epoch every run's checkpoint stands at; None until training has begun."""
    epochs: int = 0

    def interrupted(self, signum: int = signal.SIGINT) -> str:
        how = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
        if self.saved_epoch is None:
            return (f"a2 train: interrupted ({how}) before training began; nothing was trained. "
                    "Rerun the same command to start.")
        if self.saved_epoch >= self.epochs:
            return (f"a2 train: interrupted ({how}) after the last epoch was saved; rerun the same "
                    "command to write progress.csv (nothing is trained again).")
        return (f"a2 train: interrupted ({how}); the epoch in progress ({self.saved_epoch + 1}/"
                f"{self.epochs}) is lost. Rerun the same command to resume the {self.runs} run(s) "
                f"from their last finished epoch ({self.saved_epoch}), kept in checkpoint.pt.")

    def release(self) -> None:
        for fd in self.locks:
            os.close(fd)  # closing the descriptor drops the flock
        self.locks.clear()


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
"""Signals that stop a training cleanly: Ctrl-C, and SIGTERM (``kill``, SLURM's scancel and
time limit). Both are caught even where the shell started the command with SIGINT ignored
(``cmd &`` in a script), so ``kill -INT`` stops a background run too."""


class Stopped(KeyboardInterrupt):
    """Raised by the stop-signal handler; carries the signal's name for the message."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)


def _raise_stopped(signum: int, frame: object) -> None:
    raise Stopped(signum)


@contextmanager
def stop_signals_raise() -> Iterator[None]:
    """For the command's lifetime: a stop signal raises ``Stopped`` (restored afterwards)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise_stopped) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def run(args: argparse.Namespace) -> int:
    session = Session()
    try:
        with stop_signals_raise():
            return _run(args, session)
    except UsageError as e:
        print(f"a2 train: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        signum = e.signum if isinstance(e, Stopped) else int(signal.SIGINT)
        print(session.interrupted(signum), file=sys.stderr, flush=True)
        return 128 + signum
    finally:
        session.release()


@contextmanager
def stop_deferred(raise_after: bool = True) -> Iterator[None]:
    """Hold a stop signal (``STOP_SIGNALS``) until the block is done, so every run of a batch
    saves the same epoch; then raise it (``raise_after``) or drop it (the block was the
    command's last work)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: caught.append(signum)) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)
    if caught and raise_after:
        raise Stopped(caught[0])


def plan(args: argparse.Namespace, session: Session) -> list[RunFolder]:
    """Every check that needs no training: flags, folders, locks; the runs still to train."""
    validate(args)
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


def _run(args: argparse.Namespace, session: Session) -> int:
    import torch

    from a2.loop import flush_denormals

    flush_denormals()  # before any tensor work: torch's worker threads copy the mode when they start
    todo = plan(args, session)
    if not todo:
        return 0
    torch.set_num_threads(int(args.threads))
    states = load_states(todo, args.restart)
    device = resolve_device(args.device)
    session.runs = len(todo)
    catch_up(args, todo, states, device, session)
    done = epoch_of(states[0])
    trainer, loop_cfg = build_trainer(args, todo, device)
    resume(trainer, todo, states, done, loop_cfg)
    del states  # the trainer holds its own copies; these would double the memory of a resumed batch
    start_folders(args, trainer, todo, loop_cfg, device, done, session)
    train_batch(trainer, todo, loop_cfg, session)
    with stop_deferred(raise_after=False):  # all runs finish together; nothing is left to lose
        finish(args, trainer, todo)
        for run_ in trainer.runs:
            run_.env.close()
    return 0


def start_folders(args, trainer, todo: list[RunFolder], loop_cfg, device: str, done: int,
                  session: Session) -> None:
    """Describe each run in run.partial.json and write its rows so far, before training on."""
    session.epochs, session.saved_epoch = loop_cfg.epochs, done
    here = code_state()  # one batch, one state of the code: read it once, not once per run
    for r, f in enumerate(todo):
        write_json(f.partial_json, run_info(args, f, trainer, loop_cfg, device, done, todo, here))
        write_text(f.partial, rows_to_csv(trainer.runs[r].rows))


def catch_up(args, todo: list[RunFolder], states: list[dict[str, Any] | None], device: str,
             session: Session) -> None:
    """Bring the runs of a batch to one epoch before they train together (``states`` updated).

    A kill that no signal handler sees (SIGKILL, the OOM killer, a scheduler's hard limit)
    can land between two runs' checkpoints, and a batch may also be re-formed from runs that
    were trained apart. The runs furthest behind then train first, as a batch of their own,
    up to the next epoch some run stands at, until all are level. This is exact: a run's
    rows do not depend on the batch it is trained in (wall_s aside)."""
    while len({epoch_of(s) for s in states}) > 1:
        low = min(epoch_of(s) for s in states)
        target = min(epoch_of(s) for s in states if epoch_of(s) > low)
        behind = [i for i, s in enumerate(states) if epoch_of(s) == low]
        group = [todo[i] for i in behind]
        print(f"a2 train: {len(group)} of the {len(todo)} run(s) stand at epoch {low}, the others "
              f"further on; training those to epoch {target} first", flush=True)
        trainer, loop_cfg = build_trainer(args, group, device)
        resume(trainer, group, [states[i] for i in behind], low, loop_cfg)
        start_folders(args, trainer, group, loop_cfg, device, low, session)
        train_batch(trainer, group, loop_cfg, session, until=target)
        for run_ in trainer.runs:
            run_.env.close()
        del trainer
        for i in behind:
            states[i] = todo[i].load_checkpoint()


def finish(args: argparse.Namespace, trainer, todo: list[RunFolder]) -> None:
    """Record the end in run.json, then make progress.csv appear (atomic rename), run by run;
    checkpoints go only once every run has its progress.csv, so a kill in between leaves each
    run either finished or resumable."""
    peak = peak_rss_mb()
    for r, f in enumerate(todo):
        info = json.loads(f.partial_json.read_text())
        info["finished"] = {"wall_s": trainer.runs[r].wall_s, "peak_rss_mb_process": peak,
                            "peak_rss_mb_per_run": peak / len(todo)}
        write_json(f.runjson, info)
        f.partial_json.unlink()
        os.replace(f.partial, f.progress)
    if not args.keep_checkpoint:
        for f in todo:
            f.ckpt.unlink(missing_ok=True)


def build_trainer(args: argparse.Namespace, todo: list[RunFolder], device: str):
    from a2.config import agent_config
    from a2.loop import Trainer

    loop_cfg = run_loop_config(args, todo[0].spec)
    from a2.envs import task_spec

    envs = [make_env(args.task, **task_options(args)) for _ in todo]
    trainer = Trainer(envs, args.agent, agent_config(args.agent), loop_cfg, [f.spec for f in todo], device,
                      success_rule=task_spec(args.task).success_rule)
    return trainer, loop_cfg


def resume(trainer, todo: list[RunFolder], states: list[dict[str, Any] | None], done: int, loop_cfg) -> None:
    """Load the checkpoints read by ``load_states`` into the batch's trainer."""
    for r, s in enumerate(states):
        if s is not None:
            trainer.load_run_state(r, s)
    if done:
        print(f"a2 train: resuming {len(todo)} run(s) after epoch {done}/{loop_cfg.epochs}", flush=True)


def code_state() -> dict[str, Any]:
    """The code that trains now: its commit, whether it differs from it, and its digest."""
    return {"git_commit": git_commit(), "git_dirty": git_dirty(), "code_digest": code_digest()}


def run_info(args, f: RunFolder, trainer, loop_cfg, device: str, resumed: int, todo,
             here: dict[str, Any]) -> dict[str, Any]:
    """run.json of run ``f`` (``here``: the ``code_state`` of this start)."""
    import numpy as np

    from a2.config import agent_config, get_scale, to_dict

    u = trainer.runs[0].u
    cfg = run_loop_config(args, f.spec)
    return {
        "identity": f.ident,
        "task": args.task, "agent": args.agent, "eta": f.spec.eta, "tau": f.spec.tau, "seed": f.spec.seed,
        "adaptive_exploration": f.spec.tau is not None,
        "scale": args.scale, "scale_note": get_scale(args.scale).note, "epochs": cfg.epochs,
        "demo_episodes_per_cycle": cfg.n_demo_episodes(),
        "loop": to_dict(cfg), "agent_config": to_dict(agent_config(args.agent)),
        "env": {"n_subgoals": int(u.n_subgoals), "distance_threshold": float(u.distance_threshold),
                "max_episode_steps": int(u.max_episode_steps),
                "obs_dim": int(np.prod(u.observation_space["observation"].shape)),
                "goal_dim": int(np.prod(u.observation_space["desired_goal"].shape)),
                "action_space": repr(trainer.runs[0].env.action_space),
                **({"n_substeps": int(u.n_substeps), "control_period_s": float(u.control_period)}
                   if hasattr(u, "control_period") else {})},
        "success_rule": trainer.success_rule,
        "device": device, "threads": int(args.threads),
        "batch": {"size": len(todo), "runs": [str(x.path) for x in todo]},
        "versions": versions(), "git_commit": here["git_commit"], "git_dirty": here["git_dirty"],
        "code_digest": here["code_digest"],
        "command": sys.argv, "host": platform.node(),
        "wall_columns": list(WALL_COLUMNS), "resumed_from_epoch": resumed,
        "code_history": code_history(f, resumed, here),
    }


def code_history(f: RunFolder, resumed: int, here: dict[str, Any]) -> list[dict[str, Any]]:
    """Which code trained which epochs: ``[{"from_epoch": e, "git_commit": c, "git_dirty": d,
    "code_digest": h}, ...]`` (entries written before code_digest was recorded lack it).

    A run resumed across sessions may be trained on by several commits; the numbers must
    not change between them, but a reader should be able to see that they did. The entries
    of the folder's earlier description are kept (a description written before this field
    existed gives its one start), and this start (``here``) is added when its code is new."""
    history: list[dict[str, Any]] = []
    if resumed and f.info_file.exists():
        try:
            old = json.loads(f.info_file.read_text())
            history = old.get("code_history") or [
                {"from_epoch": int(old.get("resumed_from_epoch", 0)), "git_commit": old.get("git_commit")}]
        except (OSError, ValueError, AttributeError, TypeError):
            history = []
    history = [h for h in history if isinstance(h, dict) and int(h.get("from_epoch", 0)) < resumed]
    if not history or any(history[-1].get(k) != v for k, v in here.items()):
        if history:
            warn_if_code_changed(f, history[-1], resumed, here.get("code_digest"))
        history.append({"from_epoch": resumed, **here})
    return history


def duration(seconds: float) -> str:
    """Seconds in the unit a person reads best: s, min or h."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"


class CycleReporter:
    """The ``on_cycle`` callback: inside an epoch, at most one progress line per ``every`` seconds.

    Paper-scale epochs take many minutes, so without it a log shows nothing for a long
    time; one line a minute keeps the logs small."""

    def __init__(self, epochs: int, cycles: int, episodes_per_cycle: int, runs: int,
                 clock: Callable[[], float] = time.perf_counter, every: float = 60.0,
                 say: Callable[[str], None] = lambda line: print(line, flush=True)) -> None:
        self.E, self.C, self.J, self.R = epochs, cycles, episodes_per_cycle, runs
        self.clock, self.every, self.say = clock, every, say
        self.last_note = clock()
        self.epoch = 0  # epochs finished before the one in progress
        self.t_epoch = self.last_note
        self.epoch_seconds: list[float] = []

    def start_epoch(self, finished: int) -> None:
        self.epoch, self.t_epoch = finished, self.clock()

    def end_epoch(self) -> None:
        self.epoch_seconds.append(self.clock() - self.t_epoch)

    def line(self, k: int, now: float) -> str:
        spent = max(now - self.t_epoch, 1e-9)
        per_cycle = spent / k
        epoch_left = per_cycle * (self.C - k)
        # a whole epoch also pays its tests: use measured epochs once there are some
        per_epoch = (sum(self.epoch_seconds) / len(self.epoch_seconds)) if self.epoch_seconds else per_cycle * self.C
        run_left = epoch_left + per_epoch * (self.E - self.epoch - 1)
        return (f"  epoch {self.epoch + 1}/{self.E}: cycle {k}/{self.C}, "
                f"{self.R * self.J * k / spent:.1f} episodes/s ({self.R} run(s)); "
                f"epoch ends in ~{duration(epoch_left)}, run(s) in ~{duration(run_left)}")

    def __call__(self, k: int) -> None:
        now = self.clock()
        if now - self.last_note >= self.every and k < self.C:
            self.last_note = now
            self.say(self.line(k, now))


def train_batch(trainer, todo: list[RunFolder], loop_cfg, session: Session | None = None,
                until: int | None = None) -> None:
    """Epoch after epoch (to the last, or to epoch ``until``): train, then checkpoint and
    extend progress of every run."""
    E, C = loop_cfg.epochs, loop_cfg.cycles
    t_start, done_at_start = time.perf_counter(), trainer.epoch
    report = CycleReporter(E, C, loop_cfg.episodes_per_cycle, len(todo))
    while not trainer.done() and (until is None or trainer.epoch < until):
        report.start_epoch(trainer.epoch)
        rows = trainer.run_epoch(report)
        report.end_epoch()
        with stop_deferred():  # a batch's checkpoints must all stand at the same epoch
            for r, f in enumerate(todo):
                write_torch(f.ckpt, {"identity": f.ident, "trainer": trainer.run_state(r)})
                write_text(f.partial, rows_to_csv(trainer.runs[r].rows))
            if session is not None:
                session.saved_epoch = trainer.epoch
        per_epoch = (time.perf_counter() - t_start) / (trainer.epoch - done_at_start)
        left = per_epoch * (E - trainer.epoch)
        succ = " ".join(f"{row['test_success']:.2f}" for row in rows)
        print(f"epoch {trainer.epoch}/{E} test_success=[{succ}] env_steps={rows[0]['env_steps']} "
              f"{per_epoch:.1f}s/epoch, ETA {left / 60:.1f} min", flush=True)
