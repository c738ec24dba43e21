"""Where a training's wall time goes: env steps, env resets, SB3's side of a rollout, PPO's update.

Run: ``python benchmarks/train_time.py [--preset quick] [--steps 81920] [--seed 0] [--out runs/train_time]``.
Trains the preset for ``--steps`` steps (a real ``exo2d.train.train``, checkpoints and GIFs included) with timers
around ``Exo2DEnv.step``, ``Exo2DEnv.reset``, SB3's ``DummyVecEnv.step_wait``, ``collect_rollouts`` and
``PPO.train``, and prints each one's seconds and share of the whole. "SB3, collecting" is a rollout's time outside
the envs: the policy's forward passes, VecNormalize, VecMonitor, the rollout buffer. Early in a training the
episodes are short (falls), so resets weigh more than they do later on.
"""

from __future__ import annotations

import argparse
import collections
import shutil
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="quick")
    parser.add_argument("--steps", type=int, default=81_920)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/train_time")
    args = parser.parse_args()

    import stable_baselines3.common.on_policy_algorithm as on_policy
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from exo2d.env import Exo2DEnv
    from exo2d.train import train

    spent: collections.Counter = collections.Counter()

    def timed(owner: type, name: str, key: str) -> None:
        original = getattr(owner, name)

        def wrapper(*call_args, **kwargs):
            start = time.perf_counter()
            try:
                return original(*call_args, **kwargs)
            finally:
                spent[key] += time.perf_counter() - start

        setattr(owner, name, wrapper)

    timed(Exo2DEnv, "step", "env steps")
    timed(Exo2DEnv, "reset", "env resets")
    timed(DummyVecEnv, "step_wait", "vec step")
    timed(on_policy.OnPolicyAlgorithm, "collect_rollouts", "collect")
    timed(PPO, "train", "PPO update")

    out = Path(args.out)
    if out.exists():
        shutil.rmtree(out)
    start = time.perf_counter()
    result = train(args.preset, out, steps=args.steps, seed=args.seed, progress_bar=False)
    total = time.perf_counter() - start
    parts = {
        "env steps": spent["env steps"],
        "env resets": spent["env resets"],
        "DummyVecEnv's own": spent["vec step"] - spent["env steps"] - spent["env resets"],
        "SB3, collecting": spent["collect"] - spent["vec step"],
        "PPO update": spent["PPO update"],
    }
    parts["the rest (setup, checkpoints, GIFs)"] = total - sum(parts.values())
    print(f"{args.preset}, {result.steps:,} steps, seed {args.seed}: {total:.1f} s, {result.steps / total:,.0f} steps/s")
    for name, seconds in parts.items():
        print(f"  {name:38s} {seconds:7.1f} s  {100 * seconds / total:5.1f} %  "
              f"{1e6 * seconds / result.steps:6.0f} us a step")


if __name__ == "__main__":
    main()
