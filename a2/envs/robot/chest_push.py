"""ChestPush: open the chest's sliding front door, get behind the block, push it inside.

Scene: a floorless chest (two side walls, a back wall and a roof over its rear part; the
roof starts 4.5 cm behind the opening so the closed fingers can follow the block in; 12 cm
wide, 10 cm deep, 5 cm tall) stands on the table with its opening towards the robot; a door panel in front of the
opening slides sideways (+y) on a prismatic joint whose motor is off, so only contact
moves it. A knob on the door's robot side lets the closed gripper push it. When the door
reaches its end stop it latches (a position motor then holds it open for the rest of the
episode). One 3 cm block starts on the table between the robot and the chest.

Action (3): end-effector displacement (x 0.05 m); the gripper stays closed.

Observation (26): gripper xyz (3), gripper velocity (3), block xyz (3), block - gripper (3),
block euler angles (3), block linear (3) and angular (3) velocity, door position and velocity (2).

Goal (7): [door position (m, 0 closed .. 0.14 open), block xyz, gripper xyz]. Threshold 0.05.
Subgoals: 0 door open; 1 gripper 3 cm behind the block (on the line from the target inside the
chest through the block, at the block's height); 2 block at the target inside the chest.
"""

from __future__ import annotations

import numpy as np

from a2.envs.robot.base import RobotGoalEnv
from a2.envs.robot.bullet import load_urdf_text
from a2.envs.robot.scene import HALF
from a2.envs.robot.solver import ScriptedSolver
from a2.envs.robot.urdf import box_link, sliding_chest_urdf

# chest geometry (metres); the chest frame origin is the middle of its opening on the table
CHEST_X = 0.06
INNER_W, INNER_D, HEIGHT, WALL = 0.12, 0.10, 0.05, 0.01
ROOF_FROM = 0.045
DOOR_T, DOOR_OPEN = 0.01, 0.14
KNOB = (0.03, 0.015, 0.03)  # depth (x), width (y), height (z)
DOOR_FRONT = CHEST_X - DOOR_T - 0.001  # world x of the door's robot-side face
KNOB_X = DOOR_FRONT - KNOB[0] / 2
KNOB_Y = -(INNER_W / 2 + WALL) + KNOB[1] / 2
KNOB_Z = 0.022
TARGET = np.array([CHEST_X + 0.045, 0.0, HALF])
"""Block target: centred in the opening, 4.5 cm past the opening plane, resting on the table."""


def chest_push_urdf() -> str:
    wood = (0.55, 0.35, 0.2, 1.0)
    door = (0.75, 0.55, 0.3, 1.0)
    knob = (0.2, 0.2, 0.2, 1.0)
    side_len = INNER_D + WALL
    yw = INNER_W / 2 + WALL / 2
    roof_len = INNER_D + WALL - ROOF_FROM
    base = "".join([
        box_link("wall_left", (side_len, WALL, HEIGHT), (side_len / 2, -yw, HEIGHT / 2), wood),
        box_link("wall_right", (side_len, WALL, HEIGHT), (side_len / 2, yw, HEIGHT / 2), wood),
        box_link("wall_back", (WALL, INNER_W + 2 * WALL, HEIGHT), (INNER_D + WALL / 2, 0, HEIGHT / 2), wood),
        box_link("roof", (roof_len, INNER_W + 2 * WALL, WALL),
                 (ROOF_FROM + roof_len / 2, 0, HEIGHT - WALL / 2), wood),
    ])
    dz = HEIGHT - 0.002
    door_link = "".join([
        box_link("door", (DOOR_T, INNER_W + 2 * WALL, dz), (-DOOR_T / 2 - 0.001, 0, 0.001 + dz / 2), door),
        box_link("knob", KNOB, (-DOOR_T - 0.001 - KNOB[0] / 2, KNOB_Y, KNOB_Z), knob),
    ])
    return sliding_chest_urdf("push_chest", base, "door", door_link, (-DOOR_T / 2, 0.0, HEIGHT / 2),
                              ("0.0003", "0.00005", "0.0003"), "door_slide", DOOR_OPEN)


