"""``a2 render``: PNG snapshots of a solved episode, through the ``a2`` command."""

from __future__ import annotations

import numpy as np
import pytest

from a2 import cli
from a2.render import STRIP_GAP, render_episode, strip, write_png


def a2_main(monkeypatch, argv):
    """The real ``a2`` entry point (it imports only the chosen subcommand's module)."""
    return cli.main(argv)


def read_png(path) -> np.ndarray:
    """The PNG's pixels, decoded by Pillow (which also checks its chunks' CRCs)."""
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "PNG"
        return np.asarray(im)


def test_png_round_trip_and_matplotlib_reads_it(tmp_path):
    img = np.random.default_rng(0).integers(0, 256, (5, 7, 3), dtype=np.uint8)
    write_png(tmp_path / "a.png", img)
    np.testing.assert_array_equal(read_png(tmp_path / "a.png"), img)
    import matplotlib.image

    back = matplotlib.image.imread(tmp_path / "a.png")
    np.testing.assert_array_equal((back[..., :3] * 255).round().astype(np.uint8), img)
    with pytest.raises(ValueError):
        write_png(tmp_path / "b.png", np.zeros((4, 4)))


def test_png_keeps_alpha_and_scales_float_images(tmp_path):
    rgba = np.random.default_rng(1).integers(0, 256, (3, 4, 4), dtype=np.uint8)
    write_png(tmp_path / "rgba.png", rgba)
    np.testing.assert_array_equal(read_png(tmp_path / "rgba.png"), rgba)
    write_png(tmp_path / "f.png", np.array([[[0.0, 0.5, 1.0]]]))   # floats in [0, 1] are scaled
    np.testing.assert_array_equal(read_png(tmp_path / "f.png"), [[[0, 127, 255]]])
    write_png(tmp_path / "g.png", np.array([[[-3.0, 2.0, 300.0]]]))  # other values are clipped
    np.testing.assert_array_equal(read_png(tmp_path / "g.png"), [[[0, 2, 255]]])


def test_strip_puts_frames_side_by_side():
    a = np.zeros((4, 3, 3), np.uint8)
    b = np.full((2, 5, 3), 7, np.uint8)
    s = strip([a, b])
    assert s.shape == (4, 3 + STRIP_GAP + 5, 3)
    assert (s[:, 3 : 3 + STRIP_GAP] == 255).all() and (s[:2, -5:] == 7).all() and (s[2:, -5:] == 255).all()


def test_render_cli_subgoal_frames(tmp_path, monkeypatch, capsys):
    out = tmp_path / "frames"
    rc = a2_main(monkeypatch, ["render", "--task", "griddoorkey15", "--out", str(out), "--seed", "0"])
    assert rc == 0
    ep = render_episode("griddoorkey15", seed=0)
    assert sorted(ep.reached) == [0, 1, 2]  # the solver reaches every subgoal of this seed
    steps = ep.key_steps
    assert steps[0] == 0 and steps == sorted(steps) and len(set(steps)) == 4
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == sorted([f"griddoorkey15_step{s:02d}.png" for s in steps] + ["griddoorkey15_strip.png"])
    frames = [read_png(out / f"griddoorkey15_step{s:02d}.png") for s in steps]
    for f, s in zip(frames, steps):
        assert f.shape == (15 * 32, 15 * 32, 3)
        np.testing.assert_array_equal(f, ep.images[s])
    assert len({f.tobytes() for f in frames}) == 4  # every stage looks different
    import matplotlib.image

    captioned = matplotlib.image.imread(out / "griddoorkey15_strip.png")
    assert captioned.shape[1] >= 4 * 15 * 32 * 0.95 and captioned.shape[0] > 15 * 32  # frames + captions
    assert ep.captions(("key", "door", "goal")) == [
        "start (step 0)", *[f"{i + 1}. {n} (step {ep.reached[i]})" for i, n in enumerate(("key", "door", "goal"))]]
    # the command's output names the subgoals as the strip's captions do
    assert f"3. goal at step {ep.reached[2]}" in capsys.readouterr().out


