"""Env and rendering speed: steps/s of exo2d/Exo2D-v0 against BipedalWalker-v3, frames/s, GIF time.

Run: ``python benchmarks/env_speed.py [--steps N] [--physics-hz HZ]``. BipedalWalker-v3 needs Box2D
(``pip install "exo2d[bench]"``); without it that line is skipped. Both envs get
the same kind of pre-drawn uniform random actions, through ``gymnasium.make``,
resetting whenever an episode ends, in this one process. A second, timed run
splits exo2d's step into Chipmunk's physics substeps, resets, and the rest (Python).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import exo2d
from exo2d.env import EnvConfig
from exo2d.render import save_gif


SPEED_FLOOR = 1.4
"""exo2d's steps/s must stay at least this many times BipedalWalker-v3's: pure Python and Pymunk, no compiled
extension or numba (the earlier 2x target was retired); speed work goes into time to a good gait instead."""


def steps_per_second(env_id: str, steps: int, seed: int = 0, **options) -> tuple[float, int]:
    """Random-action steps per second of ``env_id`` made with ``options`` (and how many resets that took)."""
    env = gym.make(env_id, **options)
    env.reset(seed=seed)
    actions = np.random.default_rng(seed).uniform(-1, 1, (steps, *env.action_space.shape)).astype(np.float32)
    resets = 0
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
            resets += 1
    elapsed = time.perf_counter() - start
    env.close()
    return steps / elapsed, resets


def step_breakdown(steps: int, seed: int = 0, **options) -> dict:
    """Microseconds per step of exo2d/Exo2D-v0: all of it, Chipmunk's physics substeps, and resets (spread over
    the steps).

    The same loop as ``steps_per_second``, with the env's ``SpaceStepper.step``
    and ``reset`` timed (a separate run: the timers cost a little).
    """
    from exo2d.chipmunk import SpaceStepper
    from exo2d.env import Exo2DEnv

    spent = {"physics": 0.0, "reset": 0.0}
    original_step, original_reset = SpaceStepper.step, Exo2DEnv.reset

    def timed_step(self, dt, n=1):
        start = time.perf_counter()
        original_step(self, dt, n)
        spent["physics"] += time.perf_counter() - start

    def timed_reset(self, **kwargs):
        start = time.perf_counter()
        result = original_reset(self, **kwargs)
        spent["reset"] += time.perf_counter() - start
        return result

    SpaceStepper.step, Exo2DEnv.reset = timed_step, timed_reset
    try:
        rate, _ = steps_per_second(exo2d.ENV_ID, steps, seed, **options)
    finally:
        SpaceStepper.step, Exo2DEnv.reset = original_step, original_reset
    total = 1e6 / rate
    physics, resets = 1e6 * spent["physics"] / steps, 1e6 * spent["reset"] / steps
    return {"total": total, "physics": physics, "resets": resets, "python": total - physics - resets}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000, help="env steps per measurement")
    parser.add_argument("--frames", type=int, default=300, help="frames to render and write as a GIF")
    parser.add_argument("--physics-hz", type=float, default=EnvConfig().physics_hz,
                        help="exo2d's physics rate (default: the env's); fewer substeps trade accuracy for speed")
    args = parser.parse_args()

    options = {"physics_hz": args.physics_hz}
    ours, resets = steps_per_second(exo2d.ENV_ID, args.steps, **options)
    print(f"{exo2d.ENV_ID}: {ours:,.0f} steps/s ({resets} resets in {args.steps} steps), "
          f"{ours / 30:,.0f} simulated s per wall s at 30 Hz")
    theirs = None
    try:
        import Box2D  # noqa: F401
    except ImportError:
        print("BipedalWalker-v3: skipped (Box2D is not installed: pip install 'exo2d[bench]')")
    else:
        theirs, resets = steps_per_second("BipedalWalker-v3", args.steps)
        print(f"BipedalWalker-v3: {theirs:,.0f} steps/s ({resets} resets in {args.steps} steps)")
        verdict = "at or above" if ours / theirs >= SPEED_FLOOR else "BELOW"
        print(f"ratio exo2d / BipedalWalker: {ours / theirs:.2f}x ({verdict} the floor of {SPEED_FLOOR}x)")
    split = step_breakdown(args.steps, **options)
    print(f"{exo2d.ENV_ID} per step: {split['total']:.0f} us = physics {split['physics']:.0f} us "
          f"({EnvConfig(physics_hz=args.physics_hz).substeps} Chipmunk substeps) + resets {split['resets']:.0f} us + "
          f"the rest {split['python']:.0f} us (Python: action, body and contact readout, reward, observation, info)")
    if theirs is not None:
        print(f"the {SPEED_FLOOR}x floor is {1e6 / (SPEED_FLOOR * theirs):.0f} us a step")

    env = gym.make(exo2d.ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    frames = [env.render()]
    render_time = 0.0
    for _ in range(args.frames - 1):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-0.3, 0.3, 6))
        if terminated or truncated:
            env.reset()
        start = time.perf_counter()
        frames.append(env.render())
        render_time += time.perf_counter() - start
    h, w, _ = frames[0].shape
    print(f"rgb_array rendering: {(args.frames - 1) / render_time:,.0f} frames/s at {w} x {h} (target >= 100)")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.gif"
        start = time.perf_counter()
        save_gif(frames, path, fps=30)
        elapsed = time.perf_counter() - start
        size = path.stat().st_size
    print(f"save_gif: {len(frames)} frames in {elapsed:.2f} s, {size / 1e6:.1f} MB (target <= 1 s)")

    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "exo2d", "--help"], check=True, capture_output=True)
    print(f"exo2d --help: {time.perf_counter() - start:.2f} s (target <= 0.5 s)")


if __name__ == "__main__":
    main()
