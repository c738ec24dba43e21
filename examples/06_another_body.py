"""Adapt to another body: the same walker in a smaller and a taller body, and a short fine-tuning run.

Run: python examples/06_another_body.py [--out-dir DIR] [--steps 20000]

Shows: BodyConfig.for_person scaling the exoskeleton to a person's height and mass, the bundled
walker failing in bodies it was not trained for, and `train(..., body=..., init_from="walk")`
starting to fit it to a 1.45 m, 45 kg person (a real fit needs a few hundred thousand steps:
exo2d train --preset walk --height 1.45 --mass 45 --init-from walk). Writes the run's folder.
"""

import argparse
import dataclasses
from pathlib import Path

from exo2d.body import BodyConfig
from exo2d.env import Exo2DEnv
from exo2d.policies import load_policy
from exo2d.rollout import run_episode
from exo2d.train import train


def walk_in(policy, body, seconds=6.0):
    config = dataclasses.replace(policy.env_config, body=body,
                                 reward=policy.env_config.reward.for_legs(body.thigh_length, body.shank_length))
    return run_episode(Exo2DEnv(config=config), policy, seed=0, seconds=seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("exo2d-examples"))
    parser.add_argument("--steps", type=int, default=20_000)
    args = parser.parse_args()

    walker = load_policy("walk")
    for height, mass in ((1.63, 65), (1.45, 45), (1.85, 90)):
        body = BodyConfig.for_person(height, mass, base=walker.env_config.body)
        episode = walk_in(walker, body)
        last = episode.infos[-1]
        end = "fell" if last["fell"] else "fell behind the 0.5 m/s line" if last["too_slow"] else "walked on"
        print(f"{height:.2f} m, {mass} kg (legs {body.thigh_length + body.shank_length:.2f} m): "
              f"{episode.distance:+.2f} m in {last['time']:.1f} s: {end}")
    small = BodyConfig.for_person(1.45, 45, base=walker.env_config.body)
    run = args.out_dir / "walk-small"
    result = train("walk", run, steps=args.steps, seed=0, body=small, init_from="walk", progress_bar=False,
                   checkpoints=1)
    episode = walk_in(load_policy(run), small)
    print(f"after {result.steps:,} steps of fine-tuning for the 1.45 m body: {episode.distance:+.2f} m in "
          f"{episode.infos[-1]['time']:.1f} s")
    print(f"wrote {run / 'policy.zip'}")


if __name__ == "__main__":
    main()
