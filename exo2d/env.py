"""``Exo2DEnv``: the case report's six-joint exoskeleton as a Gymnasium environment."""

from __future__ import annotations

import collections
import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import Annotated, Any, Callable, Dict, List, Optional, Sequence, Tuple

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces

from .activity import ACTIVITIES, TERRAIN_OF, ActivityConfig, Emphasis, activity_of_label
from .body import ACTION_NAMES, JOINTS, LEGS, Biped, BodyConfig
from .checks import Finite, Interval, Names, Nested, Number, Numbers, OneOf, Positive, Switch, validate
from .constants import GRAVITY
from .chipmunk import SpaceStepper, biped_class
from .errors import Exo2DError
from .har_reward import (HARRewardConfig, grounded_span, har_reward_terms, metabolic_proxy, sole_over_drop_m,
                         stability_margin_cm, support_base, zero_moment_point)
from .reward import TERM_NAMES, RewardConfig, reward_terms
from .shaping import CLOCK_MIN_RATE, GaitConfig, r_foothold, r_imitation, r_slip, reference_pose, swing_leg
from .terrain import STAIRS_TO_STAY, Course, Terrain

NO_EMPHASIS = Emphasis()
"""The reward's emphasis without activities: no scaling, no cap (made once: a dataclass checks its fields when made)."""
ACTION_MODES = ("torque", "position", "residual")
"""What an action means: joint torques, joint-angle targets, or target offsets from the gait clock's reference pose."""
LEAN_INFO = ("distance", "fell", "physics_blowup", "time", "flight", "too_slow", "too_fast")
"""The info keys ``Exo2DEnv.keep_info`` can keep (the cheap ones; flight, too_slow and too_fast are absent after a
blow-up)."""
SWITCH_RULES = ("step", "timer", "touchdown", "clock")
"""When the moving leg changes: every control step, every ``switch_period_s``, on touchdown, or with the gait clock."""
REWARD_MODELS = ("case_report", "har", "both")
"""Which reward: the case report's eq. (3), the HAR paper's eq. (10), or their sum."""


def _activity_speeds(name: str, value: Any) -> Tuple[Tuple[str, float], ...]:
    """``value`` as (activity, m/s) pairs, each activity once and each speed a number in (0, 10], or an error
    naming ``name`` and the entry."""
    if not isinstance(value, (tuple, list)):
        raise Exo2DError(f"{name} must be (activity, m/s) pairs, got {value!r}")
    pairs = []
    for entry in value:
        if not (isinstance(entry, (tuple, list)) and len(entry) == 2):
            raise Exo2DError(f"{name}: each entry is (activity, m/s), got {entry!r}")
        activity, speed = entry
        if activity not in ACTIVITIES:
            raise Exo2DError(f"{name}: unknown activity {activity!r}: expected one of {', '.join(ACTIVITIES)}")
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not 0 < speed <= 10:
            raise Exo2DError(f"{name}[{activity!r}] must be a speed in (0, 10] m/s, got {speed!r}")
        pairs.append((activity, float(speed)))
    if len({a for a, _ in pairs}) != len(pairs):
        raise Exo2DError(f"{name} names an activity twice: {[a for a, _ in pairs]}")
    return tuple(pairs)


