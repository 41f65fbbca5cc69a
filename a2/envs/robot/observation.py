"""The robot tasks' observation: its named parts, and the one batched read of the state.

The observation vector is, in this order: gripper position and velocity, finger width and
its rate (grasping tasks), per block k its position, position relative to the gripper, Euler
angles, linear and angular velocity, the chest's joint position and velocity (chest tasks),
and last the commanded point's lead on the gripper (``RobotGoalEnv._obs`` appends it).
``observation_layout`` names those parts; ``read_state`` reads all but the lead.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

from a2.envs.robot.bullet import RawClient
from a2.envs.robot.panda import FINGER_JOINTS, GRASP_TARGET

BLOCK_PARTS = ("", "_rel", "_euler", "_vel", "_ang_vel")
"""Name suffixes of a block's five 3-vectors, in the order ``read_state`` writes them."""


def observation_layout(grasping: bool, n_blocks: int, has_chest: bool) -> dict[str, slice]:
    """Each named part of the observation vector (module docstring) and where it lies."""
    sizes = [("grip", 3), ("grip_vel", 3)]
    if grasping:
        sizes += [("width", 1), ("width_vel", 1)]
    for k in range(n_blocks):
        sizes += [(f"block{k}{part}", 3) for part in BLOCK_PARTS]
    if has_chest:
        sizes += [("chest_joint", 1), ("chest_joint_vel", 1)]
    sizes += [("lead", 3)]
    out, at = {}, 0
    for name, n in sizes:
        out[name] = slice(at, at + n)
        at += n
    return out


class State(NamedTuple):
    """One read of the state: what the observation and the goals are built from."""

    vector: np.ndarray
    """The observation vector without the lead (float64)."""
    width: float | None
    """Finger opening; None where the task does not grasp."""
    chest_joint: float | None
    """The chest's door / lid position; None without a chest."""
    block_pos: np.ndarray
    """Block positions, one row per block."""


def read_state(raw: RawClient, robot: int, blocks: Sequence[int], grasping: bool, chest: int | None) -> State:
    """Everything the observation and the goals need, in one batched read (the step's hot path)."""
    ls = raw.getLinkState(robot, GRASP_TARGET, computeLinkVelocity=1)
    g = ls[4]
    vals = [*g, *ls[6]]
    width = joint_pos = None
    if grasping:
        (q1, v1, _, _), (q2, v2, _, _) = raw.getJointStates(robot, FINGER_JOINTS)
        width = q1 + q2
        vals += (width, v1 + v2)
    bpos = []
    for b in blocks:
        pos, orn = raw.getBasePositionAndOrientation(b)
        lin, ang = raw.getBaseVelocity(b)
        vals += (*pos, pos[0] - g[0], pos[1] - g[1], pos[2] - g[2], *raw.getEulerFromQuaternion(orn), *lin, *ang)
        bpos.append(pos)
    if chest is not None:
        joint_pos, jv = raw.getJointState(chest, 0)[:2]
        vals += (joint_pos, jv)
    return State(np.array(vals), width, joint_pos, np.array(bpos))
