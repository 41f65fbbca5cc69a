"""The robot tasks' scene around the arm: the table, a floor below it, the blocks, the camera.

Frame: the table top is the plane z = 0; the tasks use the part of it in front of the arm
(|x|, |y| <= about 0.25; the arm, ``panda``, stands at x = -0.6). Blocks are 3 cm cubes.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from a2.envs.robot.bullet import bullet_client, p

BLOCK_SIZE = 0.03
HALF = BLOCK_SIZE / 2

BLOCK_COLOURS = [(0.85, 0.2, 0.15, 1.0), (0.15, 0.35, 0.85, 1.0), (0.2, 0.7, 0.3, 1.0)]

IMAGE_SIZE = (480, 360)
"""Width and height of a rendered frame (pixels)."""


def build_table(c: bullet_client.BulletClient) -> tuple[int, int]:
    """The floor and the table (static bodies), in that order (their body ids follow it)."""
    # table: a static 1.1 x 1.0 x 0.05 slab whose top is z = 0, and a floor 0.4 m below it
    # (catches whatever is knocked off the table)
    floor = c.createMultiBody(0, c.createCollisionShape(p.GEOM_PLANE), -1, [0.0, 0.0, -0.4])
    half = [0.55, 0.5, 0.025]
    col = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
    vis = c.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.82, 0.78, 0.72, 1])
    table = c.createMultiBody(0, col, vis, [-0.2, 0.0, -0.025])
    c.changeDynamics(table, -1, lateralFriction=0.5)
    return floor, table


def make_blocks(c: bullet_client.BulletClient, n_blocks: int) -> list[int]:
    """``n_blocks`` 50 g blocks, one colour each, set apart on the table (tasks place them)."""
    blocks = []
    bhalf = [HALF] * 3
    bcol = c.createCollisionShape(p.GEOM_BOX, halfExtents=bhalf)
    for k in range(n_blocks):
        bvis = c.createVisualShape(p.GEOM_BOX, halfExtents=bhalf, rgbaColor=BLOCK_COLOURS[k])
        b = c.createMultiBody(0.05, bcol, bvis, [0.0, 0.3 * k, HALF])
        c.changeDynamics(b, -1, lateralFriction=1.0, spinningFriction=0.001, rollingFriction=0.0)
        blocks.append(b)
    return blocks


def park_blocks(c: bullet_client.BulletClient, blocks: Sequence[int]) -> None:
    """Move the blocks far apart and off the table, so that no contact of the last episode
    survives into the next one (same seed => same episode, whatever ran before)."""
    for k, b in enumerate(blocks):
        c.resetBasePositionAndOrientation(b, [3.0 + k, 3.0, 1.0], [0, 0, 0, 1])


def place_block(c: bullet_client.BulletClient, block: int, xyz: Sequence[float], yaw: float = 0.0) -> None:
    """Put ``block`` at ``xyz``, turned by ``yaw`` about z, at rest."""
    q = c.getQuaternionFromEuler([0.0, 0.0, yaw])
    c.resetBasePositionAndOrientation(block, list(xyz), q)
    c.resetBaseVelocity(block, [0, 0, 0], [0, 0, 0])


def camera_image(c: bullet_client.BulletClient, target: Sequence[float], distance: float, yaw: float,
                 pitch: float) -> np.ndarray:
    """An RGB frame (height x width x 3, uint8) from the camera aimed at ``target``; the CPU
    renderer, so it needs no display."""
    w, h = IMAGE_SIZE
    view = c.computeViewMatrixFromYawPitchRoll(list(target), distance, yaw, pitch, 0.0, 2)
    proj = c.computeProjectionMatrixFOV(50.0, w / h, 0.05, 5.0)
    img = c.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER,
                           lightDirection=[0.4, -0.6, 1.0], shadow=0)
    rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (h, w, 4))
    return rgba[:, :, :3].copy()
