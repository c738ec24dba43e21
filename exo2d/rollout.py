"""Running a policy in the env: the built-in ``random`` and ``zero`` policies, episodes and GIFs."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import gymnasium as gym
import numpy as np

from . import interrupt
from .env import EnvConfig, Exo2DEnv
from .errors import Exo2DError

Policy = Callable[[np.ndarray], np.ndarray]
"""A policy maps an observation to an action in [-1, 1]^6."""

BUILTIN_POLICIES = ("random", "zero")
"""Policies that need no model file."""


def zero_policy(observation: np.ndarray) -> np.ndarray:
    """No torque at all: the stance springs alone hold the body up."""
    return np.zeros(6, dtype=np.float32)


class RandomPolicy:
    """Uniformly random torques, reproducible from ``seed``."""

    def __init__(self, seed: Optional[int] = None) -> None:
        self._rng = np.random.default_rng(seed)

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self._rng.uniform(-1.0, 1.0, size=6).astype(np.float32)


def get_policy(name: str, seed: Optional[int] = None) -> Policy:
    """The policy called ``name``: one of ``BUILTIN_POLICIES``."""
    if name == "zero":
        return zero_policy
    if name == "random":
        return RandomPolicy(seed)
    raise Exo2DError(f"unknown policy {name!r}: expected one of {', '.join(BUILTIN_POLICIES)}")


@dataclass
class Episode:
    """What one rollout produced."""

    rewards: List[float] = field(default_factory=list)
    """Reward of every step."""
    infos: List[Dict[str, Any]] = field(default_factory=list)
    """``info`` of every step."""
    frames: List[np.ndarray] = field(default_factory=list)
    """Rendered frames (reset frame first) when rendering was asked for."""
    terminated: bool = False
    """Whether the episode ended in a fall or a blow-up (not by time)."""

    @property
    def total_reward(self) -> float:
        """Sum of the rewards."""
        return float(np.sum(self.rewards))

    @property
    def distance(self) -> float:
        """Pelvis x progress at the end (m)."""
        return float(self.infos[-1]["distance"]) if self.infos else 0.0


def run_episode(env: gym.Env, policy: Policy, seed: Optional[int] = None, seconds: Optional[float] = None,
                render: bool = False, frame_every: int = 1) -> Episode:
    """Run ``policy`` from ``env.reset(seed=seed)`` until the episode ends or ``seconds`` pass.

    ``env`` is an ``Exo2DEnv`` or a wrapper of one (``HARInTheLoop``, say). With
    ``render``, the reset frame, every ``frame_every``-th step's and the last
    step's are drawn.
    """
    episode = Episode()
    obs, _ = env.reset(seed=seed)
    if render:
        episode.frames.append(env.render())
    max_steps = None if seconds is None else int(round(seconds * env.unwrapped.config.control_hz))
    while max_steps is None or len(episode.rewards) < max_steps:
        interrupt.check()  # a Ctrl-C that landed where Python drops exceptions
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        episode.rewards.append(reward)
        episode.infos.append(info)
        done = terminated or truncated or len(episode.rewards) == max_steps
        if render and (len(episode.rewards) % frame_every == 0 or done):
            episode.frames.append(env.render())
        if terminated or truncated:
            episode.terminated = terminated
            break
    return episode


def _resolve(policy: Union[str, Policy], seconds: float, seed: int, config: Optional[EnvConfig],
             trust: bool) -> Tuple[Policy, Optional[EnvConfig]]:
    """The policy named (a callable, a built-in name, a training folder or a bundled policy) and its env's config."""
    if not (np.isfinite(seconds) and seconds > 0):
        raise Exo2DError(f"seconds must be > 0, got {seconds!r}")
    if isinstance(policy, (str, Path)):
        if str(policy) in BUILTIN_POLICIES:
            return get_policy(str(policy), seed=seed), config
        from .policies import BUNDLED, load_policy  # imports Stable-Baselines3

        if not Path(policy).exists() and str(policy) not in BUNDLED:
            raise Exo2DError(f"unknown policy {str(policy)!r}: expected a training folder, a bundled policy "
                             f"({', '.join(BUNDLED)}), {' or '.join(BUILTIN_POLICIES)}")
        trained = load_policy(policy, trust=trust)
        return trained, config if config is not None else trained.env_config
    return policy, config


def roll_out(policy: Union[str, Policy], seconds: float = 10.0, seed: int = 0, config: Optional[EnvConfig] = None,
             trust: bool = False) -> Episode:
    """Roll ``policy`` out for ``seconds`` (or until a fall) without drawing: what ``exo2d plot`` draws.

    ``policy`` as for ``render_gif``: a callable, a built-in name, a training folder or a bundled policy (in the env
    it was trained in unless ``config`` is given).
    """
    policy, config = _resolve(policy, seconds, seed, config, trust)
    env = Exo2DEnv(config=config, max_episode_seconds=max(seconds, 1.0 / 30.0))
    try:
        return run_episode(env, policy, seed=seed, seconds=seconds)
    finally:
        env.close()


def render_gif(policy: Union[str, Policy], out: Union[str, os.PathLike], seconds: float = 10.0, seed: int = 0,
               env_options: Optional[Dict[str, Any]] = None, config: Optional[EnvConfig] = None,
               trust: bool = False) -> Episode:
    """Roll ``policy`` out for ``seconds`` (or until a fall), drawing every step, and write a GIF to ``out``.

    ``policy`` is a callable, a built-in name (``random``, ``zero``), a training
    folder or a bundled policy name (``walk``, ``case-report``); a trained
    policy runs in the env it was trained in unless ``config`` is given;
    ``trust`` allows an old folder's pickled statistics (``exo2d.policies.load_policy``).
    """
    from .render import save_gif

    policy, config = _resolve(policy, seconds, seed, config, trust)
    options = {"max_episode_seconds": max(seconds, 1.0 / 30.0), **(env_options or {})}
    env = Exo2DEnv(render_mode="rgb_array", config=config, **options)
    try:
        episode = run_episode(env, policy, seed=seed, seconds=seconds, render=True)
    finally:
        env.close()
    save_gif(episode.frames, Path(out), fps=env.metadata["render_fps"])
    return episode
