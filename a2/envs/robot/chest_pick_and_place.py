"""ChestPickAndPlace: slide the chest's lid open, pick the block up, carry it over, drop it in.

Scene: a closed chest (four walls standing on the table, floorless, 12 x 12 cm inside,
6 cm tall) beside the block's start area; its lid is a plate resting on the walls that
slides sideways (+y) on a prismatic joint whose motor is off, pushed by way of a knob on
its top. At its end stop the lid latches open. One 3 cm block starts on the table.

Action (4): end-effector displacement (x 0.05 m) and the gripper command (+1 closes, -1 opens).

Observation (28): gripper xyz (3), gripper velocity (3), finger width and its rate (2),
block xyz (3), block - gripper (3), block euler angles (3), block linear (3) and angular (3)
velocity, lid position and velocity (2).

Goal (8): [lid position (m, 0 closed .. 0.14 open), block xyz, gripper xyz, finger width].
Threshold 0.03. Subgoals: 0 lid open; 1 block grasped (gripper at the block, width closed on it);
2 block carried above the chest (held, its centre 4.5 cm above the walls); 3 block dropped inside
(on the table at the chest's centre), gripper open above the chest.
"""

from __future__ import annotations

import numpy as np

from a2.envs.robot.base import RobotGoalEnv
from a2.envs.robot.bullet import load_urdf_text
from a2.envs.robot.panda import MAX_WIDTH
from a2.envs.robot.scene import BLOCK_SIZE, HALF
from a2.envs.robot.solver import ScriptedSolver
from a2.envs.robot.urdf import box_link, sliding_chest_urdf

CHEST_XY = (0.0, 0.12)
INNER, HEIGHT, WALL = 0.12, 0.06, 0.01
LID_T, LID_OPEN = 0.01, 0.14
KNOB = (0.03, 0.015, 0.025)  # x, y, z
LID_SIZE = INNER + 2 * WALL
KNOB_Y = CHEST_XY[1] - LID_SIZE / 2 + KNOB[1] / 2
KNOB_Z = HEIGHT + LID_T + KNOB[2] / 2
ABOVE_Z = HEIGHT + 0.045
INSIDE = np.array([CHEST_XY[0], CHEST_XY[1], HALF])
ABOVE = np.array([CHEST_XY[0], CHEST_XY[1], ABOVE_Z])
GRASP_DZ = 0.005
"""The solver grasps 5 mm above the block's centre, keeping the finger tips off the table."""


def chest_lid_urdf() -> str:
    wood = (0.55, 0.35, 0.2, 1.0)
    lid = (0.75, 0.55, 0.3, 1.0)
    knob = (0.2, 0.2, 0.2, 1.0)
    o = INNER / 2 + WALL / 2
    full = INNER + 2 * WALL
    base = "".join([
        box_link("wall_front", (WALL, full, HEIGHT), (-o, 0, HEIGHT / 2), wood),
        box_link("wall_back", (WALL, full, HEIGHT), (o, 0, HEIGHT / 2), wood),
        box_link("wall_left", (INNER, WALL, HEIGHT), (0, -o, HEIGHT / 2), wood),
        box_link("wall_right", (INNER, WALL, HEIGHT), (0, o, HEIGHT / 2), wood),
    ])
    lid_link = "".join([
        box_link("lid", (LID_SIZE, LID_SIZE, LID_T), (0, 0, HEIGHT + LID_T / 2 + 0.0005), lid),
        box_link("knob", KNOB, (0, -LID_SIZE / 2 + KNOB[1] / 2, KNOB_Z + 0.0005), knob),
    ])
    return sliding_chest_urdf("lid_chest", base, "lid", lid_link, (0.0, 0.0, HEIGHT + LID_T / 2),
                              ("0.0003", "0.0003", "0.0006"), "lid_slide", LID_OPEN)


