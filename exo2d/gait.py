"""What a rollout's gait looks like, measured as a gait lab measures it.

Distance, speed, falls, footfalls, foot slip, swing clearance, and the measures
of a symmetric walk: per-leg step length and step time with their symmetry
indices, double-support and flight fractions, whether the gait is step-through,
and how steady the speed is.

Footfalls are counted from the env's foot contacts, but only after a swing in
which the whole sole rose ``min_clearance_m`` above the ground: a toe that taps
or drags is not a step (a frozen split that taps its toes would otherwise read
as a fine gait). Slip is measured where the sole touches the ground, so rolling
over the heel or the toe is not slip.

A leg's *step length* is how far its ankle lands ahead of the other ankle at its
footfall (negative: behind); it depends on where the feet are, not on where
the hips sit on the pelvis. Its *step time* is the time from the other foot's
last footfall to this one. The *symmetry index* of a left and a right value is
``200 |L - R| / (|L| + |R|)`` % (0 % symmetric; a leg that never steps: 200 %).
A gait is *step-through* when each foot lands ahead of the other in at least
90 % of its steps (a step-to gait brings one foot only up beside the other).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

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
    footfalls: List[Tuple[float, int, float, Optional[float]]] = field(default_factory=list)
    """Each counted footfall as (time s, foot 0 left / 1 right, step length m, step time s or None), in time order."""
    double_support_s: float = 0.0
    """Time with both feet on the ground (s)."""
    flight_s: float = 0.0
    """Time with neither foot on the ground (s)."""
    speeds_mps: List[float] = field(default_factory=list)
    """Pelvis forward speed averaged over each ``SPEED_WINDOW_S`` window after ``SPEED_SETTLE_S`` (m/s)."""

    @property
    def speed_mps(self) -> float:
        return self.distance_m / self.seconds if self.seconds > 0 else 0.0

    @property
    def step_frequency_hz(self) -> float:
        return self.steps / self.seconds if self.seconds > 0 else 0.0

    @property
    def slip_per_step_m(self) -> float:
        return self.slip_m / max(self.steps, 1)


SPEED_SETTLE_S = 2.0
"""The start of an episode (s) left out of the speed's steadiness: the walker starts from standing."""
SPEED_WINDOW_S = 0.2
"""Window (s) over which the pelvis speed is averaged for its steadiness."""
STEP_THROUGH_FRACTION = 0.9
"""A gait is step-through when each foot lands ahead of the other in at least this fraction of its steps."""


def symmetry_index(left: Optional[float], right: Optional[float]) -> Optional[float]:
    """Gait-lab symmetry index 200 |L - R| / (|L| + |R|) in %; a missing side counts as 0 (200 %); None if both are."""
    if left is None and right is None:
        return None
    left, right = left or 0.0, right or 0.0
    total = abs(left) + abs(right)
    return 0.0 if total == 0 else 200.0 * abs(left - right) / total


def _footfalls(landings: List[Tuple[int, int]], ankles_x: np.ndarray, times: np.ndarray):
    """(time, foot, step length, step time) of each landing (t index, foot), in time order."""
    result, last = [], {}
    for t, foot in sorted(landings):
        length = float(ankles_x[t, foot] - ankles_x[t, 1 - foot])
        other = last.get(1 - foot)
        mine = last.get(foot)
        # a step time needs the other foot's footfall since this foot's last one
        step_time = float(times[t] - times[other]) if other is not None and (mine is None or other > mine) else None
        result.append((float(times[t]), foot, length, step_time))
        last[foot] = t
    return result