PER_JOINT = Numbers(3, Number(ge=0), names="hip, knee, ankle")
"""Three finite numbers >= 0, one per joint of a leg."""


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an episode; the defaults are the case report's setting."""

    # -- the body and the ground -------------------------------------------------------------------
    body: Annotated[BodyConfig, Nested] = field(default_factory=BodyConfig)
    """Body parameters (segment lengths, masses, torque limits, joint ranges)."""
    terrain: Annotated[Terrain, Nested] = field(default_factory=Terrain)
    """The ground (with an activity, its kind follows the activity)."""

    # -- the reward --------------------------------------------------------------------------------
    reward: Annotated[RewardConfig, Nested] = field(default_factory=RewardConfig)
    """Reward constants; the defaults are the case report's."""
    reward_model: Annotated[str, OneOf(REWARD_MODELS)] = "case_report"
    """Which reward: "case_report" (eq. 3), "har" (the HAR paper's eq. 10) or "both" (their sum)."""
    har_reward: Annotated[HARRewardConfig, Nested] = field(default_factory=HARRewardConfig)
    """Weights of the HAR paper's eq. (10)."""
    reward_leg: Annotated[str, OneOf(("moving", "stance"))] = "moving"
    """The leg the case report's terms are evaluated on: "moving" (the paper) or "stance"."""

    # -- control: what an action is, and how often -------------------------------------------------
    control_hz: Annotated[float, Number(gt=0, le=1000, unit="Hz")] = 30.0
    """Actions per second (a 0.3 s step, as in the authors' code, learned nothing better and ran 7-30x slower)."""
    physics_hz: Annotated[float, Number(gt=0, le=10000, unit="Hz")] = 240.0
    """Physics substeps per second; a whole multiple of ``control_hz``."""
    action_mode: Annotated[str, OneOf(ACTION_MODES)] = "torque"
    """What an action is: "torque", joint torques (the case report); "position", joint-angle targets in each
    joint's range; "residual", offsets from the gait clock's reference pose."""
    servo_gain: Positive = 10.0
    """In "position" and "residual" mode: joint speed commanded per radian of angle error (1/s), up to the
    actuator's speed limit."""
    residual_range_rad: Annotated[float, Number(gt=0, le=math.pi)] = 0.5
    """In "residual" mode: the target is the reference pose plus action times this (rad)."""
    servo_feedforward: Switch = False
    """In "residual" mode: add the reference's own joint speed to the servo's rate, so it tracks a moving reference
    without the lag of a proportional servo (speed / servo_gain: about 0.4 rad at the swing knee)."""

    # -- leg alternation (case report 2.2) ---------------------------------------------------------
    alternate_legs: Switch = True
    """Apply only the moving leg's torques (case report 2.2); False applies all six."""
    switch_rule: Annotated[str, OneOf(SWITCH_RULES)] = "step"
    """When the moving leg changes: "step" (every step, the paper's reading), "timer" or "touchdown"."""
    switch_period_s: Positive = 0.4
    """Seconds between switches with the "timer" rule."""
    min_swing_s: Positive = 0.2
    """With the "touchdown" rule: earliest switch after the last one (s)."""
    max_swing_s: Positive = 0.8
    """With the "touchdown" rule: a switch is forced after this long (s)."""
    touchdown_ahead_m: Finite = 0.05
    """With the "touchdown" rule: the swing ankle must land this far ahead of the stance ankle (m)."""
    first_moving_leg: Annotated[str, OneOf(LEGS)] = "left"
    """The leg driven by the first action of an episode."""
    stance_stiffness: Annotated[Tuple[float, float, float], PER_JOINT] = (600.0, 600.0, 150.0)
    """Springs (hip, knee, ankle; N m/rad) holding the stance leg at its angles from the moment it became the stance
    leg."""
    stance_damping: Annotated[Tuple[float, float, float], PER_JOINT] = (30.0, 30.0, 5.0)
    """Damping of those springs (hip, knee, ankle; N m s/rad)."""
    stance_actuated: Annotated[Tuple[str, ...], Names(JOINTS)] = ()
    """Stance-leg joints ("hip", "knee", "ankle") driven by the action instead of held by springs."""

    # -- the start and the end of an episode -------------------------------------------------------
    max_episode_seconds: Annotated[float, Number(gt=0, le=3600, unit="s")] = 20.0
    """Simulated time after which the episode is truncated (s)."""
    reset_noise_rad: Annotated[float, Number(ge=0, le=1)] = 0.05
    """Initial joint angles are drawn uniformly within this of standing straight (rad)."""
    fall_height: Finite = -0.35
    """A fall: the pelvis below this height (m, reward frame: 0 = standing hip height)."""
    fall_tilt_deg: Annotated[float, Number(gt=0, le=180)] = 45.0
    """A fall: the pelvis tilted more than this (degrees)."""
    max_body_speed: Positive = 50.0
    """The pelvis faster than this (m/s) counts as a physics blow-up and ends the episode."""
    max_angular_speed: Positive = 500.0
    """A segment spinning faster than this (rad/s) counts as a physics blow-up."""

    # -- the gait clock and symmetry ---------------------------------------------------------------
    gait: Annotated[GaitConfig, Nested] = field(default_factory=GaitConfig)
    """A gait clock and an imitation term (not in the case report; off by default)."""
    mirror_phase: Switch = False
    """Phase-based mirroring (needs the gait clock): in the second half of each stride the observation is the
    mirrored one (left and right swapped, the clock half a stride on) and the action's halves are swapped, so
    one policy acts for "the leg that started the stride" and both legs get the same control."""
    clock_rate_action: Annotated[float, Number(ge=0, le=1 - CLOCK_MIN_RATE)] = 0.0
    """A seventh action sets the gait clock's rate (needs the gait clock): over each control step the clock runs
    at 1 + this * action of ``clock_hz`` (action -1 to 1), so the policy can hold a stride back or hurry it; 0:
    off, six actions (the case report's)."""

    # -- activities (the HAR paper) ----------------------------------------------------------------
    activity: Annotated[ActivityConfig, Nested] = field(default_factory=ActivityConfig)
    """Activities (HAR paper): none by default; the activity picks the terrain, the reward emphasis and a one-hot."""

    # -- measures ----------------------------------------------------------------------------------
    measure_effort: Switch = False
    """Measure joint work, the ZMP and its stability margin every step (into ``info``; on whenever eq. 10 is used)."""

    # -- experiments: training devices beyond the case report (off by default) ---------------------
    flight_limit_s: Annotated[Optional[float], Number(gt=0, optional=True, unit="s")] = None
    """End the episode when both feet are off the ground this long (s); None: never (a walk keeps a foot down)."""
    min_speed_mps: Annotated[Optional[float], Number(gt=0, le=10, optional=True, unit="m/s")] = None
    """End the episode when the pelvis falls behind a line moving at this speed (m/s); None: never."""
    max_speed_mps: Tuple[Tuple[str, float], ...] = ()
    """A pace to keep: (activity, m/s) pairs; the episode ends when the pelvis's mean forward speed over the last
    ``max_speed_window_s`` of that activity is above it (``info["too_fast"]``): a cap on the speed itself, where
    ``Emphasis.speed_cap_mps`` caps only what speed earns. (): never."""
    max_speed_window_s: Annotated[float, Number(gt=0, le=10, unit="s")] = 1.0
    """The time over which that mean speed is taken (s); a window starts again when the activity changes."""
    push_mps: Annotated[float, Number(ge=0, le=5, unit="m/s")] = 0.0
    """Pushes (legged_gym's, Rudin et al. 2021): every ``push_interval_s`` the whole body's forward speed changes by
    an amount drawn from -push_mps to +push_mps, so that the policy meets, and learns its way back from, speeds
    its own gait seldom reaches. 0 (the default): none."""
    push_interval_s: Annotated[Tuple[float, float], Interval(closed=True, within=(0.1, 60.0))] = (1.0, 3.0)
    """Seconds from the start to the first push and between pushes, drawn from this range each time."""
    min_speed_grace_s: Annotated[float, Number(ge=0, unit="s")] = 2.0
    """Head start of that line (s): it leaves x = 0 at this time."""
    min_speed_final_mps: Annotated[Optional[float], Number(gt=0, le=10, optional=True, unit="m/s")] = None
    """The line speeds up from min_speed_mps (as it leaves x = 0) to this over min_speed_ramp_s; None: constant."""
    min_speed_ramp_s: Annotated[float, Number(gt=0, unit="s")] = 6.0
    """How long the line takes to reach min_speed_final_mps (s)."""
    terrain_scan_m: Annotated[Tuple[float, ...], Numbers(each=Number(ge=-2, le=2, unit="m"), empty=True)] = ()
    """Sense the ground at these distances ahead of the pelvis (m; BipedalWalker's lidar, in one dimension): each
    adds the ground's height there minus under the pelvis to the observation. () (the default): blind, as an
    exoskeleton with IMUs and joint encoders is."""
    memory_steps: Annotated[Tuple[int, ...], Numbers(each=Number(whole=True, ge=1, le=300), empty=True)] = ()
    """A memory of proprioception (blind terrain, Siekmann et al. 2021 use an LSTM): for each number k, the body's
    readings of k control steps ago are appended to the observation (``MEMORY_ENTRIES``: the joints' angles and
    speeds, the foot contacts, the pelvis's tilt, turning rate and velocity: what an exoskeleton's encoders and
    IMU measure). () (default): none."""

    def __post_init__(self) -> None:
        validate(self)
        ratio = self.physics_hz / self.control_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise Exo2DError(
                f"EnvConfig.physics_hz ({self.physics_hz!r}) must be a whole multiple of "
                f"control_hz ({self.control_hz!r})"
            )
        if self.min_swing_s > self.max_swing_s:
            raise Exo2DError(f"EnvConfig.min_swing_s ({self.min_swing_s}) must not exceed "
                             f"max_swing_s ({self.max_swing_s})")
        needs_clock = [option for option, used in (("action_mode 'residual'", self.action_mode == "residual"),
                                                   ("mirror_phase", self.mirror_phase),
                                                   ("switch_rule 'clock'", self.switch_rule == "clock")) if used]
        if self.clock_rate_action > 0:
            needs_clock.append("clock_rate_action")
        if needs_clock and not self.gait.enabled:
            raise Exo2DError(f"EnvConfig.{needs_clock[0]} needs gait=GaitConfig(clock_hz=...) > 0 (a gait clock)")
        object.__setattr__(self, "max_speed_mps", _activity_speeds("EnvConfig.max_speed_mps", self.max_speed_mps))
        if self.min_speed_final_mps is not None:
            if self.min_speed_mps is None:
                raise Exo2DError("EnvConfig.min_speed_final_mps needs min_speed_mps (the speed the line starts at)")
            if self.min_speed_final_mps < self.min_speed_mps:
                raise Exo2DError(f"EnvConfig.min_speed_final_mps must be a number >= min_speed_mps "
                                 f"({self.min_speed_mps}), got {self.min_speed_final_mps!r}")

    def for_evaluation(self) -> "EnvConfig":
        """This env without its training-only devices, for measuring a policy: full-height stairs (no height
        curriculum), the stated slope and tread (no range), no speed line and no flight limit, so only a fall ends
        an episode early; and episodes start at rest (no run-up)."""
        return dataclasses.replace(self, terrain=dataclasses.replace(self.terrain, step_rise_range_m=None,
                                                                     step_rise_increment_m=None,
                                                                     slope_range_deg=None, step_run_range_m=None),
                                   activity=dataclasses.replace(self.activity, run_up_policy=None, run_up_legs=()),
                                   min_speed_mps=None, min_speed_final_mps=None, flight_limit_s=None,
                                   max_speed_mps=(), push_mps=0.0)

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.physics_hz / self.control_hz))

    @property
    def measures_effort(self) -> bool:
        """Whether joint work and the ZMP are measured (asked for, or needed by the reward)."""
        return self.measure_effort or self.reward_model != "case_report"

    @property
    def max_episode_steps(self) -> int:
        """Control steps in a full episode."""
        return int(math.ceil(self.max_episode_seconds * self.control_hz - 1e-9))


def observation_table(config: Optional[EnvConfig] = None) -> List[Tuple[str, float, float]]:
    """Every observation entry, in order, as (name, low, high): the one place the layout is declared.

    ``Exo2DEnv._observation`` computes the values in this order; values beyond
    the bounds are clipped (a body past them has blown up). A gait clock adds
    two entries, an activity one-hot one per activity, a terrain scan one per distance.
    """
    c = config if config is not None else EnvConfig()
    reach = 2.0 * c.body.standing_hip_height + c.body.hip_spacing
    speed, spin = c.max_body_speed, c.max_angular_speed
    rows: List[Tuple[str, float, float]] = []
    for leg in ("l", "r"):
        for joint in ("hip", "knee", "foot"):
            rows += [(f"{leg}_{joint}_x", -reach, reach), (f"{leg}_{joint}_y", -reach, reach)]
    rows += [("pelvis_height", -reach, 5.0), ("pelvis_angle", -math.pi, math.pi), ("pelvis_vx", -speed, speed),
             ("pelvis_vy", -speed, speed), ("pelvis_angular_velocity", -spin, spin)]
    rows += [(f"{name}_angle", -2 * math.pi, 2 * math.pi) for name in ACTION_NAMES]
    rows += [(f"{name}_velocity", -2 * spin, 2 * spin) for name in ACTION_NAMES]
    rows += [(name, 0.0, 1.0) for name in ("l_foot_contact", "r_foot_contact", "next_drives_left", "next_drives_right",
                                            "time_remaining")]
    if c.gait.enabled:
        rows += [("clock_sin", -1.0, 1.0), ("clock_cos", -1.0, 1.0)]
    if c.activity.one_hot:
        rows += [(f"activity_{name}", 0.0, 1.0) for name in ACTIVITIES]
    rows += [(f"ground_ahead_{d:+.2f}m", -reach, reach) for d in c.terrain_scan_m]
    now = {name: (low, high) for name, low, high in rows}
    rows += [(memory_name(name, k), *now[name]) for k in c.memory_steps for name in MEMORY_ENTRIES]
    return rows


