"""BlockStack: build a two-block tower at a random spot on the table.

Scene: two 3 cm blocks (red = block 0, blue = block 1) on the table; a flat green square
(visual only) marks the tower spot. Every episode draws
which of them is the base ("A") and which goes on top ("B"), and a random tower spot;
blocks and spot are at least 10 cm apart.

Action (4): end-effector displacement (x 0.05 m) and the gripper command (+1 closes, -1 opens).

Observation (41): gripper xyz (3), gripper velocity (3), finger width and its rate (2), then for
block 0 and block 1: xyz (3), block - gripper (3), euler angles (3), linear (3) and angular (3)
velocity. Which block is the base is told by the desired goal only.

Goal (10): [block 0 xyz, block 1 xyz, gripper xyz, finger width] (blocks in their fixed order).
Threshold 0.03. Subgoals: 0 grasp A (gripper at A, width closed on it); 1 A on the table at the
tower spot; 2 A still there and B grasped; 3 A there and B on top of it. Entries a subgoal does
not name are copied from the achieved goal (so subgoals 1 and 3 do not care about the gripper).
"""

from __future__ import annotations

import numpy as np

from a2.envs.robot.base import RobotGoalEnv
from a2.envs.robot.bullet import p
from a2.envs.robot.panda import MAX_WIDTH
from a2.envs.robot.scene import BLOCK_SIZE, HALF
from a2.envs.robot.solver import ScriptedSolver

GRASP_DZ = 0.005
"""The solver grasps 5 mm above a block's centre, keeping the finger tips off the table."""


class BlockStackEnv(RobotGoalEnv):
    n_subgoals = 4
    distance_threshold = 0.03
    T = 50
    grasping = True
    n_blocks = 2
    start_gripper = (-0.1, 0.0, 0.06)
    workspace_low = (-0.30, -0.25, 0.015)
    workspace_high = (0.20, 0.25, 0.25)
    area_low = (-0.16, -0.12)
    area_high = (0.06, 0.12)
    min_gap = 0.10

    def _build_scene(self) -> None:
        self.order = np.array([0, 1])
        self.tower = np.array([0.0, 0.0, HALF])
        # a flat green square marks the tower spot on the table (visual only: no collision shape)
        vis = self._p.createVisualShape(p.GEOM_BOX, halfExtents=[0.02, 0.02, 0.0005], rgbaColor=[0.2, 0.75, 0.3, 1])
        self.marker = self._p.createMultiBody(0, -1, vis, [0.0, 0.0, -0.0004])

    def _reset_scene(self) -> None:
        rng = self.np_random
        self.order = rng.permutation(2)  # order[0] = base block A, order[1] = top block B
        for _ in range(1000):
            pts = rng.uniform(self.area_low, self.area_high, size=(3, 2))
            d = [np.linalg.norm(pts[i] - pts[j]) for i, j in ((0, 1), (0, 2), (1, 2))]
            if min(d) >= self.min_gap:
                break
        for k in range(2):
            self.place_block(k, [pts[k, 0], pts[k, 1], HALF])
        self.tower = np.array([pts[2, 0], pts[2, 1], HALF])
        self._p.resetBasePositionAndOrientation(self.marker, [pts[2, 0], pts[2, 1], -0.0004], [0, 0, 0, 1])

    def _goals(self):
        b = self.block_pos
        achieved = np.concatenate([b[0], b[1], self.grip_pos, [self.width]])
        g = np.repeat(achieved[None], 4, axis=0)
        a, top = int(self.order[0]), int(self.order[1])
        sa, st = slice(3 * a, 3 * a + 3), slice(3 * top, 3 * top + 3)
        g[0, 6:9] = b[a]
        g[0, 9] = BLOCK_SIZE
        g[1:, sa] = self.tower
        g[2, 6:9] = b[top]
        g[2, 9] = BLOCK_SIZE
        g[3, st] = self.tower + [0.0, 0.0, BLOCK_SIZE]
        return achieved, g


