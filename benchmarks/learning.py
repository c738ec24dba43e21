"""Learning benchmark: train `walk` and `quick` from scratch for 3 seeds each, with SB3-default PPO on
BipedalWalker-v3 as an fps baseline in the same run.

Run: ``python benchmarks/learning.py [--presets walk,quick] [--seeds 0,1,2] [--out runs/bench]``
(4 to 5 minutes per seed of either preset alone on 2 cores, about 30 in all; two benchmarks side by side
halve each one's speed, and the host's own speed varies: read the baseline's fps beside each preset's times). Prints, per run:
the steps and wall time at which a deterministic checkpoint rollout first walked the preset's
walking distance, the final evaluation over 3 episodes of 20 s on env seeds 2000-2002 (never used
while tuning): distance, speed, fall rate, step frequency, foot slip, clearance, the gait-lab
symmetry measures of ``exo2d.gait`` and which of ``gait.WALK_TARGETS`` the run missed; PPO's fps
(the median over rollouts; ``run_fps`` counts the checkpoints' rollouts and GIFs too); then per
preset the medians, the mean and spread over seeds, whether *every* seed met every target within
the preset's wall-time limit, and PPO fps against the median of the baseline's measurements (one
before each preset's runs, one after the last).
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import time
from pathlib import Path

from exo2d import gait
from exo2d.policies import load_policy
from exo2d.presets import get_preset
from exo2d.train import train


GAIT_KEYS = ("step_length_left_m", "step_length_right_m", "step_length_symmetry_pct", "step_time_symmetry_pct",
             "double_support_fraction", "flight_fraction", "step_through", "speed_cv_pct", "min_speed_ratio")
"""The gait-lab measures of ``exo2d.gait`` in every row."""
WALL_LIMIT_S = {"walk": 300.0, "quick": 150.0}
"""Training wall time a preset must stay within on 2 cores (s)."""


def _rounded(value):
    return round(value, 3) if isinstance(value, float) else value


def baseline_fps(steps: int = 20_000) -> float:
    """Steps per second of SB3-default PPO (n_envs 1, 2048 / 64 / 10) on BipedalWalker-v3."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    model = PPO("MlpPolicy", gym.make("BipedalWalker-v3"), device="cpu", seed=0, verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    return model.num_timesteps / (time.perf_counter() - start)


def check_baseline() -> None:
    """Exit with one line, before any training, if BipedalWalker-v3 cannot be made (it needs Box2D and pygame)."""
    import gymnasium as gym
    from gymnasium.error import DependencyNotInstalled

    try:
        gym.make("BipedalWalker-v3").close()
    except DependencyNotInstalled as error:
        raise SystemExit(f"learning.py: the fps baseline, BipedalWalker-v3, cannot be made ({error}); "
                         "pip install 'exo2d[bench]'") from None


def ppo_fps(folder: Path) -> float:
    """PPO's steps per second: the median over rollouts in ``progress.csv`` (a checkpoint's GIF makes its rollout an
    outlier)."""
    with open(folder / "progress.csv") as handle:
        return statistics.median(float(r["fps"]) for r in csv.DictReader(handle))


