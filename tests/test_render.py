"""Frames and GIFs, drawn with real matplotlib and written with real Pillow."""

import numpy as np
import pytest
from PIL import Image

from exo2d.env import Exo2DEnv
from exo2d.errors import Exo2DError
from exo2d.render import ANKLE_COLOR, HIP_COLOR, KNEE_COLOR, BipedRenderer, save_gif
from exo2d.rollout import render_gif
from matplotlib.colors import to_rgb


def colour_present(frame, colour, tolerance=12):
    target = np.array(to_rgb(colour)) * 255
    return bool((np.abs(frame.astype(int) - target).max(axis=2) < tolerance).any())


def test_render_gives_an_rgb_frame_with_the_papers_joint_colours():
    env = Exo2DEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (300, 400, 3)
    for colour in (HIP_COLOR, KNEE_COLOR, ANKLE_COLOR):
        assert colour_present(frame, colour)
    env.step(np.zeros(6))
    assert not np.array_equal(frame, env.render())  # the overlay and the pose are redrawn


def test_the_camera_follows_the_pelvis():
    env = Exo2DEnv(render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    for body in env.biped._bodies:
        body.position += (5.0, 0.0)  # move the whole body 5 m forward
    env.step(np.zeros(6))
    after = env.render()
    # The walker stays in view (its joint colours are still drawn).
    assert colour_present(after, HIP_COLOR) and colour_present(after, ANKLE_COLOR)
    assert before.shape == after.shape


def test_render_without_a_mode_warns_and_returns_none():
    env = Exo2DEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_renderer_size_is_configurable():
    env = Exo2DEnv()
    env.reset(seed=0)
    frame = BipedRenderer(width=320, height=200).draw(env.biped.pose(), env.config.terrain)
    assert frame.shape == (200, 320, 3)


def test_save_gif_writes_a_gif_that_reads_back(tmp_path):
    env = Exo2DEnv(render_mode="rgb_array")
    env.reset(seed=0)
    frames = [env.render()]
    for _ in range(9):
        env.step(np.zeros(6))
        frames.append(env.render())
    path = save_gif(frames, tmp_path / "sub" / "walk.gif", fps=10)
    with Image.open(path) as gif:
        assert gif.format == "GIF" and gif.size == (400, 300)
        assert gif.n_frames == 10
        assert gif.info["duration"] == 100
        gif.seek(5)
        shown = np.asarray(gif.convert("RGB"))
    assert np.abs(shown.astype(int) - frames[5].astype(int)).mean() < 3  # one shared palette, little loss
    assert not list(tmp_path.glob("sub/.*tmp"))  # no temporary file left behind


def test_a_30_fps_gif_plays_in_real_time(tmp_path):
    """A GIF keeps durations in 10 ms steps: 33 ms would play as 30 ms, 11 % fast."""
    frames = [np.full((20, 20, 3), 8 * i, dtype=np.uint8) for i in range(30)]
    path = save_gif(frames, tmp_path / "second.gif", fps=30)
    with Image.open(path) as gif:
        total = 0
        for k in range(gif.n_frames):
            gif.seek(k)
            total += gif.info["duration"]
    assert total == 1000  # 30 frames at 30 frames/s: one second


@pytest.mark.parametrize(
    "frames, message",
    [
        ([], "at least one frame"),
        ([np.zeros((10, 10, 3), np.uint8), np.zeros((10, 12, 3), np.uint8)], "frame 1"),
        ([np.zeros((10, 10, 3), np.float32)], "uint8"),
    ],
)
def test_save_gif_refuses_bad_frames(tmp_path, frames, message):
    with pytest.raises(ValueError, match=message):
        save_gif(frames, tmp_path / "x.gif")
    assert not (tmp_path / "x.gif").exists()


def test_render_gif_of_a_builtin_policy(tmp_path):
    episode = render_gif("zero", tmp_path / "zero.gif", seconds=1.0, seed=0)
    assert len(episode.frames) == 31 and not episode.terminated
    with Image.open(tmp_path / "zero.gif") as gif:
        assert gif.n_frames == 31


def test_gait_diagram_draws_both_legs_footfalls_and_ankles(tmp_path):
    from exo2d.render import LEG_COLORS, gait_diagram
    from exo2d.rollout import run_episode

    env = Exo2DEnv()
    episode = run_episode(env, lambda obs: np.zeros(6, dtype=np.float32), seed=0, seconds=1.0)
    out = gait_diagram(episode.infos, tmp_path / "sub" / "gait.png", title="zero torque")
    with Image.open(out) as image:
        pixels = np.asarray(image.convert("RGB")).reshape(-1, 3)
    assert image.size == (700, 360)
    for colour in LEG_COLORS:  # both legs' bars (on their springs, both feet stay down) and curves are drawn
        rgb = np.array([int(colour[i:i + 2], 16) for i in (1, 3, 5)])
        assert (np.abs(pixels.astype(int) - rgb).sum(axis=1) < 10).sum() > 500
    with pytest.raises(Exo2DError, match="at least one step"):
        gait_diagram([], tmp_path / "empty.png")


def test_every_frame_carries_the_key_to_the_legs():
    """Which leg is which: "left leg dark, right leg light", bottom right, below the ground line."""
    from exo2d.poses import draw_pose
    from exo2d.render import LEG_KEY

    frame = draw_pose([0.0] * 6).astype(int)
    corner = frame[-14:, -200:]
    grey = np.all(np.abs(corner - 90) < 40, axis=2).sum()
    assert LEG_KEY == "left leg dark, right leg light" and grey > 100
    assert np.all(frame[-14:, :100] != [90, 90, 90])  # nothing of it on the left, where the feet can be