class BlockStackSolver(ScriptedSolver):
    """Scripted: pick A -> put it on the tower spot -> pick B -> put it on A (released)."""

    use_command_model = True

    def act(self, obs) -> np.ndarray:
        return self.track(self.parts(obs)["grip"], self._act(obs))

    def _act(self, obs) -> np.ndarray:
        e = self.env
        p = self.parts(obs)
        grip, width = p["grip"], p["width"]
        self.vel = p["grip_vel"]
        blocks = [p["block0"], p["block1"]]
        a, top = int(e.order[0]), int(e.order[1])
        steps = (self._over, self._down, self._close, self._carry, self._lower, self._release)
        for _ in range(10):
            stage, sub = divmod(self.phase, 10)  # stage 0: block A, stage 1: block B; sub: step of one pick-and-place
            if stage > 1:
                d = self.toward(grip, [grip[0], grip[1], max(grip[2], 0.07)], gain=0.5)
                return np.array([*d, -1.0], dtype=np.float32)
            blk = blocks[a if stage == 0 else top]
            dest = e.tower.copy() if stage == 0 else blocks[a] + [0.0, 0.0, BLOCK_SIZE]
            hover = 0.055 if stage == 0 else 0.085
            out = steps[sub](grip, width, blk, dest, hover, stage)
            if out is not None:  # None: this step is done, the next one acts
                return np.array([*out[0], out[1]], dtype=np.float32)
        return np.array([0.0, 0.0, 0.0, -1.0], dtype=np.float32)

    # Each step of one pick-and-place returns (displacement, gripper command), or None once
    # it is complete (it then advances ``phase``).
    def _over(self, grip, width, blk, dest, hover, stage):
        """Over the block, fingers open."""
        exy = np.linalg.norm(grip[:2] - blk[:2])
        if exy < 0.006 and width > MAX_WIDTH - 0.01:
            self.phase += 1
            return None
        if grip[2] < 0.045 and exy > 0.03:  # straight up first, clear of what was just placed
            return self.toward(grip, [grip[0], grip[1], 0.065]), -1.0
        return self.toward(grip, [blk[0], blk[1], 0.055]), -1.0

    def _down(self, grip, width, blk, dest, hover, stage):
        """Down around the block."""
        low = blk + [0, 0, GRASP_DZ]
        if grip[2] < low[2] + 0.004:
            self.phase += 1
            return None
        return self.toward(grip, low, cap=0.8 if grip[2] > low[2] + 0.02 else 0.4), -1.0

    def _close(self, grip, width, blk, dest, hover, stage):
        self.wait += 1
        if self.wait >= 2 and width < BLOCK_SIZE + 0.004:
            self.phase += 1
            self.wait = 0
            return None
        return self.toward(grip, blk + [0, 0, GRASP_DZ]), 1.0

    def _carry(self, grip, width, blk, dest, hover, stage):
        """Lift and carry over the destination."""
        exy = np.linalg.norm(blk[:2] - dest[:2])
        if exy < 0.006 and np.linalg.norm(self.vel[:2]) < 0.1:
            self.phase += 1
            return None
        off = grip - blk
        if grip[2] < 0.045 and exy > 0.03:
            return self.toward(grip, [grip[0], grip[1], hover + 0.01]), 1.0
        tgt = np.array([dest[0] + off[0], dest[1] + off[1], hover])
        return self.toward(grip, tgt, gain=0.9, cap=0.8), 1.0

    def _lower(self, grip, width, blk, dest, hover, stage):
        """Lower it onto the destination, gently at the end."""
        self.wait += 1
        if blk[2] < dest[2] + 0.008 or self.wait > 6:
            self.phase += 1
            self.wait = 0
            return None
        off = grip - blk
        return self.toward(grip, dest + off + [0.0, 0.0, 0.004], cap=0.5 if blk[2] > dest[2] + 0.03 else 0.3), 1.0

    def _release(self, grip, width, blk, dest, hover, stage):
        """Let go, then the next stage."""
        self.wait += 1
        if width > BLOCK_SIZE + 0.02:
            self.wait = 0
            self.phase = 10 * (stage + 1)
            return None
        return self.toward(grip, grip + [0.0, 0.0, 0.003]), -1.0  # hold here, pressing nothing
