"""Which code, CPU and batch trained a run: commit, uncommitted changes, a digest of the code,
versions, kernel path, and the batches its epochs were trained in.

A run may be resumed across sessions, commits and batches. Its numbers must not change between
them, but a reader must be able to see which code trained which epochs: ``code_history``
keeps one entry per start whose code is new, and a resume under changed code warns;
``cpu_history`` does the same for the kernel path and ``batch_history`` for the batch, whose
size is the run's share of its process's core time (``core_seconds``).
"""

from __future__ import annotations

import hashlib
import platform
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from a2 import numerics
from a2.runs.folder import read_description

if TYPE_CHECKING:
    from a2.runs.folder import RunFolder

CODE_PATHS = (":/a2", ":/pyproject.toml")
"""What counts as the code of a run: the package and its dependency pins."""


def package_root() -> Path:
    """The ``a2`` package folder this code runs from (read at each call, so tests can move it)."""
    return Path(__file__).resolve().parents[1]


def _git(*args: str) -> str | None:
    """Standard output of ``git args`` in this checkout; None without git or when it fails."""
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True, timeout=5,
                             cwd=package_root())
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
    root = package_root()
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


def warn_if_code_changed(f: "RunFolder", last: dict[str, Any], resumed: int, digest: str | None) -> None:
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


KERNEL_ENV = (numerics.MODE_VAR, *numerics.PINNED)
"""Environment variables that choose the CPU kernels' code path (``a2.numerics``): the same run
on other settings gives other floats, so run.json records the ones set."""


def cpu_description() -> dict[str, Any]:
    """The CPU that trains now: model, vendor and feature flags (Linux's /proc/cpuinfo;
    "unknown" and none elsewhere), torch's kernel family and the ``KERNEL_ENV`` variables that
    are set. Float results are bit-stable only on one kernel path, which the pinned numerics
    (``a2.numerics``) make the same on every x86-64 CPU with AVX2 and FMA; run.json records
    all of these so that a difference can be traced to its machine."""
    import os

    import torch

    cpu = numerics.cpu_info()
    return {"model": cpu["model"], "vendor": cpu["vendor"], "flags": " ".join(sorted(cpu["flags"])),
            "torch_capability": str(torch.backends.cpu.get_cpu_capability()),
            "kernel_env": {k: os.environ[k] for k in KERNEL_ENV if os.environ.get(k)}}


def cpu_history(f: "RunFolder", resumed: int, here: dict[str, Any]) -> list[dict[str, Any]]:
    """Which CPU kernels trained which epochs: ``[{"from_epoch": e, **cpu_description()}, ...]``,
    one entry per start whose kernel path is new (as ``code_history`` is for the code).

    A run resumed on another CPU, or without the ``KERNEL_ENV`` settings it began with, goes on
    from the same checkpoint but rounds differently from then on, so its later epochs are not
    the uninterrupted run's: that start is added and warned about. A description written before
    this field existed gives its last start's ``cpu`` (or nothing, before ``cpu`` was recorded)."""
    history = earlier_entries(f, resumed, "cpu_history", "cpu")
    if not history:
        return [{"from_epoch": resumed, **here}]
    changed = kernel_path_changes(history[-1], here)
    if changed:
        _warn_cpu_changed(f, resumed, changed)
        history.append({"from_epoch": resumed, **here})
    return history


