"""Make the figures the README and the docs show, from the package's own functions and commands.

Run from the repository root: ``python docs/scripts/make_figures.py`` (about a minute), or
``python docs/scripts/make_figures.py --train`` to also train the ``quick`` preset for the
learning curve and the training montage (about 5 minutes on 2 cores).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from exo2d.env import Exo2DEnv

IMAGES = Path(__file__).resolve().parents[1] / "images"


def standing_frame(path: Path) -> None:
    """The biped after one second of zero torque, held by the stance springs."""
    env = Exo2DEnv(render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.zeros(6))
    Image.fromarray(env.render()).save(path, optimize=True)
    print(f"wrote {path}")


def walking_gif(path: Path, seconds: float = 6.0) -> None:
    """The bundled walk policy (what `exo2d demo` draws)."""
    from exo2d.rollout import render_gif

    episode = render_gif("walk", path, seconds=seconds, seed=0)
    print(f"wrote {path}: {episode.distance:.2f} m in {seconds:g} s")


def gait_figure(path: Path, seconds: float = 8.0) -> None:
    """The bundled walk policy's footfall pattern and ankles (exo2d.render.gait_diagram)."""
    from exo2d.policies import load_policy
    from exo2d.render import gait_diagram
    from exo2d.rollout import run_episode

    policy = load_policy("walk")
    episode = run_episode(policy.make_env(), policy, seed=0, seconds=seconds)
    gait_diagram(episode.infos, path, title="the bundled walk: step-through, even steps")
    print(f"wrote {path}")


def gait_lab_figures(seconds: float = 8.0) -> None:
    """`exo2d plot gait walk` and `exo2d plot rewards` of walk, case-report and har-walk (exo2d.plots)."""
    from exo2d.plots import gait_figure, reward_figure
    from exo2d.rollout import roll_out

    walk = roll_out("walk", seconds=seconds)
    gait_figure(walk.infos, IMAGES / "gait_lab_walk.png", title=f"the bundled walk: {seconds:g} s from seed 0")
    for name in ("walk", "case-report", "har-walk"):
        episode = roll_out(name, seconds=seconds)
        path = IMAGES / f"rewards_{name.replace('-', '_')}.png"
        reward_figure(episode.infos, path, title=f"the bundled {name}: {seconds:g} s from seed 0")
        print(f"wrote {path}")


