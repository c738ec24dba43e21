"""Roll out the zero and the random policy and write a GIF of each.

Run: python examples/02_render_a_gif.py [--seconds S] [--out-dir DIR]

Shows: with zero torque the stance springs keep the biped standing; random torques make it
fall within a second or two. Both GIFs show the reward terms on every frame.
"""

import argparse
from pathlib import Path

from exo2d.rollout import render_gif


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--out-dir", type=Path, default=Path("exo2d-examples"))
    args = parser.parse_args()
    for policy in ("zero", "random"):
        path = args.out_dir / f"{policy}.gif"
        episode = render_gif(policy, path, seconds=args.seconds, seed=0)
        end = f"fell after {episode.infos[-1]['time']:.1f} s" if episode.terminated else "stood to the end"
        print(f"{policy:>6}: return {episode.total_reward:7.1f}, distance "
              f"{episode.distance:+.2f} m, {end}; wrote {path}")


if __name__ == "__main__":
    main()
