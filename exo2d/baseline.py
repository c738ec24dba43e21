"""The PD baseline: a scripted walking gait tracked by the joints' position servos, with balance feedback.

The HAR paper compares its RL policy with a "traditional PID controller"
(Table 3). Here that is ``PDWalker``: the reference gait of ``exo2d.shaping``
(the same joint trajectories the ``walk`` preset's policy starts from) on a
clock, plus a few constant offsets and feedback terms, sent as joint-angle
targets to position-controlled actuators (each joint's motor is driven at a
speed proportional to its angle error, up to its torque limit: a P loop on the
angle inside a stiff velocity loop, i.e. PD control). It plays the role of
BipedalWalker's hand-written heuristic: no learning, no terrain knowledge.

The feedback, in the spirit of SIMBICON (Yin et al. 2007) and Raibert's foot
placement: the swing hip reaches further when the walker is faster than the
target speed or its stance foot is far behind; the stance hip keeps the pelvis
level; the stance ankle pushes the shank forward when the walker is slow. The
numbers were found by a random hill climb on flat ground (``benchmarks/pd_search.py``,
whose docstring gives the stages) scored on surviving 10 s and on distance, and
then frozen: it walks at about 0.35 m/s on flat ground and was never tuned for
stairs or slopes. Its stair mode (``PDConfig.modes``) is the one the RL
policies get, tuned for it: when the activity label says stairs up, the
reference gait it tracks flexes the hip and knee more (``PDConfig.modes``, found
by a hill climb on 15 cm stairs from ``exo2d.shaping.STAIRS_UP_GAIT``), blended
in over ``ActivityConfig.mode_blend_s``. With it the walker gets two stairs up
before it falls; without it, it stops at the first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Dict, Sequence, Tuple

import numpy as np

from .activity import ActivityConfig
from .checks import Finite, Positive, validate
from .errors import Exo2DError
from .shaping import swing_leg


@dataclass(frozen=True)
class PDConfig:
    """Gains and offsets of the PD baseline (rad, m, s); found by ``benchmarks/pd_search.py``."""

    clock_hz: Positive = 0.5
    """Strides per second of the reference gait."""
    residual_range_rad: Positive = 0.5
    """Largest offset from the reference a joint target may get (rad)."""
    target_speed_mps: Finite = 0.012
    """Speed the feedback aims at (m/s)."""
    swing_hip_speed_gain: Finite = 0.844
    """Swing hip offset per m/s of speed above the target (foot placed further ahead when fast)."""
    swing_hip_distance_gain: Finite = 0.228
    """Swing hip offset per m the stance ankle is behind the pelvis."""
    swing_hip_offset: Finite = 0.177
    """Constant swing hip offset (rad): a longer step than the reference."""
    stance_hip_pitch_gain: Finite = 0.468
    """Stance hip offset per rad of pelvis tilt (levels the pelvis)."""
    stance_hip_pitch_rate_gain: Finite = -0.055
    """Stance hip offset per rad/s of pelvis angular velocity."""
    stance_hip_offset: Finite = -0.436
    """Constant stance hip offset (rad): the stance leg pushes the body forward."""
    stance_ankle_speed_gain: Finite = -0.397
    """Stance ankle offset per m/s of speed above the target (dorsiflexes, tipping the shank forward, when slow)."""
    stance_ankle_offset: Finite = 0.058
    """Constant stance ankle offset (rad)."""
    modes: Tuple[Tuple[str, Tuple[Tuple[str, float], ...]], ...] = (
        ("stairs_up", (("swing_hip_deg", 11.0), ("landing_knee_deg", 52.1), ("swing_knee_deg", 75.0))),)
    """The reference gait each activity label selects (``ActivityConfig.gaits``): its stairs-up mode, found by
    ``benchmarks/pd_search.py --stairs-mode --seed 2 --iterations 150`` from ``exo2d.shaping.STAIRS_UP_GAIT``
    (the RL policies' mode); () for one gait whatever the label."""

    def __post_init__(self) -> None:
        validate(self)
        object.__setattr__(self, "modes", ActivityConfig(gaits=self.modes).gaits)  # checked, by name, as the env's

    @classmethod
    def from_vector(cls, p: Sequence[float]) -> "PDConfig":
        """A config from the search's parameter vector (the order of ``vector()``)."""
        return cls(clock_hz=p[9], target_speed_mps=p[1], swing_hip_speed_gain=p[0], swing_hip_distance_gain=p[2],
                   swing_hip_offset=p[6], stance_hip_pitch_gain=p[3], stance_hip_pitch_rate_gain=p[4],
                   stance_hip_offset=p[7], stance_ankle_speed_gain=p[5], stance_ankle_offset=p[8])

    def vector(self) -> np.ndarray:
        """The parameters the search varies, as a vector."""
        return np.array([self.swing_hip_speed_gain, self.target_speed_mps, self.swing_hip_distance_gain,
                         self.stance_hip_pitch_gain, self.stance_hip_pitch_rate_gain, self.stance_ankle_speed_gain,
                         self.swing_hip_offset, self.stance_hip_offset, self.stance_ankle_offset, self.clock_hz])


def pd_env_options(config: PDConfig = PDConfig()) -> Dict[str, Any]:
    """``EnvConfig`` overrides of the env the PD baseline runs in (reference-relative joint targets, all joints
    driven)."""
    return {
        "action_mode": "residual",
        "residual_range_rad": config.residual_range_rad,
        "alternate_legs": False,
        "switch_rule": "clock",
        "gait": {"clock_hz": config.clock_hz},
        "activity": {"gaits": config.modes},
    }


class PDWalker:
    """A policy (observation in, action out) for an env made with ``pd_env_options``.

    It reads only the observation: the gait clock's sin/cos give the phase,
    and the pelvis tilt, speed and the stance ankle's position the feedback.
    """

    def __init__(self, observation_names: Sequence[str], control_hz: float = 30.0,
                 config: PDConfig = PDConfig()) -> None:
        names = list(observation_names)
        missing = [n for n in ("clock_sin", "clock_cos", "pelvis_angle", "pelvis_vx") if n not in names]
        if missing:
            raise Exo2DError("PDWalker needs an env with a gait clock "
                             f"(gait=GaitConfig(clock_hz=...)); missing {missing}")
        self.config = config
        self._i = {name: names.index(name) for name in
                   ("clock_sin", "clock_cos", "pelvis_angle", "pelvis_vx", "pelvis_angular_velocity", "l_foot_x",
                    "r_foot_x")}
        self._phase_step = config.clock_hz / control_hz

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        c, i, obs = self.config, self._i, observation
        phase = math.atan2(float(obs[i["clock_sin"]]), float(obs[i["clock_cos"]])) / (2 * math.pi) + self._phase_step
        swing = swing_leg(phase)
        stance = 1 - swing
        tilt, speed = float(obs[i["pelvis_angle"]]), float(obs[i["pelvis_vx"]])
        behind = -float(obs[i["r_foot_x" if stance else "l_foot_x"]])
        error = speed - c.target_speed_mps
        offsets = np.zeros(6)
        offsets[3 * swing] = c.swing_hip_speed_gain * error + c.swing_hip_distance_gain * behind + c.swing_hip_offset
        pitch_rate = float(obs[i["pelvis_angular_velocity"]])
        offsets[3 * stance] = (c.stance_hip_pitch_gain * tilt + c.stance_hip_pitch_rate_gain * pitch_rate
                               + c.stance_hip_offset)
        offsets[3 * stance + 2] = c.stance_ankle_speed_gain * error + c.stance_ankle_offset
        return np.clip(offsets / c.residual_range_rad, -1.0, 1.0).astype(np.float32)
