"""Make the figures the README and the docs show, from the package's own functions.

Run from the repository root: ``python docs/scripts/make_figures.py``.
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


def main() -> None:
    IMAGES.mkdir(parents=True, exist_ok=True)
    standing_frame(IMAGES / "standing.png")
    walking_gif(IMAGES / "walk.gif")


if __name__ == "__main__":
    main()