class ChestPushEnv(RobotGoalEnv):
    n_subgoals = 3
    distance_threshold = 0.05
    T = 50
    grasping = False
    n_blocks = 1
    has_chest = True
    start_gripper = (-0.22, -0.16, 0.04)
    workspace_low = (-0.30, -0.25, 0.015)
    workspace_high = (0.15, 0.25, 0.20)
    block_low = (-0.18, -0.04)
    block_high = (-0.06, 0.04)
    door_open = DOOR_OPEN
    chest_open = DOOR_OPEN
    target = TARGET
    # from the front right, low: the door, its knob and the block are all in view
    camera_target = (0.0, -0.03, 0.03)
    camera_distance = 0.6
    camera_yaw = 45.0
    camera_pitch = -40.0

    def _build_scene(self) -> None:
        self.chest = load_urdf_text(self._p, chest_push_urdf(), [CHEST_X, 0.0, 0.0], useFixedBase=True)

    def _reset_scene(self) -> None:
        xy = self.np_random.uniform(self.block_low, self.block_high)
        self.place_block(0, [xy[0], xy[1], HALF])

    def behind_point(self, block: np.ndarray, dist: float = 0.03) -> np.ndarray:
        """The point ``dist`` behind the block, on the far side from the target."""
        d = block[:2] - self.target[:2]
        n = np.linalg.norm(d)
        u = d / n if n > 1e-6 else np.array([-1.0, 0.0])
        return np.array([block[0] + dist * u[0], block[1] + dist * u[1], block[2]])

    def _goals(self):
        block = self.block_pos[0]
        achieved = np.concatenate([[self.joint_pos], block, self.grip_pos])
        g = np.repeat(achieved[None], 3, axis=0)
        g[:, 0] = self.door_open
        g[1, 4:7] = self.behind_point(block)
        g[2, 1:4] = self.target
        return achieved, g


class ChestPushSolver(ScriptedSolver):
    """Scripted: knob -> push the door open -> over and behind the block -> push it in."""

    def _toward(self, grip, target, gain: float = 1.0, cap: float = 1.0) -> np.ndarray:
        return self.toward(grip, target, gain, cap).astype(np.float32)

    def act(self, obs) -> np.ndarray:
        return self.track(self.parts(obs)["grip"], self._act(obs))

    def hold(self, grip: np.ndarray, back) -> np.ndarray:
        """Bring the commanded point back to (just behind) the gripper, so the arm stops."""
        base = self.cmd if self.cmd is not None else grip
        a = (grip + np.asarray(back) - base) / self.env.action_scale
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    def _act(self, obs) -> np.ndarray:
        e = self.env
        p = self.parts(obs)
        grip, block, door = p["grip"], p["block0"], p["chest_joint"]
        self.vel = p["grip_vel"]
        knob_side = np.array([KNOB_X - 0.004, KNOB_Y - KNOB[1] / 2 - 0.04, KNOB_Z])
        for _ in range(6):
            if self.phase == 0:  # to the left of the knob, low
                if np.linalg.norm(grip - knob_side) < 0.01:
                    self.phase = 1
                    continue
                return self._toward(grip, knob_side)
            if self.phase == 1:  # slide the door open, until it latches (unlatched, it slides back
                # shut; at 5 Hz one step can stop short of the latch and leave it there)
                if door >= e.chest_open - e.latch_tolerance:
                    self.phase = 2
                    continue
                return self._toward(grip, [knob_side[0], knob_side[1] + e.door_open + 0.02, KNOB_Z])
            behind = e.behind_point(block, 0.035)
            if self.phase == 2:  # up, clear of the door and the block
                if grip[2] > 0.07:
                    self.phase = 3
                    continue
                return self._toward(grip, [grip[0] - 0.02, grip[1], 0.08])
            if self.phase == 3:  # above the point behind the block
                above = np.array([behind[0], behind[1], 0.08])
                if np.linalg.norm(grip[:2] - above[:2]) < 0.01:
                    self.phase = 4
                    continue
                return self._toward(grip, above)
            if self.phase == 4:  # down behind it
                if grip[2] < 0.025 and np.linalg.norm(grip[:2] - behind[:2]) < 0.012:
                    self.phase = 5
                    continue
                return self._toward(grip, behind, cap=0.6)
            # phase 5: push along the line to the target. The block sticks to the finger pads
            # sideways, so moving the gripper diagonally drags it along; a centring term keeps
            # the gripper right behind the block.
            to_t = e.target[:2] - block[:2]
            dist = np.linalg.norm(to_t)
            u = to_t / (dist + 1e-9)
            if dist < 0.012 or block[0] > e.target[0] - 0.01 or self.phase == 6:
                self.phase = 6  # done: stop and stay
                return self.hold(grip, [-0.004 * u[0], -0.004 * u[1], 0.0])
            contact = block[:2] - 0.026 * u
            step = min(dist, 0.02) * u
            aim = grip[:2] + step + np.array([1.0, 0.4]) * (contact - grip[:2])
            return self._toward(grip, [aim[0], aim[1], 0.02], gain=0.8, cap=0.3)
        return np.zeros(3, dtype=np.float32)
