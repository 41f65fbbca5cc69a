"""pybullet for the robot tasks: imported without its banner, and a client bound for speed.

pybullet's C code prints a banner on import (build time, on fd 2) and on every connect
(``argv[0]=``, on fd 1), noise in every log; ``quiet_banner`` filters exactly those lines
and passes anything else (a real error) through. ``RawClient`` binds the calls of the
step's hot path to one physics client; ``connect`` starts a task's client with both.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import tempfile
from typing import Any, Iterator, Sequence

BANNER = ("pybullet build time:", "argv[0]=")
"""Lines pybullet's C code prints on import (build time, on fd 2) and on every connect
(``argv[0]=``, on fd 1): noise in every log, so they are filtered out; anything else it
prints (a real error) is passed through."""


@contextlib.contextmanager
def quiet_banner() -> Iterator[None]:
    """Catch what C code writes to fds 1 and 2 in the block; re-emit all but the banner lines."""
    import ctypes

    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    sys.stderr.flush()
    saved, sinks = {}, {}
    try:
        for fd in (1, 2):
            saved[fd] = os.dup(fd)
            sinks[fd] = tempfile.TemporaryFile()
            os.dup2(sinks[fd].fileno(), fd)
    except OSError:  # a closed fd (daemon) or no temp space: better a banner than no env
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        for sink in sinks.values():
            sink.close()
        yield
        return
    try:
        yield
    finally:
        libc.fflush(None)  # C stdio buffers would otherwise reach the real fds later
        for fd in (1, 2):
            os.dup2(saved[fd], fd)
            os.close(saved[fd])
            sinks[fd].seek(0)
            kept = [ln for ln in sinks[fd].read().splitlines(keepends=True)
                    if not ln.decode(errors="replace").startswith(BANNER)]
            sinks[fd].close()
            if kept:
                os.write(fd, b"".join(kept))


with quiet_banner():
    import pybullet as p
import pybullet_data  # noqa: E402  (after pybullet, whose import prints the banner)
from pybullet_utils import bullet_client  # noqa: E402

__all__ = ["RawClient", "bullet_client", "connect", "load_urdf_text", "p", "pybullet_data", "quiet_banner"]



def load_urdf_text(client: bullet_client.BulletClient, text: str, base_pos, **kw: Any) -> int:
    """Load a URDF given as a string (written to a temporary file, removed right after)."""
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="a2_")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        return client.loadURDF(path, base_pos, **kw)
    finally:
        os.unlink(path)


class RawClient:
    """The pybullet calls of the hot path bound to one physics client.

    ``BulletClient`` resolves every call through ``__getattr__`` (a few microseconds each, 30+
    calls per env step); binding them once keeps the step close to the bare simulation cost.
    """

    HOT = ("stepSimulation", "calculateInverseKinematics", "setJointMotorControlArray", "getLinkState",
           "getJointState", "getJointStates", "getBasePositionAndOrientation", "getBaseVelocity")

    def __init__(self, client_id: int) -> None:
        for name in self.HOT:
            setattr(self, name, functools.partial(getattr(p, name), physicsClientId=client_id))
        self.getEulerFromQuaternion = p.getEulerFromQuaternion


def connect(gui: bool, timestep: float, camera: tuple[float, float, float, Sequence[float]]
            ) -> tuple[bullet_client.BulletClient, RawClient]:
    """One physics client of one env (GUI or headless), and its hot-path calls bound.

    Gravity, the time step and pybullet_data's models on the search path; contact pairs in a
    fixed order, so that a seed gives the same episode every time. ``camera`` is the GUI's
    view: (distance, yaw, pitch, target)."""
    mode = p.GUI if gui else p.DIRECT
    with quiet_banner():
        c = bullet_client.BulletClient(connection_mode=mode)
    raw = RawClient(c._client)
    c.resetSimulation()
    c.setAdditionalSearchPath(pybullet_data.getDataPath())
    c.setTimeStep(timestep)
    c.setGravity(0, 0, -9.81)
    c.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
    if mode == p.GUI:
        distance, yaw, pitch, target = camera
        c.configureDebugVisualizer(p.COV_ENABLE_GUI, 0)
        c.resetDebugVisualizerCamera(distance, yaw, pitch, list(target))
    return c, raw