def gait_stats(infos: Sequence[Dict[str, Any]], rewards: Sequence[float], terminated: bool,
               min_clearance_m: float = 0.02) -> GaitStats:
    """Measure the gait of one episode from its per-step ``info`` dicts."""
    if not infos:
        return GaitStats(0.0, 0.0, terminated, 0, 0.0)
    contacts = np.array([info["foot_contacts"] for info in infos]) > 0
    slips = np.array([info["foot_slip_speed"] for info in infos])  # (T, 2) m/s at the contact points
    times = np.array([float(info["time"]) for info in infos])
    dt = float(times[0]) if len(infos) == 1 else float(times[1] - times[0])
    soles = np.array([info["sole_heights"] for info in infos])  # (T, 2) lowest sole point above the ground
    steps, slip, clearances, landings = 0, 0.0, [], []
    for foot in range(2):
        swinging, peak = False, 0.0
        for t in range(len(infos)):
            if contacts[t, foot]:
                slip += abs(slips[t, foot]) * dt
                if swinging:  # a landing
                    if peak >= min_clearance_m:
                        steps += 1
                        clearances.append(peak)
                        landings.append((t, foot))
                    swinging = False
            else:
                if not swinging:
                    swinging, peak = True, 0.0
                peak = max(peak, soles[t, foot])
    footfalls = []
    if "ankles" in infos[0]:
        footfalls = _footfalls(landings, np.array([info["ankles"] for info in infos])[:, :, 0], times)
    distance = np.array([float(info["distance"]) for info in infos])
    window = max(1, int(round(SPEED_WINDOW_S / dt)))
    start = int(np.searchsorted(times, SPEED_SETTLE_S - 1e-9))
    ends = np.arange(start + window, len(infos), window)
    speeds = ((distance[ends] - distance[ends - window]) / (times[ends] - times[ends - window])).tolist()
    names = infos[0]["reward_terms"]
    terms = {name: float(np.mean([info["reward_terms"].get(name, 0.0) for info in infos])) for name in names}
    return GaitStats(
        distance_m=float(infos[-1]["distance"]),
        seconds=float(infos[-1]["time"]),
        fell=bool(terminated),
        steps=steps,
        slip_m=float(slip),
        clearances_m=clearances,
        reward=float(np.sum(rewards)),
        reward_terms=terms,
        footfalls=footfalls,
        double_support_s=float(np.sum(contacts.all(axis=1)) * dt),
        flight_s=float(np.sum(~contacts.any(axis=1)) * dt),
        speeds_mps=speeds,
    )


def _mean(values: Sequence[float]) -> Optional[float]:
    return float(np.mean(values)) if len(values) else None


def symmetry_measures(stats: Sequence[GaitStats]) -> Dict[str, Any]:
    """Step lengths and times per leg, their symmetry indices, support fractions, step-through and steadiness.

    Footfalls are pooled over the episodes; fractions are of the total time.
    """
    falls = [f for s in stats for f in s.footfalls]
    lengths = [[f[2] for f in falls if f[1] == leg] for leg in range(2)]
    times = [[f[3] for f in falls if f[1] == leg and f[3] is not None] for leg in range(2)]
    total = sum(s.seconds for s in stats)
    through = [float(np.mean([x > 0 for x in leg])) if leg else 0.0 for leg in lengths]
    speeds = [v for s in stats for v in s.speeds_mps]
    mean_speed = float(np.mean(speeds)) if speeds else 0.0
    length_l, length_r = _mean(lengths[0]), _mean(lengths[1])
    time_l, time_r = _mean(times[0]), _mean(times[1])
    return {
        "step_length_left_m": length_l,
        "step_length_right_m": length_r,
        "step_length_symmetry_pct": symmetry_index(length_l, length_r),
        "step_time_left_s": time_l,
        "step_time_right_s": time_r,
        "step_time_symmetry_pct": symmetry_index(time_l, time_r),
        "double_support_fraction": sum(s.double_support_s for s in stats) / total if total > 0 else 0.0,
        "flight_fraction": sum(s.flight_s for s in stats) / total if total > 0 else 0.0,
        "step_through_fraction": min(through),
        "step_through": bool(min(through) >= STEP_THROUGH_FRACTION),
        "speed_cv_pct": 100.0 * float(np.std(speeds)) / mean_speed if mean_speed > 0 else None,
        "min_speed_ratio": min(speeds) / mean_speed if mean_speed > 0 else None,
    }