def first_walk(folder: Path, threshold: float):
    """(steps, wall_s) of the first checkpoint whose rollout walked ``threshold`` metres, else (None, None)."""
    with open(folder / "progress.csv") as handle:
        walls = {int(r["steps"]): float(r["wall_s"]) for r in csv.DictReader(handle)}
    for checkpoint in sorted((folder / "checkpoints").glob("steps_*")):
        steps = int(checkpoint.name.split("_")[1])
        policy = load_policy(checkpoint)
        result = gait.evaluate(policy, policy.make_env(), episodes=1, seed=1000)
        if result["mean_distance_m"] >= threshold and result["fall_rate"] == 0:
            wall = min((w for s, w in walls.items() if s >= steps), default=None)
            return steps, wall
    return None, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", default="walk,quick")
    parser.add_argument("--seeds", default="0,1,2")
    parser.add_argument("--out", default="runs/bench")
    parser.add_argument("--baseline-steps", type=int, default=20_000)
    args = parser.parse_args()
    check_baseline()

    # The baseline is measured before each preset's runs and after the last: one 20k-step measurement
    # moved by 10-45 % on a shared 2-core machine, so the ratios use the median of all of them.
    baselines = []
    summary = {}
    for name in args.presets.split(","):
        baselines.append(baseline_fps(args.baseline_steps))
        print(f"SB3-default PPO on BipedalWalker-v3: {baselines[-1]:,.0f} fps")
        preset = get_preset(name)
        rows = []
        for seed in [int(s) for s in args.seeds.split(",")]:
            folder = Path(args.out) / f"{name}-seed{seed}"
            result = train(preset, folder, seed=seed, progress_bar=False, checkpoints=10)
            run_fps = result.steps / result.wall_s  # with the checkpoints' rollouts and GIFs
            fps = ppo_fps(folder)
            steps_to_walk, wall_to_walk = first_walk(folder, preset.walking_distance_m)
            policy = load_policy(folder)
            final = gait.evaluate(policy, policy.make_env(max_episode_seconds=20.0), episodes=3, seed=2000)
            targets = gait.walk_targets(final)
            row = {
                "preset": name, "seed": seed, "steps": result.steps, "wall_s": round(result.wall_s),
                "steps_to_walk": steps_to_walk, "wall_s_to_walk": wall_to_walk,
                "distance_m": round(final["mean_distance_m"], 2), "fall_rate": final["fall_rate"],
                "step_frequency_hz": round(final["step_frequency_hz"], 2),
                "slip_cm_per_step": round(100 * final["foot_slip_m_per_step"], 1),
                "clearance_cm": round(100 * final["swing_clearance_m"], 1),
                "speed_mps": round(final["mean_speed_mps"], 2),
                **{key: _rounded(final[key]) for key in GAIT_KEYS},
                "fps": round(fps), "run_fps": round(run_fps),
                "wall_ok": result.wall_s <= WALL_LIMIT_S.get(name, float("inf")),
                "missed": [key for key, met in targets.items() if not met],
            }
            rows.append(row)
            print(json.dumps(row))
        summary[name] = {
            "median_distance_m": statistics.median(r["distance_m"] for r in rows),
            "median_fall_rate": statistics.median(r["fall_rate"] for r in rows),
            "median_slip_cm_per_step": statistics.median(r["slip_cm_per_step"] for r in rows),
            "median_step_frequency_hz": statistics.median(r["step_frequency_hz"] for r in rows),
            "median_fps": statistics.median(r["fps"] for r in rows),
            "walked": sum(r["steps_to_walk"] is not None for r in rows),
            "runs": len(rows),
            "every_seed_walks_like_a_person": all(not r["missed"] and r["wall_ok"] for r in rows),
        }
        for key in ("speed_mps", "step_length_symmetry_pct", "step_time_symmetry_pct", "double_support_fraction",
                    "flight_fraction"):
            values = [r[key] for r in rows if r[key] is not None]
            if values:
                summary[name][f"{key}_mean"] = round(statistics.mean(values), 3)
                summary[name][f"{key}_std"] = round(statistics.pstdev(values), 3)
    baselines.append(baseline_fps(args.baseline_steps))
    print(f"SB3-default PPO on BipedalWalker-v3: {baselines[-1]:,.0f} fps")
    baseline = statistics.median(baselines)
    print(f"baseline: median {baseline:,.0f} fps of {', '.join(f'{b:,.0f}' for b in baselines)}")
    for name, numbers in summary.items():
        numbers["median_fps_vs_bipedalwalker"] = round(numbers["median_fps"] / baseline, 2)
        print(f"{name}: " + json.dumps(numbers))


if __name__ == "__main__":
    main()
