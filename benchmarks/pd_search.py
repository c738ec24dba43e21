"""Tune the PD baseline (exo2d.baseline) by a random hill climb on flat ground, and print the best parameters.

    python benchmarks/pd_search.py [--iterations 300] [--seed 3] [--score distance|survival]

Each candidate walks ``--seeds`` episodes of 10 s (env seeds 0 to seeds - 1). "distance" scores
time survived + 3 x distance (capped at 12 m) - 10 per fall; "survival" scores
2 x time survived + 0.5 x distance - 5 per fall.

How the defaults in ``exo2d.baseline.PDConfig`` were found, in three stages:
1. a "distance" climb by an earlier form of this script (3 env seeds, not kept)
   from hand-set offsets read off the learned ``walk`` policy's mean residuals
   (stance hip -0.25, swing hip +0.1, stance ankle +0.2 rad; gains 0, 0.5 m/s, 0.9 Hz);
2. ``--score survival --seed 5 --seeds 5 --iterations 300`` from its best (stopped early; its best came at iteration 8);
3. ``--score survival --seed 6 --iterations 250 --start <stage 2's vector>``:
   stage 2's vector is ``0.801 0.187 0.406 0.448 -0.09 -0.228 0.283 -0.55 0.051 0.5``.
The result walked 10 s without falling on all 8 seeds (3.3-3.7 m) and on seeds
100-109. Paste a printed vector into ``PDConfig.from_vector`` to use it.
"""

from __future__ import annotations

import argparse

import numpy as np

from exo2d.activity import ActivityConfig
from exo2d.baseline import PDConfig, PDWalker, pd_env_options
from exo2d.presets import env_config_from_dict
from exo2d.env import Exo2DEnv

STEP = np.array([0.15, 0.15, 0.3, 0.3, 0.05, 0.2, 0.1, 0.1, 0.1, 0.08])


def episode(config: PDConfig, seed: int, seconds: float = 10.0):
    env_config = env_config_from_dict({**pd_env_options(config), "max_episode_seconds": seconds,
                                       "activity": ActivityConfig(activity="walk", in_observation=False)})
    env = Exo2DEnv(config=env_config)
    walker = PDWalker(env.observation_names, env_config.control_hz, config)
    obs, info = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(walker(obs))
        done = terminated or truncated
    return info["distance"], info["time"], info["fell"]


def score(config: PDConfig, kind: str, seeds: int = 8):
    results = [episode(config, seed) for seed in range(seeds)]
    if kind == "distance":
        return sum(t + 3 * max(-2.0, min(d, 12.0)) - (10 if fell else 0) for d, t, fell in results), results
    return sum(2 * t + 0.5 * max(-2.0, min(d, 12.0)) - (5 if fell else 0) for d, t, fell in results), results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=300)
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--score", choices=("distance", "survival"), default="survival")
    parser.add_argument("--start", type=float, nargs=10, help="start vector (default: PDConfig's)")
    parser.add_argument("--seeds", type=int, default=8, help="env seeds each candidate is scored on (default: 8)")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    current = np.array(args.start) if args.start else PDConfig().vector()
    best, results = score(PDConfig.from_vector(current), args.score, args.seeds)
    print(f"start: score {best:.2f}, (distance, time, fell) {results}")
    for i in range(args.iterations):
        candidate = current + rng.normal(size=10) * STEP
        candidate[9] = np.clip(candidate[9], 0.5, 1.4)
        value, results = score(PDConfig.from_vector(candidate), args.score, args.seeds)
        if value > best:
            current, best = candidate, value
            print(f"{i}: score {best:.2f}  vector {np.round(current, 3).tolist()}  {[(round(d, 2), round(t, 1), f) for d, t, f in results]}",
                  flush=True)
    print("best vector:", np.round(current, 3).tolist())


if __name__ == "__main__":
    main()
