"""Base of the scripted solvers of the robot tasks (their ceilings and demonstrations)."""

from __future__ import annotations

import numpy as np


class ScriptedSolver:
    """Base of the scripted solvers: a phase machine over the observation, acting only through
    the env's action interface (displacement commands and the gripper command)."""

    lookahead = 0.04
    """Seconds of gripper velocity to extrapolate when aiming (damps the approach)."""

    def __init__(self, env) -> None:
        self.env = env.unwrapped
        self.reset()

    use_command_model = False
    """Aim from the controller's commanded point, tracked from the solver's own past actions
    (see ``RobotGoalEnv.commanded_point``), instead of extrapolating the gripper's velocity."""

    def reset(self) -> None:
        self.phase = 0
        self.vel = np.zeros(3)
        self.wait = 0
        self.cmd = None

    def parts(self, obs) -> dict[str, np.ndarray | float]:
        """The observation's named parts (``RobotGoalEnv.observation_slices``) as float64; a part
        of one entry (a finger width, the chest's joint) as a float."""
        o = np.asarray(obs["observation"], dtype=np.float64)
        return {k: (float(o[s.start]) if s.stop - s.start == 1 else o[s]) for k, s in self.env.obs_slices.items()}

    def track(self, grip: np.ndarray, action: np.ndarray) -> np.ndarray:
        """Record the commanded point that ``action`` will produce; returns the action."""
        base = self.cmd if self.cmd is not None else grip
        self.cmd = self.env.commanded_point(base, grip, np.clip(action[:3], -1.0, 1.0))
        return action

    def toward(self, grip: np.ndarray, target, gain: float = 1.0, cap: float = 1.0) -> np.ndarray:
        """Displacement action (3) that heads for ``target``, its largest entry capped at ``cap``."""
        if self.use_command_model:
            ahead = self.cmd if self.cmd is not None else grip
        else:
            ahead = grip + self.lookahead * self.vel
        a = gain * (np.asarray(target, dtype=np.float64) - ahead) / self.env.action_scale
        n = np.max(np.abs(a))
        if n > cap:
            a = a * (cap / n)
        return a
