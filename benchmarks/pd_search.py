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

    python benchmarks/pd_search.py --stairs-mode [--rise 0.15] [--iterations 60]

searches the stair mode instead (``PDConfig.modes``: the stairs-up reference's
swing_hip_deg, landing_knee_deg and swing_knee_deg, from the RL policies' mode
``exo2d.shaping.STAIRS_UP_GAIT``), the flat-ground gains frozen,
on the comparison's stairs (``--rise`` m, 30 cm treads), scored on the height
climbed: 10 x metres up + time survived - 5 per fall. ``--seed 2 --iterations 150``
found ``PDConfig.modes`` (iteration 56): 0.26 m up on average of 8 seeds (two 15 cm
stairs at most), falling in all 8; the RL mode: 0.04 m, 8 falls; no mode: 0.00 m
(it stops at the first stair), 6 falls.
"""

from __future__ import annotations

import argparse

import numpy as np

from exo2d.activity import ActivityConfig
from exo2d.baseline import PDConfig, PDWalker, pd_env_options
from exo2d.presets import env_config_from_dict
from exo2d.env import Exo2DEnv
from exo2d.rollout import run_episode
from exo2d.shaping import STAIRS_UP_GAIT

STEP = np.array([0.15, 0.15, 0.3, 0.3, 0.05, 0.2, 0.1, 0.1, 0.1, 0.08])


MODE_FIELDS = ("swing_hip_deg", "landing_knee_deg", "swing_knee_deg")
MODE_STEP = np.array([5.0, 8.0, 8.0])


def episode(config: PDConfig, seed: int, seconds: float = 10.0, rise: float = 0.0):
    """(distance, time, fell, height) of one episode: on level ground, or with ``rise`` > 0 on stairs up."""
    values = {**pd_env_options(config), "max_episode_seconds": seconds,
              "activity": ActivityConfig(activity="stairs_up" if rise else "walk", in_observation=False,
                                         gaits=config.modes)}
    if rise:
        values["terrain"] = {"step_rise_m": rise, "step_run_m": 0.30}
    env = Exo2DEnv(config=env_config_from_dict(values))
    info = run_episode(env, PDWalker(env.observation_names, env.config.control_hz, config), seed=seed).infos[-1]
    return info["distance"], info["time"], info["fell"], env.course.height_at(env.distance)


def with_mode(config: PDConfig, vector) -> PDConfig:
    """``config`` with the stairs-up mode's reference set from ``vector`` (the order of ``MODE_FIELDS``)."""
    import dataclasses

    mode = tuple((name, float(max(value, 0.0))) for name, value in zip(MODE_FIELDS, vector))
    return dataclasses.replace(config, modes=(("stairs_up", mode),))


def stairs_score(config: PDConfig, rise: float, seeds: int = 8):
    results = [episode(config, seed, rise=rise) for seed in range(seeds)]
    return sum(10 * h + t - (5 if fell else 0) for _, t, fell, h in results), results


def score(config: PDConfig, kind: str, seeds: int = 8):
    results = [episode(config, seed)[:3] for seed in range(seeds)]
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
    parser.add_argument("--stairs-mode", action="store_true", help="search the stairs-up mode on stairs instead")
    parser.add_argument("--rise", type=float, default=0.15, help="with --stairs-mode: the "
                                                                 "stairs' rise (m; default 0.15)")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    if args.stairs_mode:
        search_stairs_mode(args, rng)
        return
    current = np.array(args.start) if args.start else PDConfig().vector()
    best, results = score(PDConfig.from_vector(current), args.score, args.seeds)
    print(f"start: score {best:.2f}, (distance, time, fell) {results}")
    for i in range(args.iterations):
        candidate = current + rng.normal(size=10) * STEP
        candidate[9] = np.clip(candidate[9], 0.5, 1.4)
        value, results = score(PDConfig.from_vector(candidate), args.score, args.seeds)
        if value > best:
            current, best = candidate, value
            print(f"{i}: score {best:.2f}  vector {np.round(current, 3).tolist()}  "
                  f"{[(round(d, 2), round(t, 1), f) for d, t, f in results]}",
                  flush=True)
    print("best vector:", np.round(current, 3).tolist())


def search_stairs_mode(args, rng) -> None:
    """Hill-climb the stairs-up mode's reference on stairs, the flat-ground gains frozen."""
    base = PDConfig()
    current = np.array([dict(STAIRS_UP_GAIT)[name] for name in MODE_FIELDS])  # the RL policies' mode
    best, results = stairs_score(with_mode(base, current), args.rise, args.seeds)
    print(f"start {dict(zip(MODE_FIELDS, current.tolist()))}: score {best:.2f}", _summary(results), flush=True)
    none, results = stairs_score(dataclasses_replace_modes(base), args.rise, args.seeds)
    print(f"no stair mode: score {none:.2f}", _summary(results), flush=True)
    for i in range(args.iterations):
        candidate = np.maximum(current + rng.normal(size=3) * MODE_STEP, 0.0)
        value, results = stairs_score(with_mode(base, candidate), args.rise, args.seeds)
        if value > best:
            current, best = candidate, value
            print(f"{i}: score {best:.2f}  {dict(zip(MODE_FIELDS, np.round(current, 1).tolist()))}", _summary(results),
                  flush=True)
    print("best stairs-up mode:", tuple(zip(MODE_FIELDS, np.round(current, 1).tolist())))


def dataclasses_replace_modes(config: PDConfig) -> PDConfig:
    import dataclasses

    return dataclasses.replace(config, modes=())


def _summary(results) -> str:
    heights = [h for *_, h in results]
    return (f"(up {np.mean(heights):.2f} m, max {np.max(heights):.2f}; {sum(f for _, _, f, _ in results)} falls "
            f"of {len(results)}; {np.mean([t for _, t, _, _ in results]):.1f} s)")


if __name__ == "__main__":
    main()
