"""One har-rl for every terrain, distilled from an expert per activity (``exo2d.distill``), then measured.

    python benchmarks/distill_terrains.py --walk RUN --stairs-up RUN --stairs-down RUN --slope RUN
        --out DIR [--iterations 6] [--steps 60000] [--epochs 20] [--seed 0]
        [--rise-range 0.12,0.18] [--slope-range 10] [--period 0] [--mode-blend S] [--first-label S]
        [--episodes 30] [--no-label --residual-range RAD]

The student's env is ``exo2d.distill.mixed_env``: the walk expert's with every activity in the draw (one an
episode, or with ``--period`` a new one every that many seconds), the stairs-up and stairs-down experts' gait
modes for their labels, stairs of 30 cm tread drawn from ``--rise-range`` each episode and slopes from
-``--slope-range`` to +``--slope-range`` degrees. The student starts as the walk expert. It prints the
distillation's iterations and its wall time, then measures the student on each row of
``exo2d compare`` (15 cm stairs of 30 cm tread, 10 degree slopes, flat ground), ``--episodes`` episodes of 10 s
from env seed 1000 on, told the true activity, as ``benchmarks/stairs.py`` does, and on the transition course
of ``exo2d compare`` (``--episodes`` episodes, the label streamed from the IMU as there). The training
reference's distillation rows were made with it. ``--no-label``: the student is not told the activity (the
compare's ``rl``; ``DistillConfig.told``), its residual actions of ``--residual-range`` rad; on the rows it is
told nothing, and on the course the label goes to no one.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from exo2d.compare import CompareConfig, _episode_metrics, _run, policy_controller, run_course
from exo2d.distill import DistillConfig, distill, mixed_env
from exo2d.policies import load_policy

ROWS = ("stairs_up", "stairs_down", "slope", "slope_down", "walk")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for name in ("walk", "stairs-up", "stairs-down", "slope"):
        parser.add_argument(f"--{name}", required=True, metavar="RUN", help=f"the {name} expert's training folder")
    parser.add_argument("--out", required=True, help="the student's training folder")
    parser.add_argument("--iterations", type=int, default=6)
    parser.add_argument("--steps", type=int, default=60_000, help="env steps per iteration")
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--rise-range", default="0.12,0.18", help="stair heights of the student's env (m)")
    parser.add_argument("--slope-range", type=float, default=10.0, help="slopes of the student's env (+- degrees)")
    parser.add_argument("--period", type=float, default=0.0, help="seconds between activity changes (0: one an "
                                                                   "episode)")
    parser.add_argument("--mode-blend", type=float, help="ActivityConfig.mode_blend_s of the student's env "
                                                          "(default: the walk expert's)")
    parser.add_argument("--first-label", type=float, default=0.0, help="each episode starts told walk for this "
                                                                        "long (s; ActivityConfig.first_label_s)")
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--no-label", action="store_true", help="a student not told the activity (compare's rl)")
    parser.add_argument("--residual-range", type=float, help="with --no-label: its residual action range (rad)")
    args = parser.parse_args()
    experts = {"walk": args.walk, "stairs_up": args.stairs_up, "stairs_down": args.stairs_down, "slope": args.slope}
    rise = tuple(float(x) for x in args.rise_range.split(","))
    config = DistillConfig(iterations=args.iterations, steps_per_iteration=args.steps, epochs=args.epochs,
                           seed=args.seed, told=not args.no_label, blind_residual_range_rad=args.residual_range)
    started = time.perf_counter()
    env_config = mixed_env(experts, rise, slope_deg=args.slope_range, period_s=args.period,
                           mode_blend_s=args.mode_blend, first_label_s=args.first_label)
    result = distill(experts, env_config, Path(args.out), config=config, progress=lambda line: print(line, flush=True))
    print(f"distilled in {(time.perf_counter() - started) / 60:.1f} min into {result.folder}"
          + (" (interrupted)" if result.interrupted else ""), flush=True)
    controller = policy_controller(args.out, load_policy(args.out))
    compare = CompareConfig(stair_rise_m=0.15, stair_run_m=0.30)
    for row in ROWS:
        runs = [_episode_metrics(_run(controller, row, 10.0, compare.seed + k, compare)[0])
                for k in range(args.episodes)]
        print(f"{row}: falls {np.mean([r['fell'] for r in runs]):.0%} of {args.episodes}, speed "
              f"{np.mean([r['speed_mps'] for r in runs]):.2f} m/s (spread {np.std([r['speed_mps'] for r in runs]):.2f})"
              f", distance {np.mean([r['distance_m'] for r in runs]):.2f} m", flush=True)
    course = run_course(controller, CompareConfig(episodes=args.episodes))
    by_section = " / ".join(str(n) for n in course["falls_by_section"])
    print(f"transition course: falls {course['fell']} of {course['episodes']} (by section {by_section}), "
          f"distance {course['distance_m']:.1f} m", flush=True)


if __name__ == "__main__":
    main()