def test_render_frames_show_the_stages():
    """Key frames: key drawn, then picked up (agent on its cell), then the agent in the open doorway."""
    from a2.envs import make

    ep = render_episode("griddoorkey15", seed=3)
    env = make("griddoorkey15")
    env.reset(seed=3)
    (kx, ky), (dx, dy), (gx, gy) = env.key_pos, env.door_pos, env.goal_pos

    def tile(img, x, y):
        return img[y * 32 : (y + 1) * 32, x * 32 : (x + 1) * 32].astype(int)

    def count(t, rgb):  # pixels close to a colour
        return int((np.abs(t - np.array(rgb)).sum(axis=-1) < 60).sum())

    first, after_key, after_door, end = (ep.images[s] for s in ep.key_steps)
    yellow, red, green = (255, 255, 0), (255, 0, 0), (0, 255, 0)
    assert count(tile(first, kx, ky), yellow) > 20 and count(tile(first, kx, ky), red) == 0
    assert count(tile(after_key, kx, ky), yellow) == 0 and count(tile(after_key, kx, ky), red) > 20
    assert count(tile(first, dx, dy), yellow) > 200  # locked door: a filled yellow tile
    assert count(tile(after_door, dx, dy), red) > 20 and count(tile(after_door, dx, dy), yellow) < 200
    assert count(tile(end, gx, gy), red) > 20 and count(tile(first, gx, gy), green) > 500


def test_render_cli_all_frames(tmp_path, monkeypatch):
    out = tmp_path / "all"
    rc = a2_main(monkeypatch, ["render", "--task", "griddoorkey15", "--out", str(out), "--frames", "all"])
    assert rc == 0
    ep = render_episode("griddoorkey15", seed=0)
    steps = sorted(int(p.stem.split("_step")[1]) for p in out.glob("griddoorkey15_step*.png"))
    assert steps == list(range(ep.steps + 1))
    assert (out / "griddoorkey15_strip.png").exists()


def test_render_cli_replaces_frames_of_an_earlier_run(tmp_path, monkeypatch):
    (tmp_path / "griddoorkey15_step99.png").write_bytes(b"old")
    (tmp_path / "keep.png").write_bytes(b"other")
    assert a2_main(monkeypatch, ["render", "--task", "griddoorkey15", "--out", str(tmp_path)]) == 0
    assert not (tmp_path / "griddoorkey15_step99.png").exists() and (tmp_path / "keep.png").exists()


def test_render_cli_bad_task(tmp_path, monkeypatch, capsys):
    rc = a2_main(monkeypatch, ["render", "--task", "griddoorkey99", "--out", str(tmp_path / "x")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "unknown task 'griddoorkey99'" in err and "griddoorkey15" in err
    assert not (tmp_path / "x").exists()


def test_render_warns_when_the_time_limit_cuts_the_episode(tmp_path, monkeypatch, capsys):
    rc = a2_main(monkeypatch, ["render", "--task", "griddoorkey15", "--out", str(tmp_path),
                               "--max-episode-steps", "3"])
    assert rc == 0
    assert "warning" in capsys.readouterr().err
    assert (tmp_path / "griddoorkey15_step00.png").exists() and (tmp_path / "griddoorkey15_strip.png").exists()


@pytest.mark.parametrize("kind", ["existing file", "under a file", "under /proc"])
def test_render_cli_out_that_cannot_be_a_folder(tmp_path, monkeypatch, capsys, kind):
    afile = tmp_path / "afile"
    afile.write_bytes(b"keep")
    out = {"existing file": afile, "under a file": afile / "sub", "under /proc": "/proc/a2-no-such"}[kind]
    rc = a2_main(monkeypatch, ["render", "--task", "griddoorkey15", "--out", str(out)])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith(f"a2 render: error: --out {out}")
    assert ("is an existing file, not a folder" if kind == "existing file" else "cannot create or write") in err
    assert afile.read_bytes() == b"keep"
