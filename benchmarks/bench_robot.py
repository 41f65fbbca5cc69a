"""Cost and solvability of the robot tasks.

Per task it prints: our env step time, the floor (the same scene driven by the bare minimum a
step needs: ``n_substeps`` raw ``stepSimulation`` calls (100 by default) plus one ``calculateInverseKinematics`` call),
their ratio (budget: <= 1.25), the reset cost, and the final-goal success share of the
scripted solver and of uniform random actions over 100 seeded episodes each.

    .venv/bin/python benchmarks/bench_robot.py [--episodes 100] [--tasks chestpush,...]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from a2.envs import make, make_solver
from a2.cli.ceiling import task_rule
from a2.envs.rollout import RandomPolicy, success_share

TASKS = ["chestpush", "chestpickandplace", "blockstack"]


def step_cost(env, steps: int, rng: np.random.Generator) -> tuple[float, list]:
    """Seconds per env step under random actions (resets excluded), and the IK target of every
    step (what ``floor_cost`` replays)."""
    u = env.unwrapped
    total, targets = 0.0, []
    env.reset(seed=0)
    actions = rng.uniform(-1, 1, size=(steps, env.action_space.shape[0])).astype(np.float32)
    for a in actions:
        t = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        total += time.perf_counter() - t
        targets.append((u._target.copy(), a))
        if term or trunc:
            env.reset(seed=len(targets))
    return total / steps, targets


def floor_cost(env, targets: list) -> float:
    """Seconds per step of the bare simulation of the same scene: one IK solve + ``n_substeps`` substeps.

    Replays the IK targets that ``step_cost`` produced, from the same resets, so the arm makes
    the very same motion (pybullet is deterministic), the IK works as hard and the physics sees
    the same contacts. Per step: the IK call, one motor call for the arm (the finger motor call
    as well on grasping tasks) and the ``n_substeps`` ``stepSimulation`` calls; nothing is read back and no
    observation is built.
    """
    import pybullet as p

    u = env.unwrapped
    c = u._raw  # pybullet functions bound to the env's client: the cheapest way to call them
    env.reset(seed=0)
    arm, fingers = list(range(7)), [9, 10]
    forces = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    total = 0.0
    for k, (target, a) in enumerate(targets):
        t = time.perf_counter()
        q = u._ik(target)
        c.setJointMotorControlArray(u.robot, arm, p.POSITION_CONTROL, targetPositions=q[:7], forces=forces,
                                    positionGains=u._kp, velocityGains=u._kd)
        if u.grasping:
            w = 0.02 * (1.0 - float(a[3]))
            c.setJointMotorControlArray(u.robot, fingers, p.POSITION_CONTROL, targetPositions=[w, w],
                                        forces=[u.finger_force] * 2)
        for _ in range(u.n_substeps):
            c.stepSimulation()
        total += time.perf_counter() - t
        if (k + 1) % u.max_episode_steps == 0:  # the env was reset here: do the same
            env.reset(seed=k + 1)
    return total / len(targets)


def reset_cost(env, n: int) -> float:
    t = time.perf_counter()
    for s in range(n):
        env.reset(seed=s)
    return (time.perf_counter() - t) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--steps", type=int, default=1000, help="steps per timing block")
    ap.add_argument("--tasks", default=",".join(TASKS))
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"{'task':<18}{'step ms':>9}{'floor ms':>10}{'ratio':>7}{'reset ms':>10}{'solver':>8}{'random':>8}")
    for task in args.tasks.split(","):
        env = make(task)
        # interleave the two measurements (5 rounds, best of each) so load drifts hit both alike
        ours, floor = [], []
        for _ in range(5):
            t_ours, targets = step_cost(env, args.steps, rng)
            ours.append(t_ours)
            floor.append(floor_cost(env, targets))
        ours_s, floor_s = min(ours), min(floor)
        reset_s = reset_cost(env, 200)
        rule = task_rule(task)  # the figures' rule for the task (the release's on the robot)
        solver = success_share(env, make_solver(task, env), args.episodes, seed=1000, rule=rule)
        rand = success_share(env, RandomPolicy(env, seed=0), args.episodes, seed=1000, rule=rule)
        print(f"{task:<18}{ours_s * 1e3:9.3f}{floor_s * 1e3:10.3f}{ours_s / floor_s:7.2f}"
              f"{reset_s * 1e3:10.3f}{solver:8.2f}{rand:8.2f}", flush=True)
        env.close()


if __name__ == "__main__":
    main()
