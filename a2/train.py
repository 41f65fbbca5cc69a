"""``a2 train``: train runs of one task and one agent; write progress.csv, run.json, resume.

    a2 train --task chestpush --agent ddpg --eta 0.75 --tau 0.3 --seed 11 --scale quick --out DIR
    a2 train --task griddoorkey15 --agent dqn --eta 0.75 --tau 0.3 --seeds 11,22,33 --scale paper --out DIR
    a2 train --task griddoorkey15 --agent dqn --run eta=0,seed=11 --run eta=0.75,tau=0.3,seed=11 --out DIR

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
written atomically after every epoch). ``progress.csv`` appears (atomic rename) only
when every epoch is done, and the checkpoint is then removed (``--keep-checkpoint``
keeps it). Rerunning the same command after a kill resumes every run from its
checkpoint; finished runs are skipped (all finished: exit 0 at once); a folder of a
different configuration is an error (exit 2). Bad flags fail with exit 2 before any work.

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
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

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
    p.add_argument("--scale", default="quick", help="budget: paper | quick | smoke (default quick)")
    p.add_argument("--out", required=True, help="output folder (see the batch layouts above)")
    p.add_argument("--device", default="auto", help="auto | cpu | cuda (default auto)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--epochs", type=int, default=None,
                   help="override the scale's number of epochs (short trials and tests)")
    p.add_argument("--keep-checkpoint", action="store_true",
                   help="keep each run's checkpoint.pt after it has finished")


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
    chosen = [f for f, v in (("--seed", args.seed), ("--seeds", args.seeds), ("--run", args.run)) if v is not None]
    if len(chosen) > 1:
        raise UsageError(f"{' and '.join(chosen)} cannot be combined; give one run (--seed), "
                         "seeds of one variant (--seeds) or a list of runs (--run)")
    if args.run is not None and (args.eta != 0.0 or args.tau is not None):
        raise UsageError("with --run, give eta and tau inside each --run (eta=E,tau=T,seed=N), "
                         "not as --eta/--tau")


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


def make_env(task: str):
    from a2.envs import make

    return make(task)


# ---------------------------------------------------------------------------- records


def run_loop_config(args: argparse.Namespace, spec):
    from a2.config import loop_config

    over = {} if getattr(args, "epochs", None) is None else {"epochs": int(args.epochs)}
    return loop_config(args.task, args.scale, spec.eta, spec.tau, **over)


def identity(args: argparse.Namespace, spec) -> dict[str, Any]:
    """Everything that defines a run's results (compared on resume); batch-independent."""
    from a2.config import agent_config, get_scale, to_dict

    scale = get_scale(args.scale)
    return {
        "task": args.task, "agent": args.agent, "eta": spec.eta, "tau": spec.tau,
        "seed": spec.seed, "scale": args.scale,
        "scale_budgets": {k: v for k, v in to_dict(scale).items() if k not in ("epochs", "note")},
        "loop": to_dict(run_loop_config(args, spec)),
        "agent_config": to_dict(agent_config(args.agent)),
    }


def git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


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
    buf = io.StringIO()
    if rows:
        w = csv.writer(buf, lineterminator="\n")
        cols = list(rows[0])
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(c, float("nan"))) for c in cols])
    return buf.getvalue()


# ---------------------------------------------------------------------------- run


class RunFolder:
    """The files of one run: progress (partial / final), checkpoint, run.json."""

    def __init__(self, spec, path: Path, ident: dict[str, Any]) -> None:
        self.spec, self.path, self.ident = spec, Path(path), ident
        self.progress = self.path / "progress.csv"
        self.partial = self.path / "progress.partial.csv"
        self.ckpt = self.path / "checkpoint.pt"
        self.runjson = self.path / "run.json"

    def check_identity(self) -> None:
        """Refuse a folder that holds another configuration's run."""
        if not self.runjson.exists():
            return
        try:
            old = json.loads(self.runjson.read_text()).get("identity")
        except (OSError, ValueError):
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
        if not self.ckpt.exists():
            return None
        import torch

        state = torch.load(self.ckpt, map_location="cpu", weights_only=False)
        if state.get("identity") != self.ident:
            raise UsageError(f"{self.ckpt} was written by a different configuration; use another "
                             "--out or delete the folder")
        return state["trainer"]


