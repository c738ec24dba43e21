"""Step the biped with zero torque and print every reward term.

Run: python examples/01_step_the_biped.py [--out-dir DIR]

Shows: the legs alternate every step (case report 2.2), the stance springs hold the body
up, and the six reward terms of eq. (3) add up to the reward. Writes one frame as a PNG.
"""

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np
from PIL import Image

import exo2d


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("exo2d-examples"))
    args = parser.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)

    env = gym.make(exo2d.ENV_ID, render_mode="rgb_array")
    obs, info = env.reset(seed=0)
    print(f"observation: {obs.shape[0]} numbers; first moving leg: {info['next_moving_leg']}")
    print(f"{'step':>4} {'leg':>5} " + " ".join(f"{name:>11}" for name in exo2d.reward.TERM_NAMES) + f" {'reward':>8}")
    posture_penalties = []
    for step in range(1, 11):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        terms = info["reward_terms"]
        print(f"{step:>4} {info['moving_leg']:>5} "
              "" + " ".join(f"{terms[n]:>+11.2f}" for n in terms) + f" {reward:>+8.2f}")
        if terms["posture"] <= -10:
            hip, knee, ankle = env.unwrapped.biped.pose().joints[0 if info["moving_leg"] == "left" else 1]
            posture_penalties.append((step, info["moving_leg"], 1000 * (ankle[0] - knee[0])))
    for step, leg, ahead_mm in posture_penalties:  # not a bug: the case report's rule, read exactly
        print(f"step {step}: posture -10 because the {leg} ankle is {ahead_mm:.0f} mm ahead of its knee "
              f"(R_posture: 'foot ahead of knee' costs 10, even for a straight, standing leg)")
    path = args.out_dir / "frame.png"
    Image.fromarray(env.render()).save(path)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
