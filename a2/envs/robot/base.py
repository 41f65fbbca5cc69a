"""Base env of the robot tasks: a Franka Panda on a table, Cartesian control through IK.

One env step = one IK solve + ``n_substeps`` physics steps of 0.002 s: the control period.
The default is the 2021 release's: 100 substeps (0.2 s, 5 Hz), which its code simulated
although its ``dt`` named 0.04 s. ``n_substeps=20`` builds that 0.04 s step (25 Hz), this
artifact's default until early learning was measured at both (README, "Differences from the
original release": at 5 Hz ChestPush DDPG learns within one epoch what it had not learnt in
three at 25 Hz).
Every task's observation ends with the commanded point minus the gripper position (3):
the controller's target, which accumulates the displacement actions, is then observed.
The arm is driven by position motors towards the IK solution of
``clip(gripper + 0.05 * action[:3], workspace)``; the gripper command (grasping tasks)
sets the finger opening target: +1 closes, -1 opens fully (8 cm), values between are
proportional.

Models are loaded once in ``__init__``; ``reset`` only moves bodies and joints, so it
costs well under the 5 ms budget. Subclasses build their objects in ``_build_scene``,
place them in ``_reset_scene`` and define the goal layout in ``_goals``.

Neighbours: ``bullet`` (pybullet, quiet, and the bound hot-path client), ``scene`` (the
table, the blocks, the camera), ``panda`` (the arm: its model, start pose and motor
commands), ``observation`` (the observation's layout and the batched state read), ``urdf``
(the chest models as URDF text), ``solver`` (the base of the scripted solvers).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from a2.envs.goal_env import GoalEnvMixin
from a2.envs.robot import panda, scene
from a2.envs.robot.bullet import connect, p
from a2.envs.robot.observation import observation_layout, read_state
from a2.envs.robot.panda import MAX_WIDTH, ROBOT_BASE
from a2.envs.robot.scene import BLOCK_COLOURS, BLOCK_SIZE, HALF

# The scene's and the arm's constants lived here before the split; they are still imported
# from here (the tasks' modules, users).
__all__ = ["BLOCK_COLOURS", "BLOCK_SIZE", "HALF", "MAX_WIDTH", "ROBOT_BASE", "RobotGoalEnv"]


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
    n_substeps = 100
    """Physics steps per env step (default, the release's; the constructor's ``n_substeps``
    overrides it)."""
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
        self._p, self._raw = connect(render_mode == "human", self.timestep,
                                     (self.camera_distance, self.camera_yaw, self.camera_pitch, self.camera_target))
        # body ids follow the order of creation: floor, table, arm, blocks, then the task's models
        self.floor, self.table = scene.build_table(self._p)
        self.robot = panda.load_panda(self._p)
        self.blocks = scene.make_blocks(self._p, self.n_blocks)
        self._build_scene()
        self._solve_start_pose()
        self._make_spaces()

    def _solve_start_pose(self) -> None:
        """Joint configuration of the start pose (solved once here, reused at every reset) and
        the arm controller's settings."""
        self._ik_kw = panda.ik_options()
        self._start_q = panda.solve_start_pose(self._p, self.robot, self.start_gripper, self._ik)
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
        """The named parts of the observation vector (``observation.observation_layout``)."""
        return observation_layout(self.grasping, self.n_blocks, self.has_chest)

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
        return panda.solve_ik(self._raw, self.robot, target, self._ik_kw)

    def commanded_point(self, previous: np.ndarray, grip: np.ndarray, move: np.ndarray) -> np.ndarray:
        """The arm controller's next commanded point (the IK target) after displacement ``move``."""
        target = previous + self.action_scale * move
        target = grip + np.clip(target - grip, -self.max_lead, self.max_lead)
        return np.minimum(np.maximum(target, self._ws_low), self._ws_high)

    def place_block(self, k: int, xyz, yaw: float = 0.0) -> None:
        scene.place_block(self._p, self.blocks[k], xyz, yaw)

    def _read_state(self) -> None:
        """One batched read of everything the observation and the goals need (``read_state``):
        the flat observation vector (float64) and the views the goals use."""
        state = read_state(self._raw, self.robot, self.blocks, self.grasping, self.chest if self.has_chest else None)
        if self.grasping:
            self.width = state.width
        if self.has_chest:
            self.joint_pos = state.chest_joint
        self._obs_vec = state.vector
        self.grip_pos = self._obs_vec[0:3]
        self.block_pos = state.block_pos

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
        # park the movable bodies out of contact first (``scene.park_blocks`` says why), then
        # refresh the contacts before anything is placed
        scene.park_blocks(c, self.blocks)
        panda.place_arm(c, self.robot, self._start_q)
        self._park_scene()
        c.performCollisionDetection()
        w0 = 0.0 if not self.grasping else MAX_WIDTH / 2
        panda.hold_start_pose(c, self.robot, self._start_q, w0, self.finger_force)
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
        panda.drive_arm(c, self.robot, self._ik(target), self._kp, self._kd)
        if self.grasping:
            panda.drive_fingers(c, self.robot, a[3], self.finger_force)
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
        return scene.camera_image(self._p, self.camera_target, self.camera_distance, self.camera_yaw,
                                  self.camera_pitch)

    def close(self) -> None:
        if getattr(self, "_p", None) is not None:
            try:
                self._p.disconnect()
            except p.error:
                pass
            self._p = None
