"""``a2 render``: PNG snapshots of the scripted solver solving one episode of a task.

The solver runs one seeded episode that follows the subgoals in order (as an abstract
demonstration does). By default (``--frames subgoals``) it writes the first frame and
the frame where each subgoal is first reached while active, ``DIR/<task>_stepNN.png``,
plus those frames side by side in ``DIR/<task>_strip.png``, each captioned with the
subgoal it shows and its step (for ChestPush: the paper's row of stages). ``--frames all`` writes every step's frame as well
(the strip keeps the key frames only). Earlier ``<task>_step*.png`` files in DIR are
removed first, so DIR always holds one episode. Generic over the goal-env contract: any task
whose env accepts ``render_mode="rgb_array"`` and has a scripted solver works.
Frames are written with Pillow; the captioned strip with matplotlib.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from a2.errors import UsageError

STRIP_GAP = 8
"""White pixels between frames of the strip."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", required=True, help="task short name, e.g. griddoorkey15")
    parser.add_argument("--out", required=True, type=Path, help="directory for the PNGs")
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    parser.add_argument(
        "--frames", choices=("subgoals", "all"), default="subgoals",
        help="subgoals: first frame and each subgoal's first frame (default); all: every step too",
    )
    parser.add_argument(
        "--max-episode-steps", type=int, default=None,
        help="override the task's time limit T (e.g. to finish an episode the solver cannot finish in T)",
    )


def write_png(path: Path, image: np.ndarray) -> None:
    """Write an ``H x W x 3`` (RGB) or ``H x W x 4`` (RGBA) image as a PNG; floats in [0, 1]
    are scaled to 0-255, anything else is clipped to uint8."""
    from PIL import Image

    img = np.asarray(image)
    if img.dtype != np.uint8:
        if np.issubdtype(img.dtype, np.floating) and img.size and img.max() <= 1.0:
            img = img * 255.0
        img = np.clip(img, 0, 255).astype(np.uint8)
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError(f"expected an H x W x 3 or H x W x 4 image, got shape {img.shape}")
    from a2.files import atomic_write

    picture = Image.fromarray(img, "RGB" if img.shape[2] == 3 else "RGBA")
    atomic_write(path, lambda fh: picture.save(fh, format="PNG"), mode="wb")  # never half a PNG


def strip(frames: list[np.ndarray], gap: int = STRIP_GAP) -> np.ndarray:
    """Frames side by side on white, top-aligned, ``gap`` pixels apart."""
    rgb = [np.asarray(f)[..., :3] for f in frames]
    height = max(f.shape[0] for f in rgb)
    width = sum(f.shape[1] for f in rgb) + gap * (len(rgb) - 1)
    out = np.full((height, width, 3), 255, np.uint8)
    x = 0
    for f in rgb:
        out[: f.shape[0], x : x + f.shape[1]] = f
        x += f.shape[1] + gap
    return out


def save_captioned_strip(path: Path, frames: list[np.ndarray], captions: list[str]) -> None:
    """Frames side by side, each under its caption, at about the frames' own resolution."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(frames) != len(captions):
        raise ValueError(f"{len(frames)} frames but {len(captions)} captions")
    h, w = np.asarray(frames[0]).shape[:2]
    width_in = 3.0
    fig, axes = plt.subplots(1, len(frames), squeeze=False,
                             figsize=(width_in * len(frames), width_in * h / w + 0.4))
    for ax, img, text in zip(axes[0], frames, captions):
        ax.imshow(np.asarray(img)[..., :3])
        ax.set_title(text, fontsize=10)
        ax.axis("off")
    fig.subplots_adjust(left=0.005, right=0.995, bottom=0.01, top=1 - 0.4 / (width_in * h / w + 0.4),
                        wspace=0.03)
    fig.savefig(path, dpi=w / width_in)
    plt.close(fig)


@dataclass
class RenderedEpisode:
    images: dict[int, np.ndarray]
    """Frame by step: step 0, each reached subgoal's step and, with ``frames="all"``, every step."""
    reached: dict[int, int]
    """Subgoal index -> step at which it was first reached while active."""
    steps: int
    n_subgoals: int
    success: bool

    @property
    def key_steps(self) -> list[int]:
        """Steps of the strip: the first frame, then each reached subgoal in order."""
        return [0] + sorted(self.reached.values())

    def captions(self, names: tuple[str, ...] | list[str]) -> list[str]:
        """One caption per key step: "start", then "<i+1>. <subgoal name>" with its step."""
        order = sorted(self.reached.items(), key=lambda kv: kv[1])
        return ["start (step 0)"] + [f"{subgoal_label(i, names)} (step {s})" for i, s in order]


