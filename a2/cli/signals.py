"""How ``a2 train`` stops: the session it releases and reports, the stop signals, and a
disk that refuses a write.

Ctrl-C exits 130 and SIGTERM (kill, SLURM's scancel) 143, also for a background job
started with SIGINT ignored: the epoch in progress is lost, and rerunning the same command
resumes from the last finished epoch. While a batch writes its checkpoints a stop waits,
so that every run of the batch stands at the same epoch. A full or read-only disk ends the
command with a message that says what to fix (``disk_fault_message``), not a traceback.
"""

from __future__ import annotations

import errno
import os
import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator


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


DISK_ERRORS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM)
"""Write failures that the user fixes on the disk (space, quota, a folder made read-only)."""


def disk_fault_message(err: OSError, session: Session) -> str:
    """What failed, what to do, and that nothing finished was lost. Every result is written
    atomically (``a2.files``), so a failed write leaves the file it replaces as it was."""
    where = Path(err.filename).parent if err.filename else Path(".")
    fix = ("free space on the disk that holds it (a batch writes one checkpoint per run each epoch)"
           if err.errno in (errno.ENOSPC, errno.EDQUOT) else "make it writable again")
    kept = ("nothing had been trained yet" if not session.saved_epoch else
            f"every run keeps its last good checkpoint (epoch {session.saved_epoch}, or one later where "
            "it was written in full) and its finished files")
    return (f"a2 train: error: cannot write in {where} ({err.strerror}): {fix}, then rerun the same "
            f"command to resume; {kept}")