GALLERY = (
    ("standing straight", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ("right leg lifted, left on the ground", [0.0, 0.0, 0.0, 0.6, -0.9, 0.1]),
    ("a normal step: the knee extends before heel strike", [-0.25, -0.05, 0.1, 0.35, -0.1, 0.0]),
    ("knee above the hip", [0.0, 0.0, 0.0, 2.0, -0.3, 0.0]),
    ("knee bent backwards (outside its range)", [0.0, 0.0, 0.0, -0.4, 0.9, 0.0]),
    ("foot ahead of the knee", [0.0, 0.0, 0.0, 0.9, -0.2, 0.0]),
)
"""(caption, joint angles) of the reward gallery: the case report's Figures 2-3; the right leg is the moving leg."""


def reward_gallery(path: Path) -> None:
    """Still postures with their reward terms, positive ones first (the case report's Figures 2-3)."""
    from exo2d.poses import draw_pose, pose_terms

    scored = sorted(GALLERY, key=lambda item: -pose_terms(item[1])[0].total)
    frames = [draw_pose(angles, caption=f"{caption}: R = "
                                        f"{pose_terms(angles)[0].total:+.1f}") for caption, angles in scored]
    h, w, _ = frames[0].shape
    columns = 2
    rows = (len(frames) + columns - 1) // columns
    sheet = np.full((rows * h, columns * w, 3), 255, dtype=np.uint8)
    for i, frame in enumerate(frames):
        r, c = divmod(i, columns)
        sheet[r * h:(r + 1) * h, c * w:(c + 1) * w] = frame
    Image.fromarray(sheet).save(path, optimize=True)
    print(f"wrote {path}: " + ", ".join(f"{caption} {pose_terms(a)[0].total:+.1f}" for caption, a in scored))


def policy_gif(name: str, path: Path, seconds: float = 8.0) -> None:
    """A bundled policy, as `exo2d render NAME --seconds S` draws it."""
    from exo2d.rollout import render_gif

    episode = render_gif(name, path, seconds=seconds, seed=0)
    print(f"wrote {path}: {name}, {episode.distance:+.2f} m in {episode.infos[-1]['time']:.1f} s")


def har_walk_gif(path: Path) -> None:
    """The bundled har-walk policy through the shipped IMU schedule, as `exo2d har-walk --gif` draws it."""
    from exo2d.cli import main as exo2d

    exo2d(["har-walk", "--gif", str(path), "--frame-every", "3"])  # the whole schedule, as tutorial 5's command


def climb_gif(path: Path, work: Path) -> None:
    """The bundled ``stairs`` policy up the compare's 15 cm stairs, told what the shipped ``svm-stream`` HAR model
    streams every 0.2 s (the compare's stairs-up row: "walk" until the first label at 0.63 s), as `exo2d har-walk
    up.csv --compared --policy stairs --har svm-stream --hop 0.2` draws it."""
    from exo2d.cli import main as exo2d
    from exo2d.imu import make_schedule

    work.mkdir(parents=True, exist_ok=True)
    schedule = make_schedule(work / "stairs_up.csv", (("stairs_up", 11.0),), subject=7, seed=1000)
    exo2d(["har-walk", str(schedule), "--compared", "--policy", "stairs", "--har", "svm-stream", "--hop", "0.2",
           "--seconds", "10", "--seed", "1000", "--frame-every", "3", "--gif", str(path)])


def pd_gif(path: Path, seconds: float = 8.0) -> None:
    """The PD baseline on flat ground."""
    from exo2d.activity import ActivityConfig
    from exo2d.baseline import PDWalker, pd_env_options
    from exo2d.env import observation_names
    from exo2d.presets import env_config_from_dict
    from exo2d.rollout import render_gif

    config = env_config_from_dict({**pd_env_options(), "activity": ActivityConfig(activity="walk",
                                                                                  in_observation=False)})
    walker = PDWalker(observation_names(config), config.control_hz)
    episode = render_gif(walker, path, seconds=seconds, seed=0, config=config)
    print(f"wrote {path}: the PD baseline, {episode.distance:+.2f} m in {episode.infos[-1]['time']:.1f} s")


def training_figures(folder: Path) -> None:
    """Train `quick` (exo2d train --preset quick) and copy its learning curve and montage."""
    import shutil

    from exo2d.train import train  # imports torch and Stable-Baselines3

    run = folder / "quick"
    if not (run / "policy.zip").exists():
        train("quick", run, seed=0)
    shutil.copy(run / "learning_curve.png", IMAGES / "learning_curve.png")
    from PIL import ImageSequence

    from exo2d.render import save_gif

    with Image.open(run / "training.gif") as gif:  # every other frame, at 15 frames/s: half the file
        frames = [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(gif)][::2]
    save_gif(frames, IMAGES / "training.gif", fps=15)
    print(f"wrote {IMAGES / 'learning_curve.png'} and {IMAGES / 'training.gif'} from {run}")


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--train", action="store_true", help="also train 'quick' for the learning curve and montage")
    parser.add_argument("--runs", type=Path, default=Path("runs/docs"), help="where --train trains, and the climbing "
                                                                             "GIF's IMU schedule goes (default: runs/docs)")
    args = parser.parse_args()
    IMAGES.mkdir(parents=True, exist_ok=True)
    standing_frame(IMAGES / "standing.png")
    walking_gif(IMAGES / "walk.gif")
    gait_figure(IMAGES / "gait_walk.png")
    gait_lab_figures()
    reward_gallery(IMAGES / "reward_gallery.png")
    policy_gif("case-report", IMAGES / "case_report.gif")
    pd_gif(IMAGES / "pd_baseline.gif")
    har_walk_gif(IMAGES / "har_walk.gif")
    climb_gif(IMAGES / "climb_stairs.gif", args.runs)
    if args.train:
        training_figures(args.runs)


if __name__ == "__main__":
    main()