def run(args: argparse.Namespace) -> int:
    try:
        return _run(args)
    except UsageError as e:
        print(f"a2 train: error: {e}", file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    validate(args)
    folders = [RunFolder(spec, path, identity(args, spec)) for spec, path in planned_runs(args)]
    for f in folders:
        f.check_identity()
    for f in folders:
        if f.finished():
            print(f"a2 train: {f.path} is already finished ({f.progress.name} exists); nothing to do")
    todo = [f for f in folders if not f.finished()]
    if not todo:
        return 0

    import torch

    torch.set_num_threads(int(args.threads))
    device = resolve_device(args.device)
    trainer, loop_cfg = build_trainer(args, todo, device)
    resumed = resume(trainer, todo, loop_cfg)
    for r, f in enumerate(todo):
        f.path.mkdir(parents=True, exist_ok=True)
        write_json(f.runjson, run_info(args, f, trainer, loop_cfg, device, resumed, todo))
        write_text(f.partial, rows_to_csv(trainer.runs[r].rows))
    train_batch(trainer, todo, loop_cfg)
    peak = peak_rss_mb()
    for f in todo:
        info = json.loads(f.runjson.read_text())
        info["finished"] = {"wall_s": trainer.runs[0].wall_s, "peak_rss_mb_process": peak,
                            "peak_rss_mb_per_run": peak / len(todo)}
        write_json(f.runjson, info)
        os.replace(f.partial, f.progress)
        if not args.keep_checkpoint:
            f.ckpt.unlink(missing_ok=True)
    for run_ in trainer.runs:
        run_.env.close()
    return 0


def build_trainer(args: argparse.Namespace, todo: list[RunFolder], device: str):
    from a2.config import agent_config
    from a2.loop import Trainer

    loop_cfg = run_loop_config(args, todo[0].spec)
    envs = [make_env(args.task) for _ in todo]
    trainer = Trainer(envs, args.agent, agent_config(args.agent), loop_cfg, [f.spec for f in todo], device)
    return trainer, loop_cfg


def resume(trainer, todo: list[RunFolder], loop_cfg) -> int:
    """Load every run's checkpoint; all runs of a batch must stand at the same epoch."""
    states = [f.load_checkpoint() for f in todo]
    epochs = {f.path: (0 if s is None else int(s["epoch"])) for f, s in zip(todo, states)}
    if len(set(epochs.values())) > 1:
        listing = ", ".join(f"{p} at epoch {e}" for p, e in epochs.items())
        raise UsageError(f"the runs of this batch stand at different epochs ({listing}); train them "
                         "in separate commands (one per epoch reached) to bring them level")
    for r, s in enumerate(states):
        if s is not None:
            trainer.load_run_state(r, s)
    done = next(iter(epochs.values()))
    if done:
        print(f"a2 train: resuming {len(todo)} run(s) after epoch {done}/{loop_cfg.epochs}", flush=True)
    return done


def run_info(args, f: RunFolder, trainer, loop_cfg, device: str, resumed: int, todo) -> dict[str, Any]:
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
                "action_space": repr(trainer.runs[0].env.action_space)},
        "device": device, "threads": int(args.threads),
        "batch": {"size": len(todo), "runs": [str(x.path) for x in todo]},
        "versions": versions(), "git_commit": git_commit(),
        "command": sys.argv, "host": platform.node(),
        "wall_columns": list(WALL_COLUMNS), "resumed_from_epoch": resumed,
    }


def train_batch(trainer, todo: list[RunFolder], loop_cfg) -> None:
    """Epoch after epoch: train, then checkpoint and extend progress of every run."""
    import time

    E, C = loop_cfg.epochs, loop_cfg.cycles
    t_start, done_at_start = time.perf_counter(), trainer.epoch
    last_note = [time.perf_counter()]

    def on_cycle(k: int) -> None:  # at most one line a minute inside an epoch
        now = time.perf_counter()
        if now - last_note[0] >= 60 and k < C:
            last_note[0] = now
            print(f"  epoch {trainer.epoch + 1}/{E}: cycle {k}/{C}", flush=True)

    while not trainer.done():
        rows = trainer.run_epoch(on_cycle)
        for r, f in enumerate(todo):
            write_torch(f.ckpt, {"identity": f.ident, "trainer": trainer.run_state(r)})
            write_text(f.partial, rows_to_csv(trainer.runs[r].rows))
        per_epoch = (time.perf_counter() - t_start) / (trainer.epoch - done_at_start)
        left = per_epoch * (E - trainer.epoch)
        succ = " ".join(f"{row['test_success']:.2f}" for row in rows)
        print(f"epoch {trainer.epoch}/{E} test_success=[{succ}] env_steps={rows[0]['env_steps']} "
              f"{per_epoch:.1f}s/epoch, ETA {left / 60:.1f} min", flush=True)
