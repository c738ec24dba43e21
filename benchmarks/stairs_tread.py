"""Train the tread-mode stairs-up specialist of docs/reference/training.md, time it, and measure it on 15 cm stairs.

    python benchmarks/stairs_tread.py [--seed 0] [--out runs/stairs-tread] [--first 1800000] [--more 900000]

From the bundled ``walk``: ``--first`` steps of ``har-walk`` on stairs up only (30 cm treads, the adaptive
curriculum from 2 to 16 cm), with the memory, a 60 N m ankle, the clock's rate as a seventh action, the
stairs-up pace (no more reward above 0.55 m/s) and the stairs-up mode ``exo2d.shaping.STAIRS_UP_TREAD_GAIT``;
then ``--more`` steps from there on 4-16 cm (into ``OUT-more``). Prints each stage's wall time, then runs
``benchmarks/stairs.py`` on the result: 30 episodes up 15 cm stairs. The docs' "A stairs reference sized for
the stair" table is this chain (seed 0: no falls in 30 episodes at 2.7M steps; seed 2: 7 %). Run nothing
beside it when the wall time is the point (the stairs issue asks for 20 minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from terrain_experts import COMMON, UP, adaptive  # the same stages as the up chain's first two there

from exo2d.presets import get_preset, with_settings


def settings(low_m: float) -> list:
    """The ``--set`` strings of one stage, its adaptive stair curriculum starting at ``low_m`` (m)."""
    return list(COMMON + UP + adaptive(low_m, 0.16))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/stairs-tread")
    parser.add_argument("--first", type=int, default=1_800_000, help="steps from walk on 2-16 cm stairs")
    parser.add_argument("--more", type=int, default=900_000, help="steps more on 4-16 cm stairs (0: none)")
    parser.add_argument("--episodes", type=int, default=30, help="episodes up 15 cm stairs at the end")
    args = parser.parse_args()

    from exo2d.train import check_out_folder, train

    stages = [(Path(args.out), args.first, 0.02, "walk")]
    if args.more:
        stages.append((Path(f"{args.out}-more"), args.more, 0.04, str(Path(args.out))))
    for out, *_ in stages:
        check_out_folder(out, False)  # before any training
    total = 0.0
    for out, steps, low, init in stages:
        preset = with_settings(get_preset("har-walk"), settings(low))
        start = time.perf_counter()
        train(preset, out, steps=steps, seed=args.seed, progress_bar=False, init_from=init)
        wall = time.perf_counter() - start
        total += wall
        print(f"{out}: {steps:,} steps from {init} on {low * 100:.0f}-16 cm stairs in {wall / 60:.1f} min", flush=True)
    print(f"wall time in all: {total / 60:.1f} min (the stairs issue's target: 20 min on 2 cores)", flush=True)
    stairs = Path(__file__).with_name("stairs.py")
    subprocess.run([sys.executable, str(stairs), str(stages[-1][0]), "--rise", "0.15", "--rows", "stairs_up",
                    "--episodes", str(args.episodes)], check=True)


if __name__ == "__main__":
    main()