def subgoal_label(i: int, names: tuple[str, ...] | list[str]) -> str:
    """How subgoal ``i`` is named wherever a person reads it (strips, the command's output):
    1-based like the figures, with the task's name for it, e.g. "1. door open"."""
    return f"{i + 1}. {names[i] if i < len(names) else f'subgoal {i + 1}'}"


def render_episode(
    task: str, seed: int = 0, frames: str = "subgoals", max_episode_steps: int | None = None
) -> RenderedEpisode:
    """Run the task's solver through one subgoal-following episode and grab frames."""
    from a2.envs import make, make_solver
    from a2.envs.rollout import run_episode

    kwargs: dict[str, Any] = {"render_mode": "rgb_array"}
    if max_episode_steps is not None:
        kwargs["max_episode_steps"] = max_episode_steps
    env = make(task, **kwargs)
    u = env.unwrapped
    solver = make_solver(task, env)
    images: dict[int, np.ndarray] = {}
    reached: dict[int, int] = {}
    active = [0]  # goal index that is active during the next step

    def hook(step: int, obs: dict[str, np.ndarray], info: dict[str, Any]) -> None:
        key = step == 0 or frames == "all"
        if step > 0 and info["is_success"] and active[0] not in reached:
            reached[active[0]] = step
            key = True
        active[0] = u.goal_index
        if key:
            img = env.render()
            if img is None:
                raise RuntimeError(f"task {task!r}: render() returned nothing in rgb_array mode")
            images[step] = np.asarray(img).copy()

    try:
        episode = run_episode(env, solver, seed, follow_subgoals=True, on_step=hook)
    finally:
        env.close()
    return RenderedEpisode(images, reached, episode.steps, int(u.n_subgoals), episode.success)


def run(args: argparse.Namespace) -> int:
    from a2.cli.ceiling import check_task
    from a2.files import folder_problem

    steps = args.max_episode_steps
    # `or` checks lazily, and the output folder last, so a bad flag never leaves a folder behind
    bad_steps = f"--max-episode-steps must be >= 1, got {steps}" if steps is not None and steps < 1 else None
    problem = check_task(args.task) or bad_steps or folder_problem(args.out)
    if problem:
        raise UsageError(problem)  # a2.cli.main reports it as "a2 render: error: ..." (exit 2)
    ep = render_episode(args.task, args.seed, args.frames, args.max_episode_steps)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob(f"{args.task}_step*.png"):  # frames of an earlier run (other seed)
        stale.unlink()
    digits = max(2, len(str(max(ep.images))))
    for step, img in sorted(ep.images.items()):
        write_png(out / f"{args.task}_step{step:0{digits}d}.png", img)
    from a2.envs import TASKS

    strip_path = out / f"{args.task}_strip.png"
    save_captioned_strip(strip_path, [ep.images[s] for s in ep.key_steps], ep.captions(TASKS[args.task].subgoals))
    names = TASKS[args.task].subgoals
    stages = ", ".join(f"{subgoal_label(i, names)} at step {s}" for i, s in sorted(ep.reached.items()))
    print(f"{args.task} (seed {args.seed}): {ep.steps} steps; {stages or 'no subgoal reached'}")
    print(f"wrote {len(ep.images)} frames and {strip_path}")
    if len(ep.reached) < ep.n_subgoals:
        print(
            f"a2 render: warning: the solver reached {len(ep.reached)} of {ep.n_subgoals} subgoals "
            "within the time limit (try another --seed or --max-episode-steps)",
            file=sys.stderr,
        )
    return 0