MEMORY_ENTRIES: Tuple[str, ...] = (
    *(f"{name}_angle" for name in ACTION_NAMES), *(f"{name}_velocity" for name in ACTION_NAMES),
    "l_foot_contact", "r_foot_contact", "pelvis_angle", "pelvis_angular_velocity", "pelvis_vx", "pelvis_vy")
"""The observation entries ``EnvConfig.memory_steps`` remembers: proprioception only, no positions in the world."""


def memory_name(name: str, steps_ago: int) -> str:
    """The observation entry holding entry ``name``'s value of ``steps_ago`` control steps ago."""
    return f"{name}_{steps_ago}_ago"


def memory_source(name: str) -> Optional[Tuple[str, int]]:
    """(entry, steps ago) of a memory entry's name (``memory_name``), None for any other entry."""
    base, sep, rest = name.rpartition("_ago")
    if sep and not rest:
        entry, _, steps = base.rpartition("_")
        if entry in MEMORY_ENTRIES and steps.isdigit():
            return entry, int(steps)
    return None


def action_names(config: Optional[EnvConfig] = None) -> Tuple[str, ...]:
    """Names of the action's entries, in order: the six joints, and the clock's rate with ``clock_rate_action``."""
    return ACTION_NAMES + (("clock_rate",) if config is not None and config.clock_rate_action > 0 else ())


def action_size(config: Optional[EnvConfig] = None) -> int:
    """How many actions the env takes (``action_names``)."""
    return len(action_names(config))


def observation_names(config: Optional[EnvConfig] = None) -> Tuple[str, ...]:
    """Names of the observation's entries, in order (see ``Exo2DEnv``); a gait clock adds two."""
    return tuple(name for name, _, _ in observation_table(config))


def mirrored_name(name: str) -> str:
    """The entry that holds ``name``'s value in the mirrored observation (left and right swapped)."""
    remembered = memory_source(name)
    if remembered is not None:
        return memory_name(mirrored_name(remembered[0]), remembered[1])
    for side, other in (("l_", "r_"), ("r_", "l_")):
        if name.startswith(side):
            return other + name[len(side):]
    for side, other in (("_left", "_right"), ("_right", "_left")):
        if name.endswith(side):
            return name[:-len(side)] + other
    return name