def summarize(stats: Sequence[GaitStats]) -> Dict[str, Any]:
    """Means over episodes, with the keys ``exo2d evaluate --json`` prints."""
    n = len(stats)
    names = stats[0].reward_terms if n else TERM_NAMES
    terms = {name: float(np.mean([s.reward_terms.get(name, 0.0) for s in stats])) for name in names}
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
        **symmetry_measures(stats),
    }


WALK_TARGETS = {
    "step_through": "each foot lands ahead of the other (step-through)",
    "step_length": "both step lengths >= 0.35 m",
    "step_length_symmetry": "step length symmetry index <= 10 %",
    "step_time_symmetry": "step time symmetry index <= 10 %",
    "speed": "mean speed >= 0.9 m/s",
    "steady": "no stop-and-go: the pelvis speed over every 0.2 s window (after 2 s) >= half the mean",
    "walk_not_run": "double support > 5 % of the time and flight <= 2 %",
    "cadence": "1.5-2.2 steps/s",
    "slip": "slip < 5 cm a step",
    "clearance": "swing clearance >= 3 cm",
    "no_falls": "no falls",
}
"""What a walk like a person's must show (healthy adults: 1.2-1.4 m/s, 1.7-2.0 steps/s, 20 % double support)."""


def walk_targets(result: Dict[str, Any]) -> Dict[str, bool]:
    """Whether ``summarize``'s ``result`` meets each of ``WALK_TARGETS``."""
    def at_least(key: str, bound: float) -> bool:
        return result[key] is not None and result[key] >= bound

    def at_most(key: str, bound: float) -> bool:
        return result[key] is not None and result[key] <= bound

    return {
        "step_through": bool(result["step_through"]),
        "step_length": at_least("step_length_left_m", 0.35) and at_least("step_length_right_m", 0.35),
        "step_length_symmetry": at_most("step_length_symmetry_pct", 10.0),
        "step_time_symmetry": at_most("step_time_symmetry_pct", 10.0),
        "speed": result["mean_speed_mps"] >= 0.9,
        "steady": at_least("min_speed_ratio", 0.5),
        "walk_not_run": result["double_support_fraction"] > 0.05 and result["flight_fraction"] <= 0.02,
        "cadence": 1.5 <= result["step_frequency_hz"] <= 2.2,
        "slip": result["foot_slip_m_per_step"] < 0.05,
        "clearance": result["swing_clearance_m"] >= 0.03,
        "no_falls": result["fall_rate"] == 0.0,
    }


def describe_symmetry(result: Dict[str, Any]) -> str:
    """One line of the symmetry measures of ``summarize``'s result, for people."""
    def number(key: str, scale: float = 1.0, digits: int = 2) -> str:
        return "-" if result[key] is None else f"{scale * result[key]:.{digits}f}"

    kind = "step-through" if result["step_through"] else "not step-through (step-to)"
    return (f"step length L {number('step_length_left_m')} / R {number('step_length_right_m')} m (symmetry "
            f"{number('step_length_symmetry_pct', digits=0)} %), step time symmetry "
            f"{number('step_time_symmetry_pct', digits=0)} %, {kind}; double support "
            f"{number('double_support_fraction', 100, 0)} %, flight {number('flight_fraction', 100, 1)} %, speed CV "
            f"{number('speed_cv_pct', digits=0)} % (slowest 0.2 s: {number('min_speed_ratio', 100, 0)} % of the mean)")


def evaluate(policy, env, episodes: int = 5, seed: int = 0, seconds: float = None) -> Dict[str, Any]:
    """Run ``episodes`` episodes of ``policy`` in ``env`` (seeds ``seed``, ``seed + 1``, ...) and summarise the gait."""
    from .rollout import run_episode

    stats = []
    for k in range(episodes):
        episode = run_episode(env, policy, seed=seed + k, seconds=seconds)
        stats.append(gait_stats(episode.infos, episode.rewards, episode.terminated))
    return summarize(stats)
