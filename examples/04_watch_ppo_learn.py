"""Train the walk preset for a minute and watch what PPO learned at each checkpoint.

Run: python examples/04_watch_ppo_learn.py [--steps N] [--out-dir DIR]

Shows: PPO with gamma = 1 on the walk preset (see docs/reference/training.md); in a minute it
learns to stay up and start stepping; `exo2d train --preset walk` (600k steps, 14-15 minutes on 2 cores
in the learning benchmark) teaches it to walk.
Writes the training folder with its learning curve, checkpoint GIFs and the training montage.
"""

import argparse
from pathlib import Path

from exo2d.train import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=60_000)
    parser.add_argument("--out-dir", type=Path, default=Path("exo2d-examples"))
    args = parser.parse_args()
    folder = args.out_dir / "walk-minute"
    if (folder / "policy.zip").exists():
        raise SystemExit(f"{folder} already holds a run: remove it or pass another --out-dir")
    result = train("walk", folder, steps=args.steps, seed=0, checkpoints=3, gif_seconds=4.0)
    for checkpoint in result.checkpoints:
        print(f"after {checkpoint['steps']:>7,} steps the walker went {checkpoint['distance_m']:+.2f} m in 4 s")
    print(f"trained {result.steps:,} steps in {result.wall_s:.0f} s")
    for name in ("learning_curve.png", "training.gif", "progress.csv"):
        print(f"wrote {folder / name}")


if __name__ == "__main__":
    main()
