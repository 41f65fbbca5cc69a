"""Atomic file writes: a file is either its old content or its complete new content.

Every result file of the project (progress, run records, checkpoints, ceilings) is written
to a temporary file beside its destination and renamed into place, so that a crash or a
kill never leaves a half-written file that could be taken for a result.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable


def atomic_write(path: str | Path, write: Callable[[Any], None], mode: str = "w") -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode) as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> None:
    atomic_write(path, lambda fh: fh.write(text))


def write_json(path: str | Path, data: Any) -> None:
    write_text(path, json.dumps(data, indent=2) + "\n")


def write_torch(path: str | Path, obj: Any) -> None:
    import torch

    atomic_write(path, lambda fh: torch.save(obj, fh), mode="wb")


# ---------------------------------------------------------------- output paths, checked before any work

def folder_problem(path: Path, flag: str = "--out") -> str | None:
    """None when ``path`` is a folder this process can write in (created if missing), else why not.

    Shared by the subcommands so that a bad ``--out`` is reported before any work, and the
    same way everywhere. Writing is probed with a temporary file because permission bits
    say nothing for root or for read-only mounts (``/proc``)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        return f"{flag} {path} is an existing file, not a folder; give the path of a folder (new or existing)"
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as err:
        return (f"{flag} {path}: cannot create or write in this folder ({err.strerror or err}); "
                "choose a folder you can write to")
    return None


def file_problem(path: Path, flag: str = "--out") -> str | None:
    """Like ``folder_problem`` for an output file: not a folder, and its folder is writable."""
    path = Path(path)
    if path.is_dir():
        return f"{flag} {path} is an existing folder; give a file path, e.g. {path / 'result.json'}"
    return folder_problem(path.parent, f"{flag} {path}: its folder")
