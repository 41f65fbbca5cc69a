"""Helpers of the workflow tests: a throw-away copy of the workflow, Snakemake runs in it, a fake a2.

A plain module with a name of its own, imported as ``from workflow_helpers import ...``: a test
module that imported them from ``conftest`` got whichever of the suite's conftest modules was
loaded last, and failed to import when pytest was given files of two test folders.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

WORKFLOW_PARTS = ["Snakefile", "workflow", "config", "profiles", "paper"]


def copy_workflow(dest: Path) -> Path:
    """The workflow files (not results, not the package) in ``dest``."""
    dest.mkdir(parents=True, exist_ok=True)
    for part in WORKFLOW_PARTS:
        src = REPO / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=shutil.ignore_patterns("__pycache__", "*.pdf"))
        elif src.exists():
            shutil.copy2(src, dest / part)
    return dest


def snakemake(workdir: Path, *args: str, timeout: float = 600, check: bool = True) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    if str(Path(sys.executable).parent) not in env.get("PATH", "").split(os.pathsep):
        env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("MPLBACKEND", "Agg")
    cmd = [sys.executable, "-m", "snakemake", "--directory", str(workdir), "-s", str(workdir / "Snakefile"),
           *args]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake {' '.join(args)} failed ({proc.returncode}):\n"
                             f"{proc.stdout[-4000:]}\n{proc.stderr[-6000:]}")
    return proc


def job_counts(output: str) -> dict[str, int]:
    """Parse the 'Job stats' table of a (dry) run; the batch rules train_* count as 'train'."""
    counts, in_table = {}, False
    for line in output.splitlines():
        parts = line.split()
        if parts[:2] == ["job", "count"]:
            in_table = True
            continue
        if in_table:
            if len(parts) == 2 and parts[1].isdigit():
                name = "train" if parts[0].startswith("train_") else parts[0]  # one rule per batch
                counts[name] = counts.get(name, 0) + int(parts[1])
            elif parts and not set(parts[0]) <= set("-"):
                break
    return counts


FAKE_A2 = '''#!{python}
"""Stand-in for the a2 command in workflow tests: instant, deterministic outputs."""
import argparse, json, os, sys, zlib
p = argparse.ArgumentParser()
p.add_argument("command")
for a in ("--task", "--agent", "--eta", "--tau", "--seed", "--seeds", "--scale", "--out", "--episodes", "--threads"):
    p.add_argument(a)
p.add_argument("--run", action="append")
a = p.parse_args()


def one(out, eta, tau, seed):
    os.makedirs(out, exist_ok=True)
    h = zlib.crc32(f"{{a.task}}{{a.agent}}{{eta}}{{tau}}{{seed}}".encode()) % 100 / 1000
    rows = ["epoch,env_steps,grad_steps,wall_s,test_success,release_test_success"]
    for e in range(1, 5):
        y = min(1.0, float(eta) * e / 4 + h)
        # the release's column is always 0.5 away from ours, so a panel drawn from the wrong
        # one is seen (tests/workflow/test_dag.py)
        r = y + 0.5 if y < 0.5 else y - 0.5
        rows.append(f"{{e}},{{100 * e}},{{10 * e}},0.1,{{y:.4f}},{{r:.4f}}")
    with open(os.path.join(out, "checkpoint.pt"), "w") as fh:
        fh.write("resume state")
    with open(os.path.join(out, "progress.csv"), "w") as fh:
        fh.write("\\n".join(rows) + "\\n")
    with open(os.path.join(out, "run.json"), "w") as fh:
        json.dump({{"task": a.task, "agent": a.agent, "eta": eta, "tau": tau, "seed": seed}}, fh)


if a.command == "train":
    if a.run:
        for spec in a.run:
            kv = dict(part.split("=") for part in spec.split(","))
            one(os.path.join(a.out, f"eta{{kv['eta']}}-tau{{kv.get('tau', 'none')}}", f"seed{{kv['seed']}}"),
                kv["eta"], kv.get("tau", "none"), kv["seed"])
    elif a.seeds:
        for s in a.seeds.split(","):
            one(os.path.join(a.out, f"seed{{s}}"), a.eta, a.tau or "none", s)
    else:
        one(a.out, a.eta, a.tau or "none", a.seed)
elif a.command == "ceiling":
    with open(a.out, "w") as fh:
        rule = "release" if a.task in ("chestpush", "chestpickandplace", "blockstack") else "last_step"
        json.dump({{"task": a.task, "episodes": int(a.episodes), "seed": int(a.seed), "solver_success": 0.9,
                   "random_success": 0.0, "max_episode_steps": 50, "success_rule": rule}}, fh)
else:
    sys.exit("fake a2: unsupported command " + a.command)
'''


def put_first_on_path(monkeypatch, bindir: Path) -> None:
    """Make ``bindir`` win the PATH lookup in Snakemake's jobs. The venv's bin goes right after
    it, so that `snakemake` above need not put the venv (and the real ``a2``) first when pytest
    runs from a venv that is not activated."""
    monkeypatch.setenv("PATH", f"{bindir}{os.pathsep}{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