class Exo2DEnv(gym.Env):
    """A bipedal lower-limb exoskeleton with six actuated joints learning to walk (case report).

    A Pymunk model (``exo2d.body``) in the sagittal plane: a pelvis whose two hip
    points are 0.2 m apart (the hip joints themselves, or with
    ``BodyConfig(hips_on_one_axis=True)`` markers, the joints at the pelvis
    centre), 0.4 m thighs and shanks, feet, on flat ground with friction.
    Control at ``control_hz`` (30 Hz), physics at ``physics_hz`` (240 Hz).

    ## Action space
    ``Box(-1, 1, (6,))`` in the case report's order (eq. 2)
    ``[l_hip, l_knee, l_foot, r_hip, r_knee, r_foot]``, scaled by the body's torque
    limits (80, 80, 30 N m). Values outside [-1, 1] are clipped; a NaN, an
    infinite value or a wrong shape raises ``ValueError``. With
    ``clock_rate_action`` a seventh entry sets the gait clock's rate.

    With ``alternate_legs=True`` (default) only the *moving* leg's torques are
    applied (case report 2.2) and the other, stance leg is held at the angles it
    had when it became the stance leg by damped rotary springs (the
    exoskeleton's brakes). The moving leg is fixed for the whole step and
    decided at step boundaries by ``switch_rule``: "step" alternates every
    step (the paper), "timer" every ``switch_period_s``, "touchdown" when the
    swing foot lands ahead of the stance foot after ``min_swing_s`` (forced at
    ``max_swing_s``). With ``alternate_legs=False`` all six torques are applied,
    nothing holds either leg, and the moving leg only says which leg the reward
    is evaluated on.

    ## Observation space
    ``Box(low, high, (34,))``, named by ``observation_names()``, with finite
    bounds (values beyond them are clipped; a body past them has blown up):

    | index | entries |
    |---|---|
    | 0-11 | hip, knee, foot (ankle) x and y, left leg then right, from the pelvis centre (m): the paper's state (1) |
    | 12-16 | pelvis height (m, 0 = standing hip height), angle (rad), velocity x, y (m/s), angular velocity (rad/s) |
    | 17-22 | joint angles (rad), action order |
    | 23-28 | joint angular velocities (rad/s), action order |
    | 29-30 | foot contacts (1 touching the ground, 0 not), left and right |
    | 31-32 | whether the next action drives the left / the right leg (1 or 0) |
    | 33 | time remaining, 1 at reset to 0 at truncation (training uses gamma = 1) |

    ## Rewards
    The case report's eq. (3), ``exo2d.reward.reward_terms``, evaluated on the
    leg moved in the step, in a frame where y = 0 is the standing hip height.
    ``info["reward_terms"]`` holds the six terms; they sum to the reward.

    ## Starting state
    Standing on both feet with each joint angle drawn uniformly within
    ``reset_noise_rad`` of straight (knees only flexed), the lowest sole point
    1 mm above the ground, at rest; ``first_moving_leg`` moves first.

    ## Episode end
    Terminated when the pelvis is below ``fall_height`` or tilted more than
    ``fall_tilt_deg`` (``info["fell"]``), or when the physics blows up
    (``info["physics_blowup"]``; the last finite observation is returned).
    With ``flight_limit_s`` set, also terminated when both feet have been off
    the ground that long (``info["flight"]``); with ``min_speed_mps`` set, when
    the pelvis falls behind a line that leaves x = 0 at ``min_speed_grace_s``
    and moves at that speed, rising to ``min_speed_final_mps`` over
    ``min_speed_ramp_s`` if set (``info["too_slow"]``); with ``max_speed_mps``
    set for the activity, when the pelvis's mean speed over the last
    ``max_speed_window_s`` of it is above that pace (``info["too_fast"]``). Truncated after
    ``max_episode_seconds`` (20 s).

    ## Info
    ``reward_terms`` (dict of the six terms), ``moving_leg`` (the leg driven in
    the step just taken, "left"/"right"), ``next_moving_leg``, ``distance``
    (pelvis x progress since reset, m), ``fell``, ``physics_blowup``, ``time`` (s),
    ``foot_contacts`` (left, right), ``foot_slip_speed`` (horizontal speed of each
    sole at its contact points, m/s), ``ankles`` (world x, y of the left and
    right ankle, m), ``sole_heights`` (each sole's lowest point above the ground,
    m), ``flight``, ``too_slow`` and ``too_fast``. ``keep_info(keys)`` keeps only some of the
    cheap ones (``LEAN_INFO``), as training does.

    ## Beyond the case report (all off by default)
    ``action_mode="position"`` (joint-angle targets) or ``"residual"`` (offsets
    from a reference gait on a clock, ``gait=GaitConfig(clock_hz=...)``) for
    position-controlled actuators; ``reward_leg="stance"``; ``stance_actuated``;
    ``flight_limit_s``, ``min_speed_mps`` and ``max_speed_mps`` terminations; pushes (``push_mps``, training
    only, as those); the ``imitation`` and
    ``slip`` reward terms of ``exo2d.shaping``, which then appear in
    ``info["reward_terms"]`` too; ``mirror_phase`` (in the second half of each
    stride the observation is mirrored, left and right swapped and the clock
    half a stride on, and the action's halves are swapped);
    ``servo_feedforward``; ``terrain_scan_m`` (the ground's height at distances
    ahead of the pelvis, appended to the observation: not blind any more);
    ``memory_steps`` (the body's readings of k control steps ago, appended to
    the observation: a memory, still blind). The
    ``walk`` training preset uses several of them.
    With activities (``activity=ActivityConfig(...)``), ``ActivityConfig.gaits``
    gives the reference gait each activity *label* selects, as an exoskeleton's
    modes do (a stairs mode: more hip and knee flexion); the label, not the true
    activity, picks it, so a wrong HAR label means a wrong mode.

    ## Arguments
    ``Exo2DEnv(render_mode=None, config=None, **overrides)``: ``config`` is an
    ``EnvConfig`` and any of its fields can be overridden by keyword, e.g.
    ``gym.make("exo2d/Exo2D-v0", alternate_legs=False, max_episode_seconds=10)``.
    ``render_mode`` is "rgb_array" (frames as H x W x 3 uint8 arrays) or
    "human" (a matplotlib window).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(self, render_mode: Optional[str] = None, config: Optional[EnvConfig] = None, **overrides: Any) -> None:
        config = config if config is not None else EnvConfig()
        if not isinstance(config, EnvConfig):
            raise Exo2DError(f"config must be an EnvConfig, got {config!r}")
        if overrides:
            known = {f.name for f in dataclasses.fields(EnvConfig)}
            unknown = sorted(set(overrides) - known)
            if unknown:
                raise Exo2DError(f"unknown Exo2DEnv option(s) {', '.join(unknown)}; valid options: "
                                 f"{', '.join(sorted(known))}")
            config = dataclasses.replace(config, **overrides)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise Exo2DError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.config = config
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": config.control_hz}
        table = observation_table(config)
        self.observation_names = tuple(name for name, _, _ in table)
        self._action_names = action_names(config)
        self.action_space = spaces.Box(-1.0, 1.0, (len(self._action_names),), dtype=np.float32)
        self._obs_low = np.array([low for _, low, _ in table], dtype=np.float32)
        self._obs_high = np.array([high for _, _, high in table], dtype=np.float32)
        self.observation_space = spaces.Box(self._obs_low.copy(), self._obs_high.copy(), dtype=np.float32)
        self._dt = 1.0 / config.physics_hz
        self._control_dt = 1.0 / config.control_hz
        self._substeps = config.substeps
        self._max_steps = config.max_episode_steps
        # Per joint (action order) as plain floats, which the step works in.
        actuated = [1.0 if joint in config.stance_actuated else 0.0 for joint in JOINTS]
        leg_masks = np.array([[1, 1, 1, *actuated], [*actuated, 1, 1, 1]], dtype=np.float64)
        # Torque limits with the left leg moving, the right leg moving, and both (no alternation).
        self._torque_limits = [(config.body.max_torques * mask).tolist() for mask in (*leg_masks, 1.0)]
        self._max_speeds = config.body.max_speeds.tolist()
        self._ranges = config.body.joint_ranges.tolist()
        held = np.array([0.0 if joint in config.stance_actuated else 1.0 for joint in JOINTS])
        self._stance_stiffness = tuple((np.array(config.stance_stiffness) * held).tolist())
        self._stance_damping = tuple((np.array(config.stance_damping) * held).tolist())
        # Phase mirroring: where each entry's value comes from, and which entries (the clock) change sign.
        names = self.observation_names
        self._mirror_order = [names.index(mirrored_name(name)) for name in names]
        self._mirror_negated = [names.index("clock_sin"), names.index("clock_cos")] if config.gait.enabled else []
        # The memory: the remembered entries' places in the observation, and their last readings (newest first).
        self._memory_index = [names.index(name) for name in MEMORY_ENTRIES] if config.memory_steps else []
        self._memory: Optional[collections.deque] = None
        # The pace to keep per activity (max_speed_mps), and the pelvis's distances over its window (one more than
        # the window's control steps: the first is where the window begins).
        self._max_speeds_of = dict(config.max_speed_mps)
        self._recent_m: collections.deque = collections.deque(
            maxlen=max(1, int(round(config.max_speed_window_s * config.control_hz))) + 1)
        # The adaptive stair curriculum (Terrain.step_rise_increment_m): this env's stair height, and how its last
        # episode ended (whether at its time limit, and the height it gained or lost on stairs).
        self._stair_rise: Optional[float] = None
        self._last_episode: Optional[Tuple[bool, float]] = None
        self._mirrored = False
        self._renderer = None
        self.space: Optional[pymunk.Space] = None
        self.biped: Optional[Biped] = None
        self._activity_schedule: Optional[Callable[[float], Tuple[str, str]]] = None  # set_activity_schedule
        self._ended = self._warned_ended = False  # the episode has ended; step() after it warned
        self._activity: Optional[str] = None
        self._label: Optional[str] = None
        self._reference: GaitConfig = config.gait
        self._info_keys: Optional[Tuple[str, ...]] = None  # keep_info: step's info holds only these
        self._blend_from: Optional[GaitConfig] = None
        self._blend_start = 0.0
        self._measures: Dict[str, float] = {}
        self._last_terms: Dict[str, float] = {}

    def set_reference_gait(self, gait: GaitConfig) -> None:
        """Move the reference gait (a training curriculum, ``exo2d.presets.GaitSchedule``); from the next step on.

        Only the reference's shape may change: the clock stays on (the
        observation has it) and keeps its rate.
        """
        if not isinstance(gait, GaitConfig) or gait.clock_hz != self.config.gait.clock_hz:
            raise Exo2DError("set_reference_gait needs a GaitConfig with "
                             f"clock_hz={self.config.gait.clock_hz}, got {gait!r}")
        self.config = dataclasses.replace(self.config, gait=gait)
        self._reference = self._mode_gait()  # the curriculum moves the reference at once; only modes blend

    def _mode_gait(self) -> GaitConfig:
        """The reference gait of the current label: the env's gait with the label's mode on top
        (``ActivityConfig.gaits``)."""
        changes = self.config.activity.gait_changes_of(self._label)
        return dataclasses.replace(self.config.gait, **dict(changes)) if changes else self.config.gait

    def _hold_ankle_stops(self) -> None:
        """Move the ankles' stops towards the current label's (``ActivityConfig.ankle_ranges``), as far as the
        ankles allow now (``Biped.set_ankle_stops``); called every step until they are there. The ankles' servo
        targets keep within the label's range at once (a narrower one drives the ankle back inside it)."""
        if not self.config.activity.ankle_ranges or getattr(self, "biped", None) is None:
            return
        wanted = self.config.activity.ankle_range_of(self._label, self.config.body.ankle_range_deg)
        target = tuple(math.radians(a) for a in wanted)
        self._ranges[2] = self._ranges[5] = list(target)  # the ankles', in the action's order
        if self._ankle_stops != target:
            self._ankle_stops = self.biped.set_ankle_stops(*target)

    def _select_reference(self, at_reset: bool = False) -> None:
        """Select the current label's reference gait (``_mode_gait``).

        A new mode blends in over ``ActivityConfig.mode_blend_s`` from the
        reference in use (at reset: from the walking one, as the walker starts
        from standing), so a change of label never makes the targets jump.
        """
        new = self._mode_gait()
        old = self.config.gait if at_reset else self._reference
        if new != old and self.config.activity.mode_blend_s > 0:
            self._blend_from, self._blend_start = old, (0.0 if at_reset else self._time)
        elif at_reset:
            self._blend_from = None
        self._reference = new

    def _reference_pose(self, time: float) -> Tuple[float, ...]:
        """The six reference joint angles at ``time`` (s): the current mode's, blended in from the last one's, and
        grown from standing over the episode's first ``GaitConfig.start_ramp_s``."""
        return self._grown(self._mode_pose(time), time)

    def mode_offset(self) -> Tuple[float, ...]:
        """What the current label's gait mode adds to the reference pose of the coming step (rad, in the order of
        the policy's action: with ``mirror_phase``, the mirrored one when the policy sees the mirrored body; blended
        in as the actions see it): the env's reference less the one of its own gait without a mode.

        A controller that is not told the label (``exo2d.distill``'s blind student) tracks the gait without a
        mode, so an expert's residual action means its own offset plus this one."""
        time = self._time + self._control_dt
        own = self._grown(reference_pose(self._phase(time), self.config.gait), time)
        offset = tuple(m - o for m, o in zip(self._reference_pose(time), own))
        return offset[3:] + offset[:3] if self._mirrored else offset

    def _grown(self, pose: Tuple[float, ...], time: float) -> Tuple[float, ...]:
        """``pose`` grown from standing over the episode's first ``GaitConfig.start_ramp_s``."""
        ramp = self.config.gait.start_ramp_s
        if ramp > 0 and time < ramp:  # the episode's start: the reference grows from standing
            weight = max(time, 0.0) / ramp
            return tuple(weight * q for q in pose)
        return pose

    def _mode_pose(self, time: float) -> Tuple[float, ...]:
        """The current mode's reference at ``time``, blended in from the last mode's over ``mode_blend_s``."""
        phase = self._phase(time)
        pose = reference_pose(phase, self._reference)
        weight = self._blend_weight(time)
        if weight >= 1.0:
            return pose
        old = reference_pose(phase, self._blend_from)
        return tuple(o + weight * (n - o) for o, n in zip(old, pose))

    def _blend_weight(self, time: float) -> float:
        """How far the current mode has blended in at ``time``, 0 to 1 (1: no blend under way)."""
        if self._blend_from is None:
            return 1.0
        return min(1.0, max(0.0, (time - self._blend_start) / self.config.activity.mode_blend_s))

    def _next_stair_rise(self, terrain: Terrain) -> Optional[float]:
        """The stair height of the coming episode under an adaptive curriculum (``Terrain.step_rise_increment_m``):
        the range's low end at first, then one increment up after an episode on stairs that lasted to its time
        limit, one down after one that ended early with less than ``STAIRS_TO_STAY`` stairs gained. None: no
        adaptive curriculum."""
        if terrain.step_rise_increment_m is None:
            return None
        low, high = terrain.step_rise_range_m
        if self._stair_rise is None:
            self._stair_rise = low
        elif self._last_episode is not None:
            lasted, climbed = self._last_episode
            if lasted:
                self._stair_rise = min(self._stair_rise + terrain.step_rise_increment_m, high)
            elif climbed < STAIRS_TO_STAY * self._stair_rise:
                self._stair_rise = max(self._stair_rise - terrain.step_rise_increment_m, low)
        self._last_episode = None
        return self._stair_rise

    def _record_episode_end(self, lasted: bool) -> None:
        """For the adaptive stair curriculum: how the episode just ended, if it ended on stairs."""
        if self.config.terrain.step_rise_increment_m is not None and self.course.kind.startswith("stairs"):
            climbed = abs(self.course.height_at(self._state.pelvis_position[0]) - self.course.height_at(self._x0))
            self._last_episode = (lasted, climbed)

    @property
    def stair_rise_m(self) -> float:
        """The height of this episode's stairs (m): the terrain's, or a curriculum's."""
        return self.course.terrain.step_rise_m if self.biped is not None else self.config.terrain.step_rise_m

    # -- Gymnasium API -----------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        if options is not None and not isinstance(options, dict):
            raise Exo2DError(f"reset(options=...) must be a dict (or None), got {options!r}")
        super().reset(seed=seed)
        self._ended = self._warned_ended = False
        c = self.config
        noise = c.reset_noise_rad
        angles = self.np_random.uniform(-noise, noise, size=6)
        angles[[1, 4]] = -np.abs(angles[[1, 4]])  # knees cannot hyperextend
        self._activity = self._label = None
        self._pending_label: Optional[Tuple[float, str]] = None  # (time, label) still to be told: tell_label_at
        self._next_activity_s = math.inf
        terrain = c.terrain
        if c.activity.enabled:
            first = (options or {}).get("activity")
            walk_first = first is None and c.activity.activity == "random" and c.activity.walk_first_s[1] > 0 and (
                c.activity.walk_first_share >= 1.0 or self.np_random.uniform() < c.activity.walk_first_share)
            if walk_first:
                first = "walk"  # walked in, then the drawn activity begins as a change
                self._next_activity_s = float(self.np_random.uniform(*c.activity.walk_first_s))
            elif first is None and c.activity.activity == "random":
                first = c.activity.choices[int(self.np_random.integers(len(c.activity.choices)))]
                if c.activity.period_s > 0:
                    self._next_activity_s = c.activity.period_s
            first = activity_of_label(first if first is not None else c.activity.activity)
            label = (options or {}).get("label")
            self._activity, self._label = first, activity_of_label(label) if label is not None else first
            if label is None and c.activity.first_label_s > 0:  # told "walk" until the first HAR window is in
                self._label, self._pending_label = "walk", (c.activity.first_label_s, first)
            terrain = dataclasses.replace(terrain, kind=TERRAIN_OF[first])
        elif options and (options.get("activity") is not None or options.get("label") is not None):
            raise Exo2DError("reset(options={'activity': ..., 'label': ...}) needs an env made with "
                             "activity=ActivityConfig(activity=...)")
        self._select_reference(at_reset=True)
        self._memory = None  # the first observation fills it
        self.space = pymunk.Space()
        self.space.gravity = (0.0, -GRAVITY)
        self.course: Course = terrain.course(self.np_random, self._next_stair_rise(terrain))
        self.course.add_to(self.space)
        self.biped = biped_class()(self.space, c.body, angles, self.course.height_at)
        self._stepper = SpaceStepper(self.space)
        self._ankle_stops = tuple(math.radians(a) for a in c.body.ankle_range_deg)  # where the body put them
        self._hold_ankle_stops()
        self._required_m = -c.min_speed_mps * c.min_speed_grace_s if c.min_speed_mps is not None else 0.0
        self._recent_m.clear()  # the distances of the activity's last max_speed_window_s
        self._x0 = self.biped.pelvis.position.x
        self._time = 0.0
        self._next_push_s = self._push_gap() if c.push_mps > 0 else math.inf
        self._clock_lag = 0.0  # strides the clock is behind time * clock_hz (clock_wait_mps, clock_rate_action)
        self._steps = 0
        self._swing_time = 0.0
        self._airborne_s = 0.0
        self._moving = LEGS.index(c.first_moving_leg)
        self._state = self.biped.state()
        self._world_soles = self.biped.sole_heights(self._state)
        if c.alternate_legs:
            stance = 1 - self._moving
            self.biped.hold(stance, self._state.joint_angles[3 * stance: 3 * stance + 3], self._stance_stiffness,
                            self._stance_damping)
        self._set_positions(self._state)
        self._read_contacts()
        self._measures: Dict[str, float] = {}
        self._last_terms = self._zero_terms()
        self._last_obs = self._observation()
        info = {"moving_leg": None, "next_moving_leg": LEGS[self._moving], "distance": 0.0, "fell": False,
                "physics_blowup": False, "time": 0.0, **self._feet_info()}
        if c.activity.enabled:
            info.update(activity=self._activity, activity_label=self._label)
        if self.render_mode == "human":
            self.render()
        return self._last_obs.copy(), info

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        if self.biped is None:
            raise RuntimeError("call reset() before step()")
        if self._ended and not self._warned_ended:
            warnings.warn("Exo2DEnv.step() after the episode ended (terminated or truncated): the physics goes on "
                          "from the end state; call reset() for a new episode", stacklevel=2)
            self._warned_ended = True
        action = self._check_action(action)
        clock_action = action.pop() if len(action) > 6 else 0.0  # the clock's rate (clock_rate_action)
        moving = self._moving
        scored = moving if self.config.reward_leg == "moving" else 1 - moving
        hip_prev_x = self._points[scored][0][0]
        previous = self._state
        # 1. the action drives the actuators (and a training push comes, when one is due)
        self._actuate(action, moving)
        if self._time >= self._next_push_s:
            self._push()
        # 2. the physics runs for one control step
        impulses = self._simulate()
        truncated = self._steps >= self._max_steps
        # 3. the body is read out; a blow-up ends the episode with the last finite observation
        state = self.biped.state()
        if self._blew_up(state):
            self._last_terms = dict.fromkeys(self._last_terms, 0.0)
            self._ended = True
            self._record_episode_end(lasted=False)
            return self._last_obs.copy(), 0.0, True, truncated, self._info(moving, fell=False, blowup=True)
        self._read_out(state)
        # 4. measures, then the reward (the HAR paper's terms use the measures)
        if self.config.measures_effort:
            self._measures = self._measure(previous, self._joint_work(impulses, previous.joint_velocities))
        self._last_terms = self._get_rew(scored, hip_prev_x)
        reward = float(sum(self._last_terms.values()))
        # 5. the episode's end, from the body's state
        fell, flight, too_slow, too_fast = self._episode_end()
        # 6. the gait clock, the moving leg, the activity and the label (its ankle stops) for the next step
        self._advance_clock(clock_action)
        self._update_moving_leg()
        self._next_activity()
        self._hold_ankle_stops()
        # 7. what the policy sees, and the info
        self._last_obs = self._observation()
        info = self._info(moving, fell=fell, blowup=False, flight=flight, too_slow=too_slow, too_fast=too_fast)
        cut_short = flight or too_slow or too_fast  # ended by a training device, not by a fall
        if self.render_mode == "human" and not cut_short:
            self.render()
        self._ended = fell or cut_short or truncated
        if self._ended:
            self._record_episode_end(lasted=not (fell or cut_short))
        return self._last_obs.copy(), reward, fell or cut_short, truncated, info

    def _get_rew(self, scored: int, hip_prev_x: float) -> Dict[str, float]:
        """The reward's terms for the step just taken; the reward is their sum. A student's place to edit.

        ``scored`` is the leg the case report's terms are evaluated on and
        ``hip_prev_x`` its hip's x before the step. Every term added here shows
        up in ``info["reward_terms"]`` (its names are taken from this method at
        reset), in the renderer's panel and in the evaluation's means.
        """
        c = self.config
        emphasis = self._emphasis() or NO_EMPHASIS
        terms: Dict[str, float] = {}
        if c.reward_model != "har":
            leg = self._points[scored]
            hip_l, hip_r = self._hip_points
            terms = reward_terms(leg[0], leg[1], leg[2], hip_prev_x, hip_l, hip_r, c.reward, self._control_dt,
                                 emphasis.speed_cap_mps, emphasis.over_cap_cost).as_dict()
            terms["forward"] *= emphasis.speed
            if c.gait.imitation_weight > 0:
                reference = self._reference_pose(self._time)
                terms["imitation"] = r_imitation(self._state.joint_angles, reference, c.gait)
            if c.gait.slip_weight > 0:
                terms["slip"] = r_slip(self._slip, self._contacts, c.gait)
            if c.gait.foothold_weight > 0:
                ends = self.biped.sole_ends(self._state)
                overhangs = [sole_over_drop_m(tuple(ends[leg, 0]), tuple(ends[leg, 1]), self.course.height_at)
                             for leg in range(2)]
                terms["foothold"] = r_foothold(overhangs, self._contacts, c.gait)
        if c.reward_model != "case_report":
            m = self._measures
            terms.update(har_reward_terms(m["v_forward_mps"], m["metabolic_w_per_kg"], m["stability_cm"], c.har_reward,
                                          emphasis.speed, emphasis.stability, emphasis.speed_cap_mps,
                                          emphasis.over_cap_cost))
        return terms

    def _emphasis(self):
        """The current activity's reward emphasis (None without activities)."""
        return self.config.activity.emphasis_of(self._activity) if self._activity is not None else None

    def _actuate(self, action: List[float], moving: int) -> None:
        """Turn the action into motor torques or servo rates (plain floats: numpy's per-call cost outweighs six
        numbers)."""
        c = self.config
        if self._mirrored:  # the policy saw the mirrored body: its first half is for the right leg
            action = action[3:] + action[:3]
        # Each joint's torque limit this step: 0 for the stance leg's held joints with leg alternation.
        limits = self._torque_limits[moving] if c.alternate_legs else self._torque_limits[2]
        if c.action_mode == "torque":
            self.biped.set_torques([a * limit for a, limit in zip(action, limits)])
            return
        if c.action_mode == "position":  # the action spans each joint's range
            target = [low + (a + 1.0) * 0.5 * (high - low) for a, (low, high) in zip(action, self._ranges)]
        else:  # residual: around the reference pose of the coming step, within each joint's range
            reference = self._reference_pose(self._time + self._control_dt)
            target = [min(max(q + a * c.residual_range_rad, low), high)
                      for q, a, (low, high) in zip(reference, action, self._ranges)]
        errors = [c.servo_gain * (q_target - q) for q_target, q in zip(target, self._state.joint_angles)]
        if c.servo_feedforward and c.action_mode == "residual":  # plus the reference's joint speeds over the step
            now = self._reference_pose(self._time)
            errors = [e + (q_next - q_now) / self._control_dt for e, q_next, q_now in zip(errors, reference, now)]
        rates = [min(max(e, -speed), speed) for e, speed in zip(errors, self._max_speeds)]
        self.biped.set_servos(rates, limits)

    def _simulate(self) -> Optional[np.ndarray]:
        """Run the physics substeps of one control step; the motors' impulses per substep when effort is measured."""
        impulses = None
        if self.config.measures_effort:
            impulses = np.empty((self._substeps, 6))
            for k in range(self._substeps):
                self._stepper.step(self._dt)
                impulses[k] = self.biped.motor_impulses()
        else:
            self._stepper.step(self._dt, self._substeps)
        self._steps += 1
        self._time = self._steps * self._control_dt
        self._swing_time += self._control_dt
        return impulses

    def _blew_up(self, state) -> bool:
        """Whether the physics blew up: a NaN, the pelvis faster than ``max_body_speed`` or a segment spinning."""
        c = self.config
        vx, vy = state.pelvis_velocity
        speed2 = vx ** 2 + vy ** 2 if state.finite else math.inf
        return speed2 > c.max_body_speed ** 2 or state.max_angular_speed > c.max_angular_speed

    def _push_gap(self) -> float:
        """Seconds to the next push (``push_interval_s``)."""
        low, high = self.config.push_interval_s
        return float(self.np_random.uniform(low, high))

    def _push(self) -> None:
        """Shove the whole body forwards or backwards (``push_mps``), and draw when the next push comes."""
        push = self.config.push_mps
        self.biped.push(float(self.np_random.uniform(-push, push)))
        self._next_push_s = self._time + self._push_gap()

    def _read_out(self, state) -> None:
        """Take ``state`` as the body's state: joint points, soles, contacts, time in the air."""
        self._state = state
        self._world_soles = self.biped.sole_heights(state)  # for info and the ZMP's ground line
        self._set_positions(state)
        self._read_contacts()
        self._airborne_s = 0.0 if self._contacts_down else self._airborne_s + self._control_dt

    def _episode_end(self) -> Tuple[bool, bool, bool, bool]:
        """(fell, flight, too slow, too fast), decided from the body's state; moves the minimum-speed line on."""
        c = self.config
        (hip_l, _, _), (hip_r, _, _) = self._points
        pelvis_height = 0.5 * (hip_l[1] + hip_r[1])
        fell = pelvis_height < c.fall_height or abs(math.degrees(self._state.pelvis_angle)) > c.fall_tilt_deg
        flight = c.flight_limit_s is not None and self._airborne_s >= c.flight_limit_s - 1e-9
        too_slow = False
        if c.min_speed_mps is not None:  # the line moves at min_speed_mps times the activity's speed emphasis
            emphasis = self._emphasis()
            speed_emphasis = emphasis.speed if emphasis is not None else 1.0
            self._required_m += self._line_speed() * speed_emphasis * self._control_dt
            too_slow = speed_emphasis > 0 and self.distance < self._required_m
        too_fast = False
        pace = self._max_speeds_of.get(self._activity)
        if pace is not None:  # the mean speed over the activity's last max_speed_window_s
            self._recent_m.append(self.distance)
            if len(self._recent_m) == self._recent_m.maxlen:
                too_fast = (self._recent_m[-1] - self._recent_m[0]) / c.max_speed_window_s > pace
        return bool(fell), bool(flight), bool(too_slow), bool(too_fast)

    def _line_speed(self) -> float:
        """Speed of the minimum-speed line now (m/s): min_speed_mps, rising to min_speed_final_mps if set."""
        c = self.config
        if c.min_speed_final_mps is None:
            return c.min_speed_mps
        ramp = min(max((self._time - c.min_speed_grace_s) / c.min_speed_ramp_s, 0.0), 1.0)
        return c.min_speed_mps + (c.min_speed_final_mps - c.min_speed_mps) * ramp

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human' to the env")
            return None
        if self.biped is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            from .render import BipedRenderer  # matplotlib is imported only when drawing

            self._renderer = BipedRenderer(human=self.render_mode == "human", fps=self.metadata["render_fps"])
        caption = f"t = {self._time:4.1f} s   distance = {self.distance:5.2f} m   moving leg: {LEGS[self._moving]}"
        if self._activity is not None:
            told = "" if self._label == self._activity else f" (told: {self._label})"
            caption = f"t = {self._time:4.1f} s   {self.distance:5.2f} m   activity: {self._activity}{told}"
        frame = self._renderer.draw(self.biped.pose(), self.course, terms=self._last_terms, caption=caption)
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- helpers -----------------------------------------------------------------------------

    @property
    def distance(self) -> float:
        """Pelvis x progress since reset (m)."""
        return 0.0 if self.biped is None else self._state.pelvis_position[0] - self._x0

    @property
    def time(self) -> float:
        """Simulated time since reset (s)."""
        return 0.0 if self.biped is None else self._time

    def joint_positions(self) -> np.ndarray:
        """Hip, knee and foot (ankle) (x, y) of the left and right leg in the reward frame, shape (2, 3, 2).

        x is the world x (m); y = 0 is the standing hip height, so a standing
        ankle is at ``exo2d.reward.GROUND_POS``. These are the points the reward uses.
        """
        if self.biped is None:
            raise RuntimeError("call reset() before joint_positions()")
        return np.array(self._points)

    @property
    def last_reward_terms(self) -> Dict[str, float]:
        """The reward terms of the last step (zeros after a reset)."""
        return dict(self._last_terms)

    @property
    def next_moving_leg(self) -> str:
        """The leg the next action drives ("left" or "right")."""
        return LEGS[self._moving]

    def _check_action(self, action: Any) -> List[float]:
        """The action as 6 (7 with ``clock_rate_action``) floats clipped to [-1, 1]; ValueError naming the problem if
        it is not that many finite numbers."""
        names = self._action_names
        n = len(names)
        if type(action) is np.ndarray and action.shape == (n,) and action.dtype.kind == "f":
            values = action.tolist()
            if math.isfinite(sum(values)):  # a finite sum has no NaN or inf in it
                return [-1.0 if v < -1.0 else 1.0 if v > 1.0 else v for v in values]
        if isinstance(action, np.ma.MaskedArray) and np.ma.is_masked(action):
            masked = [names[i] for i in np.flatnonzero(np.ma.getmaskarray(action)) if i < n]
            raise Exo2DError(f"action must be {n} numbers, got a masked array (masked: {', '.join(masked)})")
        try:
            raw = np.asarray(action)
        except (TypeError, ValueError) as exc:
            raise Exo2DError(f"action must be {n} numbers {list(names)}, got {action!r}") from exc
        if raw.dtype.kind not in "biuf":  # text, complex numbers, None or other objects
            raise Exo2DError(f"action must be {n} numbers {list(names)}, real ones; got {raw.dtype} values: "
                             f"{action!r}")
        a = raw.astype(np.float64)
        if a.shape != (n,):
            raise Exo2DError(f"action must have shape ({n},) for {list(names)}, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            bad = [f"{names[i]}={a[i]}" for i in np.flatnonzero(~np.isfinite(a))]
            raise Exo2DError(f"action must be finite, got {', '.join(bad)}")
        return np.clip(a, -1.0, 1.0).tolist()

    def _sole_heights(self) -> np.ndarray:
        """Height of each sole's lowest point above the ground under its ankle (m)."""
        return np.array([sole - self.course.height_at(leg[2][0])
                         for sole, leg in zip(self._world_soles, self._state.joints)])

    def _read_contacts(self) -> None:
        """Which feet touch the ground, and how fast they slip there."""
        self._contacts, self._slip = self.biped.foot_contacts()
        self._contacts_down = any(self._contacts)

    def _set_positions(self, state) -> None:
        """Store the joints and the two hip points of ``state`` in the reward frame (y = 0: standing hip height)."""
        joints = state.joints
        ground = self.course.height_at(0.5 * (joints[0][0][0] + joints[1][0][0]))  # under the hips' midpoint
        self._points, self._hip_points = self.biped.reward_frame(state, ground)

    def _phase(self, time: Optional[float] = None) -> float:
        """The gait clock at ``time`` (default: now), in strides: ``time * clock_hz``, less what it has waited."""
        return (self._time if time is None else time) * self.config.gait.clock_hz - self._clock_lag

    def _advance_clock(self, clock_action: float) -> None:
        """With the reference's ``clock_wait_mps`` set, the clock ran slower over the step just taken when the pelvis
        was slower than that: at the pelvis's share of it, and at least ``CLOCK_MIN_RATE``. With
        ``clock_rate_action``, it ran at the rate the action's seventh entry asked for, times the reference's
        ``cadence``."""
        c = self.config
        if clock_action:
            self._clock_lag -= c.clock_rate_action * clock_action * self._control_dt * c.gait.clock_hz
        cadence = self._reference.cadence
        if cadence != 1.0:  # the mode's cadence scales the rate the policy asked for; it blends in with its mode
            asked = 1.0 + c.clock_rate_action * clock_action
            slowing = self._blend_weight(self._time) * (1.0 - cadence) * asked
            self._clock_lag += slowing * self._control_dt * c.gait.clock_hz
        wait = self._reference.clock_wait_mps
        if wait > 0:
            rate = min(1.0, max(CLOCK_MIN_RATE, self._state.pelvis_velocity[0] / wait))
            slowing = self._blend_weight(self._time) * (1.0 - rate)  # the wait blends in with its mode
            self._clock_lag += slowing * self._control_dt * c.gait.clock_hz

    def _update_moving_leg(self) -> None:
        """Decide, at this step boundary, which leg the next action drives."""
        c = self.config
        stance = 1 - self._moving
        if c.switch_rule == "step":
            switch = True
        elif c.switch_rule == "timer":
            switch = self._swing_time >= c.switch_period_s - 1e-9
        elif c.switch_rule == "clock":
            switch = swing_leg(self._phase(), c.gait.stance_fraction) != self._moving
        else:
            p = self._points
            landed = (
                self._swing_time >= c.min_swing_s - 1e-9
                and self._contacts[self._moving] > 0
                and p[self._moving][2][0] > p[stance][2][0] + c.touchdown_ahead_m
            )
            switch = landed or self._swing_time >= c.max_swing_s - 1e-9
        if switch:
            if c.alternate_legs:
                new_stance = self._moving
                angles = self._state.joint_angles[3 * new_stance: 3 * new_stance + 3]
                self.biped.release(stance)
                self.biped.hold(new_stance, angles, self._stance_stiffness, self._stance_damping)
            self._moving = stance
            self._swing_time = 0.0

    def _observation(self) -> np.ndarray:
        c = self.config
        st = self._state
        (hip_l, knee_l, foot_l), (hip_r, knee_r, foot_r) = self._points
        pelvis_x = st.pelvis_position[0]
        pelvis_height = 0.5 * (hip_l[1] + hip_r[1])
        values = [hip_l[0] - pelvis_x, hip_l[1] - pelvis_height, knee_l[0] - pelvis_x, knee_l[1] - pelvis_height,
                  foot_l[0] - pelvis_x, foot_l[1] - pelvis_height, hip_r[0] - pelvis_x, hip_r[1] - pelvis_height,
                  knee_r[0] - pelvis_x, knee_r[1] - pelvis_height, foot_r[0] - pelvis_x, foot_r[1] - pelvis_height,
                  pelvis_height, st.pelvis_angle, *st.pelvis_velocity, st.pelvis_angular_velocity]
        values += st.joint_angles
        values += st.joint_velocities
        values += self._contacts
        if c.alternate_legs:
            values += (1.0, 0.0) if self._moving == 0 else (0.0, 1.0)
        else:
            values += (1.0, 1.0)
        values.append(max(0.0, 1.0 - self._steps / self._max_steps))
        phase = self._phase()
        if c.gait.enabled:
            angle = 2 * math.pi * phase
            values += (math.sin(angle), math.cos(angle))
        if c.activity.one_hot:
            values += [1.0 if name == self._label else 0.0 for name in ACTIVITIES]
        if c.terrain_scan_m:
            under = self.course.height_at(pelvis_x)
            values += [self.course.height_at(pelvis_x + d) - under for d in c.terrain_scan_m]
        if c.memory_steps:
            values += self._remember([values[i] for i in self._memory_index])
        self._mirrored = c.mirror_phase and phase % 1.0 >= 0.5
        if self._mirrored:  # left and right swapped; the clock half a stride on (sin and cos negated)
            values = [values[i] for i in self._mirror_order]
            for i in self._mirror_negated:
                values[i] = -values[i]
        obs = np.array(values, dtype=np.float32)
        np.maximum(obs, self._obs_low, out=obs)  # clip to the bounds (np.clip is slower on small arrays)
        return np.minimum(obs, self._obs_high, out=obs)

    def _remember(self, now: List[float]) -> List[float]:
        """The remembered readings of ``memory_steps`` steps ago, for this step's readings ``now`` (which the memory
        then keeps). Just after a reset the body has no past: every reading is the one at reset."""
        if self._memory is None:
            depth = max(self.config.memory_steps)
            self._memory = collections.deque([now] * depth, maxlen=depth)
        past = [value for k in self.config.memory_steps for value in self._memory[k - 1]]
        self._memory.appendleft(now)
        return past

    def _zero_terms(self) -> Dict[str, float]:
        """The reward's terms at 0, named by ``_get_rew`` itself (evaluated on the state at reset and discarded)."""
        measures = self._measures
        if self.config.measures_effort:  # the HAR paper's terms need the step's measures: none taken yet
            self._measures = self._measure(self._state, 0.0)
        names = self._get_rew(0, self._points[0][0][0])
        self._measures = measures
        return dict.fromkeys(names, 0.0)

    def _joint_work(self, impulses: np.ndarray, start_velocities: np.ndarray) -> float:
        """Actuator work over the step (J): sum over substeps and joints of |impulse * joint speed|.

        The impulses are read after every substep; the joint speeds in between
        are interpolated linearly from the step's start to its end (reading them
        every substep would double the cost of a step).
        """
        n = len(impulses)
        fraction = (np.arange(1, n + 1) / n)[:, None]
        start = np.asarray(start_velocities)
        speeds = start + fraction * (np.asarray(self._state.joint_velocities) - start)
        return float(np.abs(impulses * speeds).sum())

    def _measure(self, previous, work: float) -> Dict[str, float]:
        """Joint work, the metabolic proxy, the ZMP and its stability margin over the step just taken."""
        c = self.config
        dt = self._control_dt
        b = self.biped
        now = self._state.bodies
        accelerations = (now[:, 3:5] - previous.bodies[:, 3:5]) / dt
        angular_accelerations = (now[:, 5] - previous.bodies[:, 5]) / dt
        down = [leg for leg in range(2) if self._contacts[leg] > 0]
        if c.har_reward.ground_support:  # only where there is ground under a sole
            ends = b.sole_ends(self._state)
            base = support_base([grounded_span(tuple(ends[leg, 0]), tuple(ends[leg, 1]), self.course.height_at)
                                 for leg in down])
        else:
            spans = b.sole_spans(self._state)
            base = support_base([tuple(spans[leg]) for leg in down])
        soles = self._world_soles
        ground_y = min(soles[leg] for leg in down) if down else min(soles)
        zmp = zero_moment_point(b.centres_of_mass(self._state), accelerations, b.masses, b.moments,
                                angular_accelerations, ground_y)
        return {
            "joint_work_j": work,
            "metabolic_w_per_kg": metabolic_proxy(work, c.body.total_mass, dt),
            "zmp_x": zmp,
            "support_base": base,
            "stability_cm": stability_margin_cm(zmp, base, c.har_reward.stability_clip_cm),
            "v_forward_mps": float(now[0, 0] - previous.bodies[0, 0]) / dt,
        }

    def set_activity_schedule(self, schedule: Optional[Callable[[float], Tuple[str, str]]]) -> None:
        """Let ``schedule(time)`` give, after every step, the true activity and the label the policy is told.

        This is how a HAR loop drives the env (``exo2d.har_loop.HARInTheLoop``):
        the activity and label are set before the step's observation is made, so
        the observation ``step`` returns already shows the label. ``None``: the
        env's own activities again (fixed, or a random one every ``period_s``).
        """
        if schedule is not None and not self.config.activity.enabled:
            raise Exo2DError("set_activity_schedule() needs an env made with activity=ActivityConfig(activity=...)")
        self._activity_schedule = schedule

    def _next_activity(self) -> None:
        """The activity and label for the next step: the schedule's, or with "random" activities a new draw when due."""
        if self._activity_schedule is not None:
            activity, label = (activity_of_label(name) for name in self._activity_schedule(self._time))
            if activity != self._activity:
                self.set_activity(activity, label=label)
            elif label != self._label:
                self.set_label(label)
        else:
            if self._pending_label is not None and self._time >= self._pending_label[0] - 1e-9:
                self.set_label(self._pending_label[1])
            if self._time >= self._next_activity_s - 1e-9:
                self._draw_next_activity()

    def _draw_next_activity(self) -> None:
        """With "random" activities: draw the next one (a different one when there is a choice)."""
        a = self.config.activity
        others = [name for name in a.choices if name != self._activity] or list(a.choices)
        new = others[int(self.np_random.integers(len(others)))]
        low, high = a.change_label_delay_s
        if high > 0:  # the ground changes now, the label when a streamed HAR label would say it
            self.set_activity(new, label=self._label)
            self.tell_label_at(self._time + float(self.np_random.uniform(low, high)), new)
        else:
            self.set_activity(new)
        self._next_activity_s = self._next_activity_s + a.period_s if a.period_s > 0 else math.inf

    def set_activity(self, activity: str, label: Optional[str] = None) -> None:
        """Change the activity now: the ground ahead, the reward emphasis, and what the policy is told.

        ``activity`` is the true activity: it lays its terrain from
        ``activity.terrain_lead_m`` ahead of the front ankle (level ground from
        ``activity.level_lead_m``, 0: the landing begins under the front foot) and sets the reward
        emphasis. ``label`` is the activity the observation's one-hot shows (a
        HAR prediction); by default the true one. Both accept HAR labels
        ("walking", "sitting_down", ...) as well as env activities.
        """
        if self.biped is None:
            raise RuntimeError("call reset() before set_activity()")
        if not self.config.activity.enabled:
            raise Exo2DError("set_activity() needs an env made with activity=ActivityConfig(activity=...)")
        activity = activity_of_label(activity)
        kind = TERRAIN_OF[activity]
        if kind != self.course.kind:
            a = self.config.activity
            front = max(leg[2][0] for leg in self._state.joints) + (a.level_lead_m if kind == "flat" else
                                                                     a.terrain_lead_m)
            self.course.switch(kind, max(front, self.course.sections[-1].x0 + 1e-3))
        if activity != self._activity:
            self._recent_m.clear()  # a pace (max_speed_mps) is kept from the activity's start
        self._activity = activity
        self.set_label(label if label is not None else activity)

    def set_label(self, label: str) -> None:
        """Set the activity the observation's one-hot shows (a HAR prediction), leaving the true one."""
        if not self.config.activity.enabled:
            raise Exo2DError("set_label() needs an env made with activity=ActivityConfig(activity=...)")
        self._label = activity_of_label(label)
        self._pending_label = None  # told now: a label still to come is overtaken
        self._select_reference()
        self._hold_ankle_stops()
        if self.biped is not None and self.config.activity.one_hot:
            self._last_obs = self._observation()

    def tell_label_at(self, time_s: float, label: str) -> None:
        """Tell ``label`` from episode time ``time_s`` on, as a HAR label that arrives late does: the first step
        ending at or after it shows it. A label set before then (``set_label``, ``set_activity``) overtakes it."""
        if not self.config.activity.enabled:
            raise Exo2DError("tell_label_at() needs an env made with activity=ActivityConfig(activity=...)")
        self._pending_label = (float(time_s), activity_of_label(label))

    def observation(self) -> np.ndarray:
        """The latest observation; after ``set_label`` or ``set_activity`` it already shows the new label."""
        if self.biped is None:
            raise RuntimeError("call reset() before observation()")
        return self._last_obs.copy()

    @property
    def activity(self) -> Optional[str]:
        """The true activity now (None without activities)."""
        return self._activity

    @property
    def label(self) -> Optional[str]:
        """The activity the policy is told now (the HAR label; None without activities)."""
        return self._label

    def keep_info(self, keys: Optional[Sequence[str]]) -> None:
        """From now on ``step``'s info holds only ``keys`` (some of ``LEAN_INFO``); None: the whole info again.

        Training reads two keys (``exo2d.train.TRAINING_INFO``); building the
        whole info (contacts, joint angles, ankles, sole heights, reward terms)
        costs about a tenth of a step.
        """
        if isinstance(keys, str):
            raise Exo2DError(f"keep_info takes a list of info keys, got the string {keys!r}")
        if keys is not None:
            unknown = [key for key in keys if key not in LEAN_INFO]
            if unknown:
                raise Exo2DError(f"keep_info: {unknown[0]!r} is not one of the info keys it can keep "
                                 f"({', '.join(LEAN_INFO)})")
            keys = tuple(keys)
        self._info_keys = keys

    def _info(self, moving: int, fell: bool, blowup: bool, flight: Optional[bool] = None,
              too_slow: Optional[bool] = None, too_fast: Optional[bool] = None) -> Dict[str, Any]:
        """The step's info; ``flight``, ``too_slow`` and ``too_fast`` are left out where None (a physics blow-up)."""
        if self._info_keys is not None:
            lean = {"distance": self.distance, "fell": fell, "physics_blowup": blowup, "time": self._time,
                    "flight": flight, "too_slow": too_slow, "too_fast": too_fast}
            return {key: lean[key] for key in self._info_keys if lean[key] is not None}
        info: Dict[str, Any] = dict(self._measures)
        if self._activity is not None:
            info.update(activity=self._activity, activity_label=self._label)
        info.update({
            "reward_terms": dict(self._last_terms),
            "moving_leg": LEGS[moving],
            "next_moving_leg": LEGS[self._moving],
            "distance": self.distance,
            "fell": fell,
            "physics_blowup": blowup,
            "time": self._time,
            **self._feet_info(),
        })
        if flight is not None:
            info.update(flight=flight, too_slow=too_slow, too_fast=too_fast)
        return info

    def _feet_info(self) -> Dict[str, np.ndarray]:
        """The legs' part of ``info``: contacts, slip speeds, ankle positions, sole heights, left then right; joint
        angles in the action's order."""
        return {
            "joint_angles": np.array(self._state.joint_angles),
            "foot_contacts": np.array(self._contacts),
            "foot_slip_speed": np.array(self._slip),
            "ankles": np.array([leg[2] for leg in self._state.joints]),
            "sole_heights": self._sole_heights(),
        }


__all__ = ["Exo2DEnv", "EnvConfig", "LEAN_INFO", "SWITCH_RULES", "TERM_NAMES", "JOINTS", "observation_names",
           "observation_table"]
