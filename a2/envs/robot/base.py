"""Shared scene of the robot tasks: a Franka Panda on a table, Cartesian control through IK.

Frame: the table top is the plane z = 0, the arm's base stands at (-0.6, 0, 0) and the
tasks use the part of the table in front of it (|x|, |y| <= about 0.25). The end effector
is the Panda's ``panda_grasptarget`` link (the point between the finger pads), always
commanded to point straight down with the fingers closing along the world y axis.

One env step = one IK solve + ``n_substeps`` physics steps of 0.002 s: the control period.
Ours is 20 substeps (0.04 s, 25 Hz, the period the 2021 release's ``dt`` names); the release
actually simulated 100 substeps (0.2 s, 5 Hz) per step, and ``n_substeps=100`` builds that
(README, "Differences from the original release", has the measured effect of both).
Every task's observation ends with the commanded point minus the gripper position (3):
the controller's target, which accumulates the displacement actions, is then observed.
The arm is driven by position motors towards the IK solution of
``clip(gripper + 0.05 * action[:3], workspace)``; the gripper command (grasping tasks)
sets the finger opening target: +1 closes, -1 opens fully (8 cm), values between are
proportional.

Models are loaded once in ``__init__``; ``reset`` only moves bodies and joints, so it
costs well under the 5 ms budget. Subclasses build their objects in ``_build_scene``,
place them in ``_reset_scene`` and define the goal layout in ``_goals``.

Neighbours: ``bullet`` (pybullet, quiet, and the bound hot-path client), ``urdf`` (the
chest models as URDF text), ``solver`` (the base of the scripted solvers).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from a2.envs.goal_env import GoalEnvMixin
from a2.envs.robot.bullet import RawClient, bullet_client, p, pybullet_data, quiet_banner

BLOCK_SIZE = 0.03
HALF = BLOCK_SIZE / 2
MAX_WIDTH = 0.08
"""Full finger opening of the Panda gripper (two fingers, 4 cm each)."""

_ARM = list(range(7))
_FINGERS = [9, 10]
_EE = 11
_ARM_FORCE = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
_LOWER = [-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671]
_UPPER = [2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671]
_REST = [0.0, 0.4, 0.0, -2.2, 0.0, 2.6, 0.785]
_DOWN = p.getQuaternionFromEuler([np.pi, 0.0, 0.0])

ROBOT_BASE = (-0.6, 0.0, 0.0)

BLOCK_COLOURS = [(0.85, 0.2, 0.15, 1.0), (0.15, 0.35, 0.85, 1.0), (0.2, 0.7, 0.3, 1.0)]


class RobotGoalEnv(GoalEnvMixin, gym.Env):
    """Base class of the three robot tasks (see the module docstring)."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    # --- set by subclasses -------------------------------------------------------
    n_subgoals: int = 1
    distance_threshold: float = 0.05
    T: int = 50
    grasping: bool = True
    n_blocks: int = 1
    start_gripper = (-0.25, 0.0, 0.15)
    workspace_low = (-0.30, -0.30, 0.015)
    workspace_high = (0.25, 0.30, 0.30)
    has_chest: bool = False
    chest_open: float = 0.0
    """Joint position (m) of the chest's door / lid when fully open (its end stop)."""
    latch_tolerance: float = 0.002
    """The door / lid latches open once within this distance (m) of ``chest_open``."""

    # --- physics ------------------------------------------------------------------
    timestep = 0.002
    n_substeps = 20
    """Physics steps per env step (default; the constructor's ``n_substeps`` overrides it)."""
    action_scale = 0.05
    finger_force = 20.0
    position_gain = 0.1
    max_lead = 0.08

    def __init__(self, render_mode: str | None = None, max_episode_steps: int | None = None,
                 n_substeps: int | None = None) -> None:
        if render_mode not in (None, "human", "rgb_array"):
            raise ValueError(f"render_mode must be None, 'human' or 'rgb_array', not {render_mode!r}")
        if n_substeps is not None:
            if int(n_substeps) != n_substeps or n_substeps < 1:
                raise ValueError(f"n_substeps must be a whole number >= 1, got {n_substeps!r}")
            self.n_substeps = int(n_substeps)
        self.render_mode = render_mode
        self.max_episode_steps = int(max_episode_steps) if max_episode_steps is not None else self.T
        self._connect(p.GUI if render_mode == "human" else p.DIRECT)
        self._build_table_robot_blocks()
        self._build_scene()
        self._solve_start_pose()
        self._make_spaces()

    def _connect(self, mode: int) -> None:
        """One physics client per env, its hot-path calls bound (``RawClient``)."""
        with quiet_banner():
            self._p = bullet_client.BulletClient(connection_mode=mode)
        c = self._p
        self._raw = RawClient(c._client)
        c.resetSimulation()
        c.setAdditionalSearchPath(pybullet_data.getDataPath())
        c.setTimeStep(self.timestep)
        c.setGravity(0, 0, -9.81)
        c.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        if mode == p.GUI:
            c.configureDebugVisualizer(p.COV_ENABLE_GUI, 0)
            c.resetDebugVisualizerCamera(self.camera_distance, self.camera_yaw, self.camera_pitch,
                                         list(self.camera_target))

    def _build_table_robot_blocks(self) -> None:
        c = self._p
        # table: a static 1.1 x 1.0 x 0.05 slab whose top is z = 0, and a floor 0.4 m below it
        # (catches whatever is knocked off the table)
        self.floor = c.createMultiBody(0, c.createCollisionShape(p.GEOM_PLANE), -1, [0.0, 0.0, -0.4])
        half = [0.55, 0.5, 0.025]
        col = c.createCollisionShape(p.GEOM_BOX, halfExtents=half)
        vis = c.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.82, 0.78, 0.72, 1])
        self.table = c.createMultiBody(0, col, vis, [-0.2, 0.0, -0.025])
        c.changeDynamics(self.table, -1, lateralFriction=0.5)

        self.robot = c.loadURDF("franka_panda/panda.urdf", ROBOT_BASE, useFixedBase=True)
        for j in _FINGERS:
            c.changeDynamics(self.robot, j, lateralFriction=1.5, spinningFriction=0.002)
        # couple the fingers like the real gripper's rack: they always move symmetrically
        gear = c.createConstraint(self.robot, _FINGERS[0], self.robot, _FINGERS[1], p.JOINT_GEAR,
                                  [1, 0, 0], [0, 0, 0], [0, 0, 0])
        c.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=50)

        self.blocks = []
        bhalf = [HALF] * 3
        bcol = c.createCollisionShape(p.GEOM_BOX, halfExtents=bhalf)
        for k in range(self.n_blocks):
            bvis = c.createVisualShape(p.GEOM_BOX, halfExtents=bhalf, rgbaColor=BLOCK_COLOURS[k])
            b = c.createMultiBody(0.05, bcol, bvis, [0.0, 0.3 * k, HALF])
            c.changeDynamics(b, -1, lateralFriction=1.0, spinningFriction=0.001, rollingFriction=0.0)
            self.blocks.append(b)

    def _solve_start_pose(self) -> None:
        """Joint configuration of the start pose: solved once here, reused at every reset."""
        c = self._p
        self._ik_kw = dict(
            lowerLimits=_LOWER + [0.0, 0.0],
            upperLimits=_UPPER + [0.04, 0.04],
            jointRanges=[u - lo for u, lo in zip(_UPPER, _LOWER)] + [0.04, 0.04],
            restPoses=_REST + [0.0, 0.0],
        )
        for j, q in enumerate(_REST):
            c.resetJointState(self.robot, j, q)
        for _ in range(40):
            q = self._ik(self.start_gripper)
            for j in _ARM:
                c.resetJointState(self.robot, j, q[j])
        self._start_q = [float(v) for v in q[:7]]
        self._kp = [self.position_gain] * 7
        self._kd = [1.0] * 7
        self._ws_low = np.asarray(self.workspace_low, dtype=np.float64)
        self._ws_high = np.asarray(self.workspace_high, dtype=np.float64)

    def _make_spaces(self) -> None:
        """Action and observation spaces, sized from a first read of the state."""
        n_act = 4 if self.grasping else 3
        self.action_space = gym.spaces.Box(-1.0, 1.0, (n_act,), dtype=np.float32)
        self.goal_index = self.n_subgoals - 1
        self._steps = 0
        self._latched = False
        self._target = np.asarray(self.start_gripper, dtype=np.float64)
        self._read_state()
        obs = self._obs()
        self._last_obs = obs
        gdim = obs["achieved_goal"].shape[0]
        self.goal_dim = gdim
        self.obs_dim = obs["observation"].shape[0]
        self.obs_slices = self.observation_slices()
        assert max(s.stop for s in self.obs_slices.values()) == self.obs_dim, "observation layout out of date"
        box = lambda n: gym.spaces.Box(-np.inf, np.inf, (n,), dtype=np.float32)  # noqa: E731
        self.observation_space = gym.spaces.Dict(
            {"observation": box(self.obs_dim), "achieved_goal": box(gdim), "desired_goal": box(gdim)}
        )

    @property
    def control_period(self) -> float:
        """Simulated seconds per env step (``timestep * n_substeps``)."""
        return self.timestep * self.n_substeps

    def observation_slices(self) -> dict[str, slice]:
        """The named parts of the observation vector, in the order ``_read_state`` and ``_obs``
        write them: gripper position and velocity, finger width and its rate (grasping tasks),
        per block k its position, position relative to the gripper, Euler angles, linear and
        angular velocity, the chest's joint position and velocity, and the commanded point's lead."""
        sizes = [("grip", 3), ("grip_vel", 3)]
        if self.grasping:
            sizes += [("width", 1), ("width_vel", 1)]
        for k in range(self.n_blocks):
            sizes += [(f"block{k}{part}", 3) for part in ("", "_rel", "_euler", "_vel", "_ang_vel")]
        if self.has_chest:
            sizes += [("chest_joint", 1), ("chest_joint_vel", 1)]
        sizes += [("lead", 3)]
        out, at = {}, 0
        for name, n in sizes:
            out[name] = slice(at, at + n)
            at += n
        return out

    # ------------------------------------------------------------------ subclass hooks
    def _build_scene(self) -> None:
        """Load the task's extra models (called once in ``__init__``)."""

    def _park_scene(self) -> None:
        """Move the task's movable parts out of contact (before the contacts are refreshed)."""
        if self.has_chest:
            c = self._p
            c.resetJointState(self.chest, 0, 0.0, 0.0)
            # motor off: contact alone moves the door / lid
            c.setJointMotorControl2(self.chest, 0, p.VELOCITY_CONTROL, targetVelocity=0.0, force=0.0)

    def _reset_scene(self) -> None:
        """Place blocks / reset joints of the task's models for a new episode."""

    def _goals(self) -> tuple[np.ndarray, np.ndarray]:
        """(achieved goal, subgoal goals (n_subgoals x goal_dim)) from the state just read."""
        raise NotImplementedError

    # ------------------------------------------------------------------ helpers
    def _ik(self, target) -> tuple:
        return self._raw.calculateInverseKinematics(
            self.robot, _EE, list(target), _DOWN, maxNumIterations=20, **self._ik_kw
        )

    def commanded_point(self, previous: np.ndarray, grip: np.ndarray, move: np.ndarray) -> np.ndarray:
        """The arm controller's next commanded point (the IK target) after displacement ``move``."""
        target = previous + self.action_scale * move
        target = grip + np.clip(target - grip, -self.max_lead, self.max_lead)
        return np.minimum(np.maximum(target, self._ws_low), self._ws_high)

    def place_block(self, k: int, xyz, yaw: float = 0.0) -> None:
        q = self._p.getQuaternionFromEuler([0.0, 0.0, yaw])
        self._p.resetBasePositionAndOrientation(self.blocks[k], list(xyz), q)
        self._p.resetBaseVelocity(self.blocks[k], [0, 0, 0], [0, 0, 0])

    def _read_state(self) -> None:
        """One batched read of everything the observation and the goals need.

        Builds the flat observation vector (float64) and the views the goals use.
        """
        c = self._raw
        ls = c.getLinkState(self.robot, _EE, computeLinkVelocity=1)
        g = ls[4]
        vals = [*g, *ls[6]]
        if self.grasping:
            (q1, v1, _, _), (q2, v2, _, _) = c.getJointStates(self.robot, _FINGERS)
            self.width = q1 + q2
            vals += (self.width, v1 + v2)
        bpos = []
        for b in self.blocks:
            pos, orn = c.getBasePositionAndOrientation(b)
            lin, ang = c.getBaseVelocity(b)
            vals += (*pos, pos[0] - g[0], pos[1] - g[1], pos[2] - g[2], *c.getEulerFromQuaternion(orn), *lin, *ang)
            bpos.append(pos)
        if self.has_chest:
            self.joint_pos, jv = c.getJointState(self.chest, 0)[:2]
            vals += (self.joint_pos, jv)
        self._obs_vec = np.array(vals)
        self.grip_pos = self._obs_vec[0:3]
        self.block_pos = np.array(bpos)

    def _obs(self) -> dict[str, np.ndarray]:
        achieved, subgoals = self._goals()
        self._achieved = achieved.astype(np.float32)
        self._subgoals = subgoals.astype(np.float32)
        return {
            # the commanded point's lead on the gripper ends the observation: the controller's
            # target accumulates actions (up to max_lead ahead), so without it the effect of an
            # action would depend on a hidden state
            "observation": np.concatenate([self._obs_vec, self._target - self.grip_pos]).astype(np.float32),
            "achieved_goal": self._achieved.copy(),
            "desired_goal": self._subgoals[self.goal_index].copy(),
        }

    def _info(self, obs: dict[str, np.ndarray]) -> dict[str, Any]:
        ok = self.goal_achieved(obs["achieved_goal"], obs["desired_goal"])
        return {"is_success": float(ok), "subgoal_goals": self._subgoals.copy()}

    # ------------------------------------------------------------------ contract
    def subgoal_goal(self, i: int) -> np.ndarray:
        return self._subgoals[self.check_goal_index(i)].copy()

    def set_goal_index(self, i: int) -> dict[str, np.ndarray]:
        self.goal_index = self.check_goal_index(i)
        return {
            "observation": self._last_obs["observation"].copy(),
            "achieved_goal": self._achieved.copy(),
            "desired_goal": self._subgoals[self.goal_index].copy(),
        }

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        goal_index = self.check_goal_index(options.get("goal_index", self.n_subgoals - 1))
        c = self._p
        # park the movable bodies far apart first, so that no contact of the last episode
        # survives into this one (same seed => same episode, whatever ran before)
        for k, b in enumerate(self.blocks):
            c.resetBasePositionAndOrientation(b, [3.0 + k, 3.0, 1.0], [0, 0, 0, 1])
        for j, q in enumerate(self._start_q):
            c.resetJointState(self.robot, j, q, 0.0)
        self._park_scene()
        c.performCollisionDetection()
        c.setJointMotorControlArray(self.robot, _ARM, p.POSITION_CONTROL, targetPositions=self._start_q,
                                    forces=_ARM_FORCE)
        w0 = 0.0 if not self.grasping else MAX_WIDTH / 2
        for j in _FINGERS:
            c.resetJointState(self.robot, j, w0, 0.0)
        c.setJointMotorControlArray(self.robot, _FINGERS, p.POSITION_CONTROL, targetPositions=[w0, w0],
                                    forces=[self.finger_force] * 2)
        self._latched = False
        self._target = np.asarray(self.start_gripper, dtype=np.float64)
        self._reset_scene()
        self._steps = 0
        self.goal_index = goal_index
        self._read_state()
        obs = self._obs()
        self._last_obs = obs
        return obs, self._info(obs)

    def step(self, action):
        c = self._raw
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        # the commanded point moves by 0.05 m per unit action; it may lead the gripper by at most
        # max_lead per axis (so a blocked arm does not wind up) and stays inside the workspace box
        target = self.commanded_point(self._target, self.grip_pos, a[:3])
        self._target = target
        q = self._ik(target)
        c.setJointMotorControlArray(self.robot, _ARM, p.POSITION_CONTROL, targetPositions=q[:7],
                                    forces=_ARM_FORCE, positionGains=self._kp, velocityGains=self._kd)
        if self.grasping:
            half_w = 0.25 * MAX_WIDTH * (1.0 - a[3])
            c.setJointMotorControlArray(self.robot, _FINGERS, p.POSITION_CONTROL,
                                        targetPositions=[half_w, half_w], forces=[self.finger_force] * 2)
        for _ in range(self.n_substeps):
            c.stepSimulation()
        self._steps += 1
        self._read_state()
        self._after_step()
        obs = self._obs()
        self._last_obs = obs
        info = self._info(obs)
        reward = info["is_success"] - 1.0
        truncated = self._steps >= self.max_episode_steps
        return obs, reward, False, truncated, info

    def _after_step(self) -> None:
        """Task logic after the physics of a step: the chests' latch.

        Once the door / lid reaches its end stop (within ``latch_tolerance``) a position motor holds it there
        for the rest of the episode, like a latch would.
        """
        if self.has_chest and not self._latched and self.joint_pos >= self.chest_open - self.latch_tolerance:
            self._latched = True
            self._p.setJointMotorControl2(self.chest, 0, p.POSITION_CONTROL, targetPosition=self.chest_open,
                                          force=200.0)

    # ------------------------------------------------------------------ rendering
    camera_target = (-0.08, 0.0, 0.03)
    camera_distance = 0.9
    camera_yaw = 20.0
    camera_pitch = -55.0

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        c = self._p
        w, h = 480, 360
        view = c.computeViewMatrixFromYawPitchRoll(
            list(self.camera_target), self.camera_distance, self.camera_yaw, self.camera_pitch, 0.0, 2
        )
        proj = c.computeProjectionMatrixFOV(50.0, w / h, 0.05, 5.0)
        img = c.getCameraImage(w, h, view, proj, renderer=p.ER_TINY_RENDERER,
                               lightDirection=[0.4, -0.6, 1.0], shadow=0)
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (h, w, 4))
        return rgba[:, :, :3].copy()

    def close(self) -> None:
        if getattr(self, "_p", None) is not None:
            try:
                self._p.disconnect()
            except p.error:
                pass
            self._p = None