class ChestPickAndPlaceEnv(RobotGoalEnv):
    n_subgoals = 4
    distance_threshold = 0.03
    T = 50
    grasping = True
    n_blocks = 1
    has_chest = True
    chest_open = LID_OPEN
    start_gripper = (-0.2, -0.05, 0.12)
    workspace_low = (-0.30, -0.25, 0.015)
    workspace_high = (0.20, 0.30, 0.25)
    block_low = (-0.16, -0.16)
    block_high = (0.06, -0.04)
    inside = INSIDE
    above = ABOVE
    # from the front right, above: the lid, the open chest and the block are all in view
    camera_target = (0.0, 0.0, 0.03)
    camera_distance = 0.6
    camera_yaw = 45.0
    camera_pitch = -45.0

    def _build_scene(self) -> None:
        self.chest = load_urdf_text(self._p, chest_lid_urdf(), [CHEST_XY[0], CHEST_XY[1], 0.0], useFixedBase=True)

    def _reset_scene(self) -> None:
        xy = self.np_random.uniform(self.block_low, self.block_high)
        self.place_block(0, [xy[0], xy[1], HALF])

    def _goals(self):
        block = self.block_pos[0]
        achieved = np.concatenate([[self.joint_pos], block, self.grip_pos, [self.width]])
        g = np.repeat(achieved[None], 4, axis=0)
        g[:, 0] = LID_OPEN
        g[1, 4:7] = block
        g[1, 7] = BLOCK_SIZE
        g[2, 1:4] = ABOVE
        g[2, 4:7] = ABOVE
        g[2, 7] = BLOCK_SIZE
        g[3, 1:4] = INSIDE
        g[3, 4:7] = ABOVE
        g[3, 7] = MAX_WIDTH
        return achieved, g


class ChestPickAndPlaceSolver(ScriptedSolver):
    """Scripted: push the lid's knob open -> over the block -> grasp -> lift -> above the chest -> drop."""

    def act(self, obs) -> np.ndarray:
        p = self.parts(obs)
        grip, width, block, lid = p["grip"], p["width"], p["block0"], p["chest_joint"]
        self.vel = p["grip_vel"]
        knob_side = np.array([CHEST_XY[0], KNOB_Y - KNOB[1] / 2 - 0.034, KNOB_Z + 0.004])
        g = 1.0  # gripper command
        for _ in range(10):
            ph = self.phase
            if ph == 0:  # beside the knob, fingers closed, above the lid
                if np.linalg.norm(grip - knob_side) < 0.01:
                    self.phase = 1
                    continue
                # stay high until over the chest's near edge, then come down beside the knob
                tgt = knob_side if grip[1] > knob_side[1] - 0.06 else knob_side + [0, 0, 0.03]
                d = self.toward(grip, tgt)
            elif ph == 1:  # slide the lid open
                if lid >= LID_OPEN - 0.003:
                    self.phase = 2
                    continue
                d = self.toward(grip, [knob_side[0], knob_side[1] + LID_OPEN + 0.02, knob_side[2]])
            elif ph == 2:  # over the block with the fingers open, coming down on the way
                g = -1.0
                exy = np.linalg.norm(grip[:2] - block[:2])
                if exy < 0.006 and width > MAX_WIDTH - 0.01:
                    self.phase = 3
                    continue
                # finger tips clear of the block's top until right above it
                d = self.toward(grip, [block[0], block[1], max(grip[2], 0.06) if exy > 0.04 else 0.055])
            elif ph == 3:  # down around it
                g = -1.0
                low = block + [0, 0, GRASP_DZ]
                if grip[2] < low[2] + 0.004:
                    self.phase = 4
                    continue
                d = self.toward(grip, low, cap=0.5)
            elif ph == 4:  # close
                self.wait += 1
                if self.wait >= 2 and width < BLOCK_SIZE + 0.004:
                    self.phase = 5
                    self.wait = 0
                    continue
                d = self.toward(grip, block + [0, 0, GRASP_DZ])
            elif ph == 5:  # carry above the chest (rising first, over the wall) and settle there
                if np.linalg.norm(grip - ABOVE) < 0.01 and np.linalg.norm(self.vel) < 0.1:
                    self.phase = 6
                    continue
                far = np.linalg.norm(grip[:2] - ABOVE[:2]) > 0.03
                if grip[2] < HEIGHT + 0.01:
                    d = self.toward(grip, [grip[0], grip[1], ABOVE_Z + 0.03])
                else:
                    d = self.toward(grip, ABOVE + [0, 0, 0.02 * far], gain=0.8)
            else:  # open and hold still above the chest
                g = -1.0
                d = self.toward(grip, ABOVE, gain=0.6)
            return np.array([*d, g], dtype=np.float32)
        return np.array([0.0, 0.0, 0.0, g], dtype=np.float32)
