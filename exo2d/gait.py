"""What a rollout's gait looks like: distance, speed, falls, footfalls, foot slip, swing clearance.

Footfalls are counted from the env's foot contacts, but only after a swing in
which the whole sole rose ``min_clearance_m`` above the ground: a toe that taps
or drags is not a step (a frozen split that taps its toes would otherwise read
as a fine gait). Slip is measured where the sole touches the ground, so rolling
over the heel or the toe is not slip.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Sequence

import numpy as np

from .reward import TERM_NAMES


@dataclass
class GaitStats:
    """Gait measures of one episode."""

    distance_m: float
    """Pelvis x progress (m)."""
    seconds: float
    """Episode length (s)."""
    fell: bool
    """Ended by a fall, a flight or a blow-up rather than the time limit."""
    steps: int
    """Footfalls after a real swing (both feet)."""
    slip_m: float
    """How far the soles slid while on the ground, at their contact points (m, both feet)."""
    clearances_m: List[float] = field(default_factory=list)
    """Highest lowest-sole-point height of each counted swing (m)."""
    reward: float = 0.0
    """Return of the episode."""
    reward_terms: Dict[str, float] = field(default_factory=dict)
    """Per-step mean of each reward term."""

    @property
    def speed_mps(self) -> float:
        return self.distance_m / self.seconds if self.seconds > 0 else 0.0

    @property
    def step_frequency_hz(self) -> float:
        return self.steps / self.seconds if self.seconds > 0 else 0.0

    @property
    def slip_per_step_m(self) -> float:
        return self.slip_m / max(self.steps, 1)


def gait_stats(infos: Sequence[Dict[str, Any]], rewards: Sequence[float], terminated: bool,
               min_clearance_m: float = 0.02) -> GaitStats:
    """Measure the gait of one episode from its per-step ``info`` dicts."""
    if not infos:
        return GaitStats(0.0, 0.0, terminated, 0, 0.0)
    contacts = np.array([info["foot_contacts"] for info in infos]) > 0
    slips = np.array([info["foot_slip_speed"] for info in infos])  # (T, 2) m/s at the contact points
    dt = float(infos[0]["time"]) if len(infos) == 1 else float(infos[1]["time"] - infos[0]["time"])
    soles = np.array([info["sole_heights"] for info in infos])  # (T, 2) lowest sole point above the ground
    steps, slip, clearances = 0, 0.0, []
    for foot in range(2):
        swinging, peak = False, 0.0
        for t in range(len(infos)):
            if contacts[t, foot]:
                slip += abs(slips[t, foot]) * dt
                if swinging:  # a landing
                    if peak >= min_clearance_m:
                        steps += 1
                        clearances.append(peak)
                    swinging = False
            else:
                if not swinging:
                    swinging, peak = True, 0.0
                peak = max(peak, soles[t, foot])
    terms = {name: float(np.mean([info["reward_terms"].get(name, 0.0) for info in infos])) for name in infos[0]["reward_terms"]}
    return GaitStats(
        distance_m=float(infos[-1]["distance"]),
        seconds=float(infos[-1]["time"]),
        fell=bool(terminated),
        steps=steps,
        slip_m=float(slip),
        clearances_m=clearances,
        reward=float(np.sum(rewards)),
        reward_terms=terms,
    )


def summarize(stats: Sequence[GaitStats]) -> Dict[str, Any]:
    """Means over episodes, with the keys ``exo2d evaluate --json`` prints."""
    n = len(stats)
    terms = {name: float(np.mean([s.reward_terms.get(name, 0.0) for s in stats])) for name in (stats[0].reward_terms if n else TERM_NAMES)}
    total_steps = sum(s.steps for s in stats)
    total_time = sum(s.seconds for s in stats)
    clearances = [c for s in stats for c in s.clearances_m]
    return {
        "episodes": n,
        "mean_distance_m": float(np.mean([s.distance_m for s in stats])),
        "mean_speed_mps": float(np.mean([s.speed_mps for s in stats])),
        "fall_rate": float(np.mean([s.fell for s in stats])),
        "mean_episode_s": float(np.mean([s.seconds for s in stats])),
        "mean_return": float(np.mean([s.reward for s in stats])),
        "reward_terms": terms,
        "step_frequency_hz": total_steps / total_time if total_time > 0 else 0.0,
        "foot_slip_m_per_step": sum(s.slip_m for s in stats) / max(total_steps, 1),
        "swing_clearance_m": float(np.mean(clearances)) if clearances else 0.0,
        "distances_m": [s.distance_m for s in stats],
    }


def evaluate(policy, env, episodes: int = 5, seed: int = 0, seconds: float = None) -> Dict[str, Any]:
    """Run ``episodes`` episodes of ``policy`` in ``env`` (seeds ``seed``, ``seed + 1``, ...) and summarise the gait."""
    from .rollout import run_episode

    stats = []
    for k in range(episodes):
        episode = run_episode(env, policy, seed=seed + k, seconds=seconds)
        stats.append(gait_stats(episode.infos, episode.rewards, episode.terminated))
    return summarize(stats)