def kernel_path_changes(before: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """``field: before -> now`` for each recorded field of the kernel path that differs; a field
    the earlier entry lacks (recorded by older code) is not judged."""
    return [f"{k}: {before[k]!r} -> {now[k]!r}" for k in ("model", "vendor", "torch_capability", "kernel_env")
            if k in before and k in now and before[k] != now[k]]


def _warn_cpu_changed(f: "RunFolder", resumed: int, changed: list[str]) -> None:
    key = ("cpu", tuple(changed))
    if key in _warned:
        print(f"a2 train: warning: {f.path} too (same change of CPU kernels as {_warned[key]})",
              file=sys.stderr, flush=True)
        return
    _warned[key] = f.path
    print(f"a2 train: warning: {f.path} was trained up to epoch {resumed} on other CPU kernels "
          f"({'; '.join(changed)}). It resumes exactly from its checkpoint, but its later epochs "
          "round differently from an uninterrupted run's (run.json's cpu_history lists both); to "
          "keep one kernel path, resume on the same CPU kind with the same "
          f"{' / '.join(KERNEL_ENV)} settings.", file=sys.stderr, flush=True)


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far, in MB (Linux reports KiB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def code_state() -> dict[str, Any]:
    """The code that trains now: its commit, whether it differs from it, and its digest."""
    return {"git_commit": git_commit(), "git_dirty": git_dirty(), "code_digest": code_digest()}


def code_history(f: "RunFolder", resumed: int, here: dict[str, Any]) -> list[dict[str, Any]]:
    """Which code trained which epochs: ``[{"from_epoch": e, "git_commit": c, "git_dirty": d,
    "code_digest": h}, ...]`` (entries written before code_digest was recorded lack it).

    A run resumed across sessions may be trained on by several commits; the numbers must
    not change between them, but a reader should be able to see that they did. The entries
    of the folder's earlier description are kept (a description written before this field
    existed gives its one start), and this start (``here``) is added when its code is new."""
    history = earlier_entries(f, resumed, "code_history", "git_commit")
    if not history or any(history[-1].get(k) != v for k, v in here.items()):
        if history:
            warn_if_code_changed(f, history[-1], resumed, here.get("code_digest"))
        history.append({"from_epoch": resumed, **here})
    return history


def earlier_entries(f: "RunFolder", resumed: int, field: str, last_start: str) -> list[dict[str, Any]]:
    """The entries of ``field`` (a ``*_history`` list) in the folder's earlier description that
    began before epoch ``resumed``. A description written before ``field`` existed gives one
    entry from its last start's ``last_start`` value (a dict is spread into the entry, anything
    else kept under that name); a new run, or a description that cannot be read, gives none."""
    if not resumed or not f.info_file.exists():
        return []
    try:
        old = read_description(f.info_file)
        history = old.get(field)
        if not history and last_start in old:
            value = old[last_start]
            start = int(old.get("resumed_from_epoch", 0))
            history = [{"from_epoch": start, **value} if isinstance(value, dict)
                       else {"from_epoch": start, last_start: value}]
        return [h for h in history or [] if isinstance(h, dict) and int(h.get("from_epoch", 0)) < resumed]
    except (OSError, ValueError, AttributeError, TypeError):
        return []


def batch_history(f: "RunFolder", resumed: int, batch: list[str]) -> list[dict[str, Any]]:
    """Which batches trained which epochs: ``[{"from_epoch": e, "size": n, "runs": [...]}, ...]``,
    one entry per start (a run may begin in a batch of three and be resumed alone). The run's
    share of its process's core time in an epoch is ``threads / size`` of the entry that trained
    it (``core_seconds``); a description written before this field gives its last start's batch."""
    return [*earlier_entries(f, resumed, "batch_history", "batch"),
            {"from_epoch": resumed, "size": len(batch), "runs": list(batch)}]


def core_seconds(info: dict[str, Any], walls: list[float]) -> float:
    """Core seconds spent on one run: each epoch's wall time (``walls``: progress.csv's cumulative
    ``wall_s``, one per epoch) x threads / the size of the batch that trained that epoch, from
    ``batch_history`` (else the one recorded ``batch``, for every epoch)."""
    threads = float(info.get("threads", 1))
    history = info.get("batch_history") or [{"from_epoch": 0, **(info.get("batch") or {})}]
    total, before = 0.0, 0.0
    for epoch, wall in enumerate(walls, start=1):
        trained_by = [h for h in history if int(h.get("from_epoch", 0)) < epoch] or history[:1]
        total += (wall - before) * threads / max(1, int(trained_by[-1].get("size", 1)))
        before = wall
    return total
