"""The Franka Panda of the robot tasks: its model, its start pose and its motor commands.

The arm's base stands at ``ROBOT_BASE``, behind the part of the table the tasks use. The end
effector is the Panda's ``panda_grasptarget`` link (the point between the finger pads), always
commanded to point straight down (``POINT_DOWN``) with the fingers closing along the world y
axis. Position motors drive the arm towards an IK solution and the fingers towards an opening;
the two fingers are geared together, so they always move symmetrically.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from a2.envs.robot.bullet import RawClient, bullet_client, p

ROBOT_BASE = (-0.6, 0.0, 0.0)
MAX_WIDTH = 0.08
"""Full finger opening of the Panda gripper (two fingers, 4 cm each)."""

ARM_JOINTS = list(range(7))
FINGER_JOINTS = [9, 10]
GRASP_TARGET = 11
"""Link index of ``panda_grasptarget``, the end effector."""
ARM_FORCE = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
LOWER = [-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671]
UPPER = [2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671]
REST = [0.0, 0.4, 0.0, -2.2, 0.0, 2.6, 0.785]
POINT_DOWN = p.getQuaternionFromEuler([np.pi, 0.0, 0.0])

START_POSE_ITERATIONS = 40
"""IK solves (each from the last one's joints) that settle the start pose."""


def load_panda(c: bullet_client.BulletClient) -> int:
    """Load the arm (fixed base) with grippy finger pads and its fingers geared together."""
    robot = c.loadURDF("franka_panda/panda.urdf", ROBOT_BASE, useFixedBase=True)
    for j in FINGER_JOINTS:
        c.changeDynamics(robot, j, lateralFriction=1.5, spinningFriction=0.002)
    # couple the fingers like the real gripper's rack: they always move symmetrically
    gear = c.createConstraint(robot, FINGER_JOINTS[0], robot, FINGER_JOINTS[1], p.JOINT_GEAR,
                              [1, 0, 0], [0, 0, 0], [0, 0, 0])
    c.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=50)
    return robot


def ik_options() -> dict[str, list[float]]:
    """The joint limits, ranges and rest pose (arm, then fingers) every IK solve is given."""
    return dict(
        lowerLimits=LOWER + [0.0, 0.0],
        upperLimits=UPPER + [0.04, 0.04],
        jointRanges=[u - lo for u, lo in zip(UPPER, LOWER)] + [0.04, 0.04],
        restPoses=REST + [0.0, 0.0],
    )


def solve_ik(raw: RawClient, robot: int, target: Sequence[float], options: dict[str, list[float]]) -> tuple:
    """Joint positions that put the grasp target at ``target``, pointing down."""
    return raw.calculateInverseKinematics(robot, GRASP_TARGET, list(target), POINT_DOWN, maxNumIterations=20,
                                          **options)


def solve_start_pose(c: bullet_client.BulletClient, robot: int, start_gripper: Sequence[float],
                     ik: Callable[[Sequence[float]], tuple]) -> list[float]:
    """The arm's joints with the gripper at ``start_gripper``: solved once, reused at every reset.

    The arm is left in that pose; repeated solves, each from the joints the last one set,
    converge where one solve of 20 iterations from the rest pose would not."""
    for j, q in enumerate(REST):
        c.resetJointState(robot, j, q)
    for _ in range(START_POSE_ITERATIONS):
        q = ik(start_gripper)
        for j in ARM_JOINTS:
            c.resetJointState(robot, j, q[j])
    return [float(v) for v in q[:7]]


def place_arm(c: bullet_client.BulletClient, robot: int, start_q: Sequence[float]) -> None:
    """Put the arm's joints at ``start_q``, at rest (its motors are set by ``hold_start_pose``)."""
    for j, q in enumerate(start_q):
        c.resetJointState(robot, j, q, 0.0)


def hold_start_pose(c: bullet_client.BulletClient, robot: int, start_q: Sequence[float],
                    finger_half_width: float, finger_force: float) -> None:
    """Motors hold the arm at ``start_q``; the fingers are put and held at ``finger_half_width``."""
    c.setJointMotorControlArray(robot, ARM_JOINTS, p.POSITION_CONTROL, targetPositions=start_q, forces=ARM_FORCE)
    for j in FINGER_JOINTS:
        c.resetJointState(robot, j, finger_half_width, 0.0)
    c.setJointMotorControlArray(robot, FINGER_JOINTS, p.POSITION_CONTROL,
                                targetPositions=[finger_half_width, finger_half_width],
                                forces=[finger_force] * 2)


def drive_arm(raw: RawClient, robot: int, q: Sequence[float], position_gains: list[float],
              velocity_gains: list[float]) -> None:
    """One control step's arm command: position motors towards the IK solution ``q``."""
    raw.setJointMotorControlArray(robot, ARM_JOINTS, p.POSITION_CONTROL, targetPositions=q[:7], forces=ARM_FORCE,
                                  positionGains=position_gains, velocityGains=velocity_gains)


def drive_fingers(raw: RawClient, robot: int, command: float, finger_force: float) -> None:
    """One control step's gripper command: +1 closes, -1 opens fully (``MAX_WIDTH``), values
    between set a proportional opening."""
    half_w = 0.25 * MAX_WIDTH * (1.0 - command)
    raw.setJointMotorControlArray(robot, FINGER_JOINTS, p.POSITION_CONTROL,
                                  targetPositions=[half_w, half_w], forces=[finger_force] * 2)
