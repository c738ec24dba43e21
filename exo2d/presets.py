"""Training presets as data (like RL Zoo's hyperparameter files): the env, PPO's settings, the budget.

Each preset lists every way its env departs from the case report's, with the
reason. ``case-report`` departs in nothing.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Annotated, Any, Dict, Optional, Sequence, Tuple

from .activity import ActivityConfig, Emphasis
from .body import BodyConfig
from .checks import Count, Finite, NonNegative, Number, Numbers, Positive, Switch, validate
from .env import EnvConfig
from .errors import Exo2DError
from .har_reward import HARRewardConfig
from .reward import RewardConfig
from .shaping import GaitConfig
from .terrain import Terrain


@dataclass(frozen=True)
class PPOConfig:
    """Stable-Baselines3 PPO settings (one line each, CleanRL style)."""

    gamma: Annotated[float, Number(gt=0, le=1)] = 1.0
    """Discount factor: 1, the case report's (the agent optimises the total reward)."""
    gae_lambda: Annotated[float, Number(ge=0, le=1)] = 0.95
    """GAE's bias-variance trade-off."""
    learning_rate: Positive = 3e-4
    """Adam step size."""
    n_envs: Count = 8
    """Envs stepped together: batching makes each policy forward cheaper per step."""
    n_steps: Count = 512
    """Steps per env per rollout (rollout = n_envs * n_steps)."""
    batch_size: Count = 1024
    """Minibatch size of the update."""
    n_epochs: Count = 5
    """Passes over each rollout."""
    clip_range: Positive = 0.2
    """PPO's policy ratio clip."""
    ent_coef: NonNegative = 0.0
    """Entropy bonus."""
    max_grad_norm: Positive = 0.5
    """Gradient clipping."""
    net_arch: Annotated[Tuple[int, ...], Numbers(each=Number(whole=True, ge=1))] = (64, 64)
    """Hidden layers of the policy and the value network (the HAR paper: 2 x 64)."""
    log_std_init: Finite = 0.0
    """Initial log standard deviation of the Gaussian policy."""
    warm_start_std: NonNegative = 0.0
    """With a warm start (``--init-from``), every action's exploration std set to this; 0 keeps the source's."""
    critic_warmup_steps: Annotated[int, Number(whole=True, ge=0)] = 0
    """With a warm start: for this many env steps only the value network learns, the policy and its noise held
    (a distilled student's critic never learnt its returns); 0: both learn from the first update."""
    hold_obs_statistics: Switch = False
    """With a warm start: keep the source's observation statistics instead of updating them (updated on new
    ground, they change what the warm-started policy does before PPO has moved it)."""
    normalize_reward: Switch = True
    """VecNormalize the reward (without it nothing survived with gamma = 1)."""
    subprocess: Switch = False
    """Step each env in its own process (SubprocVecEnv): pays only with more cores than 2."""

    def __post_init__(self) -> None:
        validate(self, says={f.name: f.name for f in dataclasses.fields(self)})
        if self.batch_size > self.n_envs * self.n_steps:
            raise Exo2DError(f"batch_size ({self.batch_size}) must not exceed n_envs * n_steps "
                             f"({self.n_envs * self.n_steps})")


@dataclass(frozen=True)
class Change:
    """One departure from the case report's setting."""

    what: str
    """What is changed."""
    why: str
    """Why, and what happens without it."""


@dataclass(frozen=True)
class GaitSchedule:
    """A curriculum of the reference gait: some of its fields move, linearly in steps, to ``target``.

    Before ``start_steps`` the reference is the preset's, from ``end_steps`` on
    it is the preset's with ``target``'s values. A run saves the reference it
    ended with, so a shorter run is evaluated with the reference it learned.
    """

    start_steps: Annotated[int, Number(whole=True, ge=0)]
    """Env steps (all envs together) at which the reference starts to move."""
    end_steps: Annotated[int, Number(whole=True, ge=0)]
    """Env steps at which it reaches ``target``."""
    target: Tuple[Tuple[str, float], ...]
    """(GaitConfig field, final value) pairs; the other fields stay."""

    def __post_init__(self) -> None:
        validate(self)
        if self.end_steps <= self.start_steps:
            raise Exo2DError(f"GaitSchedule.end_steps ({self.end_steps}) must be after "
                             f"start_steps ({self.start_steps})")
        gait_fields = {f.name for f in dataclasses.fields(GaitConfig)} - {"clock_hz"}
        for name, value in self.target:
            if name not in gait_fields:
                raise Exo2DError(f"GaitSchedule.target: {name!r} is not a GaitConfig field it can move "
                                 f"(one of {', '.join(sorted(gait_fields))})")

    def gait_at(self, start: GaitConfig, steps: int) -> GaitConfig:
        """The reference after ``steps`` env steps, from the preset's ``start``."""
        blend = min(max((steps - self.start_steps) / (self.end_steps - self.start_steps), 0.0), 1.0)
        return dataclasses.replace(start, **{name: getattr(start, name) + blend * (value - getattr(start, name))
                                            for name, value in self.target})


@dataclass(frozen=True)
class Preset:
    """A named training setup."""

    name: str
    description: str
    env: Dict[str, Any] = field(default_factory=dict)
    """``EnvConfig`` overrides; ``reward`` and ``body`` may be dicts of their config's fields."""
    ppo: PPOConfig = field(default_factory=PPOConfig)
    total_timesteps: int = 200_000
    """Default training budget (env steps, all envs together)."""
    checkpoints: int = 5
    """Checkpoints (each with a GIF) over the budget."""
    walking_distance_m: float = 10.0
    """Distance in one evaluation episode that counts as walking (benchmarks/learning.py)."""
    changes: Tuple[Change, ...] = ()
    """Every way ``env`` departs from the case report, with its reason."""
    init_from: Optional[str] = None
    """Start from this trained policy's weights (a bundled name or a training folder) instead of random ones."""
    gait_schedule: Optional[GaitSchedule] = None
    """A curriculum of the reference gait during training; None: the reference stays the env's."""

    def env_config(self, **overrides: Any) -> EnvConfig:
        """The ``EnvConfig`` this preset's training starts with (with ``overrides`` on top)."""
        return env_config_from_dict({**self.env, **overrides})

    def final_env_config(self, steps: Optional[int] = None) -> EnvConfig:
        """The ``EnvConfig`` a training of ``steps`` (default: the budget) ends with: its reference gait moved."""
        config = self.env_config()
        if self.gait_schedule is None:
            return config
        steps = self.total_timesteps if steps is None else steps
        return dataclasses.replace(config, gait=self.gait_schedule.gait_at(config.gait, steps))


def env_config_from_dict(values: Dict[str, Any]) -> EnvConfig:
    """An ``EnvConfig`` from plain values (as saved in JSON): nested dicts become their configs."""
    values = dict(values)
    for name, kind in NESTED_CONFIGS.items():
        if isinstance(values.get(name), dict):
            sub = {k: tuple(v) if isinstance(v, list) else v for k, v in values[name].items()}
            if name == "activity" and "emphasis" in sub:
                sub["emphasis"] = tuple((activity, e if isinstance(e, Emphasis) else Emphasis(**e))
                                        for activity, e in sub["emphasis"])
            values[name] = kind(**sub)
    for name, value in list(values.items()):
        if isinstance(value, list):
            values[name] = tuple(value)
    known = {f.name for f in dataclasses.fields(EnvConfig)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise Exo2DError(f"unknown env option(s) {', '.join(unknown)}")
    return EnvConfig(**values)


NESTED_CONFIGS = {"body": BodyConfig, "reward": RewardConfig, "terrain": Terrain, "gait": GaitConfig,
                  "activity": ActivityConfig, "har_reward": HARRewardConfig}
"""The ``EnvConfig`` fields that are configs of their own, settable field by field (``reward.c_forward``)."""


def parse_setting(text: str) -> Tuple[str, Any]:
    """``"reward.c_forward=20"`` as ``("reward.c_forward", 20)``: the value read as JSON (numbers, true, null,
    [lists]), or Python's True / False / None, else kept as text."""
    import json

    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not key:
        raise Exo2DError(f"a setting is FIELD=VALUE (e.g. reward.c_forward=20), got {text!r}")
    python = {"True": True, "False": False, "None": None}
    if raw in python:
        return key, python[raw]
    try:
        return key, json.loads(raw)
    except ValueError:
        return key, raw


def with_settings(preset: Preset, settings: Sequence[str]) -> Preset:
    """``preset`` with env fields set (``["reward.c_forward=20", "min_speed_mps=null"]``), each recorded as a Change.

    A field that does not exist, or a value it does not accept, is refused by name before any work.
    """
    env = dict(preset.env)
    changes = list(preset.changes)
    top = {f.name for f in dataclasses.fields(EnvConfig)}
    for text in settings:
        key, value = parse_setting(text)
        name, _, sub = key.partition(".")
        if name not in top:
            raise Exo2DError(f"--set {key}: EnvConfig has no field {name!r} (fields: {', '.join(sorted(top))})")
        if sub:
            kind = NESTED_CONFIGS.get(name)
            if kind is None:
                raise Exo2DError(f"--set {key}: EnvConfig.{name} has no fields of its own")
            fields = {f.name for f in dataclasses.fields(kind)}
            if sub not in fields:
                raise Exo2DError(f"--set {key}: {kind.__name__} has no field {sub!r} (fields: "
                                 f"{', '.join(sorted(fields))})")
            current = env.get(name, {})
            current = dataclasses.asdict(current) if dataclasses.is_dataclass(current) else dict(current)
            env[name] = {**current, sub: value}
        else:
            env[name] = value
        changes.append(Change(f"{key} = {value!r}", "set for this run (--set)"))
    changed = dataclasses.replace(preset, env=env, changes=tuple(changes))
    changed.env_config()  # every value checked now, by name, not when the envs are made
    return changed


def with_ppo_settings(preset: Preset, settings: Sequence[str]) -> Preset:
    """``preset`` with PPO settings changed (``["gamma=0.99", "learning_rate=1e-4"]``), each recorded as a Change.

    A field ``PPOConfig`` does not have, or a value it does not accept, is refused by name before any work.
    """
    known = {f.name for f in dataclasses.fields(PPOConfig)}
    values, changes = {}, list(preset.changes)
    for text in settings:
        key, value = parse_setting(text)
        if key not in known:
            raise Exo2DError(f"--ppo {key}: PPOConfig has no field {key!r} (fields: {', '.join(sorted(known))})")
        values[key] = tuple(value) if isinstance(value, list) else value  # net_arch=[128,128]
        changes.append(Change(f"ppo.{key} = {value!r}", "set for this run (--ppo)"))
    return dataclasses.replace(preset, ppo=dataclasses.replace(preset.ppo, **values), changes=tuple(changes))


def env_config_to_dict(config: EnvConfig) -> Dict[str, Any]:
    """Plain values of an ``EnvConfig`` (JSON-ready)."""
    return dataclasses.asdict(config)


CASE_REPORT = Preset(
    name="case-report",
    description="The case report exactly: its reward, legs alternating every step, gamma = 1.",
    env={},
    ppo=PPOConfig(),
    total_timesteps=200_000,
    changes=(),
)

WALK_CHANGES: Tuple[Change, ...] = (
    Change("R_forward pays C_fwd = 8 per m/s of hip speed, and backward motion costs",
           "the paper's 20 per metre per step is 0.33 a step at 0.5 m/s against 6.5 for standing, and moving "
           "backwards is free: the case-report policy balances and drifts backwards (-2.1 m in 20 s). With the "
           "0.5 m/s line below, the paper's term walks at the line's pace: 3 seeds of walk with it made 10.9, 9.9 "
           "and 10.0 m in 20 s (with this term: 10.5, 10.9 and 11.7 m)"),
    Change("the episode ends when the pelvis falls behind a line moving at 0.5 m/s (from t = 2 s)",
           "with gamma = 1, 600 steps of posture terms (about 6.5 each) make standing the safe optimum: every "
           "variant without this line stood, shuffled or froze in a split (0.8-3.9 m in 20 s, walk without it "
           "included)"),
    Change("actions are offsets (within 0.25 rad) from a reference walking pose that moves with a 0.9 Hz gait "
           "clock, tracked by position-controlled actuators; the clock is in the observation",
           "with torque actions the same constraints gave 3.7 m with every episode ended early; with free "
           "joint-angle targets, a lopsided lunge (one leg stepping, the other dragged); offsets of 0.5 rad "
           "let a foot drag (slip 18-20 cm a step); 0.15 rad had walked 1 m when stopped at 365k steps"),
    Change("all six joints are actuated and the moving leg follows the gait clock",
           "the reference moves the stance leg too (the stance hip carries the trunk over the foot), which spring-held "
           "stance joints cannot do: with the stance leg on springs, walk fell in every evaluation episode"),
    Change("the case report's terms are evaluated on the stance leg, and its -10 'foot ahead of knee' is 0",
           "on the swing leg, R_foot and R_knee pay for keeping the swing foot low, and the -10 fires in every "
           "normal swing and heel strike, where the knee extends before the foot lands. Measured: faster learning "
           "(4.3 m at 200k steps against 1.3 m with the -10); at 600k steps, 3 seeds scored on the moving leg with "
           "the -10 walked as far (10.7-12.7 m) with as little slip, but lifted the swing foot less (6.7-7.5 cm "
           "against 9.2-14.7)"),
    Change("both hip joints sit on one axis at the pelvis centre (BodyConfig.hips_on_one_axis); R_inclination's two "
           "hip points are markers 0.2 m apart on the pelvis, so the reward is the same function of the pelvis tilt",
           "with the hip joints 0.2 m apart, right ahead, the body is not mirror-symmetric and every walk and quick "
           "policy limped, on every seed: a step-to gait (the right foot landing 0.77 m ahead of the left, the left "
           "brought up only to 0.2 m behind the right: a step-length symmetry index of 200 %) at the 0.5 m/s line's "
           "pace, stopping every stride. With the hips apart and mirroring, still a step-to limp (seed 0: 200 %, "
           "0.62 m/s)"),
    Change("phase-based mirroring (mirror_phase): in the second half of each stride the policy sees the mirrored "
           "observation and its action's halves are swapped, so both legs get the same controller (Abdolhosseini "
           "et al. 2019)",
           "with the hips on one axis but no mirroring, seed 0 walked step-through at 1.24 m/s but with uneven step "
           "times (0.60 s against 0.51 s: a symmetry index of 18 %, the target is 10 %), seed 1 with uneven step "
           "lengths (0.72 m against 0.62 m: 15 %); with it, every seed of walk and quick stays within 5.2 %"),
    Change("a planted foot's slip speed at its contact points is penalised (R_slip, 20 per m/s)",
           "without it the walker skates, sliding its push-off toe along the ground (0.9 steps/s, 27 cm of slip "
           "a step); at 10 per m/s seed 1 still slid 12 cm a step, at 20 the slip is 2-5 cm"),
    Change("the reference swing bends the knee earlier, and a slipping foot costs more, as training goes on (a "
           "curriculum, GaitSchedule): from 200k to 400k steps the knee's peak moves from 35 % to 28 % of the swing, "
           "its bend widens from 0.090 to 0.105 of a stride, and R_slip's weight rises from 20 to 50 per m/s",
           "the reference's swing foot is 8 cm into the ground at toe-off, and a policy that keeps it drags the foot "
           "forward as it lifts off (12-15 cm of slip a step on 4 of 6 benchmark seeds). The earlier knee from the "
           "start fixed the slip on 2 tuning seeds but 0 of 6 benchmark seeds learned to walk; moved in after the walk "
           "is learned, 3 of 6 seeds met every target (slip 2.4-9.7 cm a step, a mean of 5.9). A slip weight of 40 "
           "from the start stopped 2 of 2 seeds learning at all; raised with the knee, the slip is 1.8-3.7 cm a step "
           "on every benchmark seed and 6 of 6 seeds meet every gait target"),
    Change("the reference swing dorsiflexes the ankle 12 degrees (GaitConfig.swing_ankle_deg), lifting the toes "
           "through mid-swing as the ankle does in normal walking after push-off",
           "without it (the learning benchmark, seeds 0-2 of walk and quick) a first 10 m walk came at 250k-480k "
           "steps and walk seed 1 walked at 0.82 m/s; with it at 180k-250k steps, every seed at 1.09-1.29 m/s. "
           "The slip at lift-off stays (12-15 cm a step on three of the six)"),
)

WALK_ENV: Dict[str, Any] = {
    "reward": {"c_forward": 8.0, "forward_signed": True, "forward_per_second": True,
               "foot_ahead_of_knee_penalty": 0.0},
    "reward_leg": "stance",
    "min_speed_mps": 0.5,
    "action_mode": "residual",
    "residual_range_rad": 0.25,
    "alternate_legs": False,
    "switch_rule": "clock",
    "gait": {"clock_hz": 0.9, "slip_weight": 20.0, "swing_ankle_deg": 12.0},
    "body": {"hips_on_one_axis": True},
    "mirror_phase": True,
}

WALK_GAIT_SCHEDULE = GaitSchedule(start_steps=200_000, end_steps=400_000,
                                  target=(("swing_knee_peak", 0.28), ("swing_knee_width", 0.105),
                                          ("slip_weight", 50.0)))
"""The walk's reference curriculum: once the walk is learned, the swing knee bends earlier and slip costs more."""

WALK = Preset(
    name="walk",
    description="The case report's setting with the changes PPO needed to learn to walk on a laptop CPU.",
    env=WALK_ENV,
    ppo=PPOConfig(),
    total_timesteps=600_000,
    checkpoints=6,
    changes=WALK_CHANGES,
    gait_schedule=WALK_GAIT_SCHEDULE,
)

QUICK = dataclasses.replace(
    WALK,
    name="quick",
    description="walk, sized for a lesson on a laptop: the same training stopped at 480k steps (walk: 600k), four "
                "fifths of its time. At 480k every seed of walk's learning benchmark already met every gait target "
                "(the training reference). Until this release quick was 500k steps of 32 envs of 128 steps: it met "
                "every target on 1 of 3 seeds and was no faster.",
    total_timesteps=480_000,
    checkpoints=4,
)

HAR_WALK_CHANGES: Tuple[Change, ...] = WALK_CHANGES + (
    Change("each episode walks on a random sequence of terrains (flat, stairs up, stairs down, a 5 degree slope), "
           "a new one every 6 s, and the activity is in the observation as a one-hot",
           "the HAR paper passes the HAR labels as additional input to the RL state space (2.2) and tests "
           "stairs and slopes (3.2); a policy trained on flat ground falls on the first 5 cm stair"),
    Change("the HAR paper's eq. (10) is added to the reward (w = 1.0, 0.5, 0.8; the ZMP margin clipped at 3 cm), "
           "its speed and stability terms, R_forward and the 0.5 m/s line scaled by the activity's emphasis "
           "(walk: speed 1, stability 0.5; stairs: speed 0.6, stability 1)",
           "the paper adjusts the reward by the detected activity: stability for stairs, speed for walking. With "
           "stability 2 on stairs and the margin clipped at 5 cm (+8 a step in double support), a first run "
           "learned to rock with one foot on the first stair until the speed line ended the episode; with these "
           "values the policies still stop at the first stair up, so that term is not the only reason"),
    Change("each episode's stairs are between 1 and 5 cm high (uniform; evaluation uses 5 cm)",
           "with 5 cm stairs from the start, after 550k steps both policies stopped at the first stair up and fell "
           "on the first one down, though they managed 2 cm stairs; with the curriculum they walk down (10-30 % "
           "falls in exo2d compare) but still stop at the first stair up"),
    Change("training starts from the bundled walk policy (fine-tuning; the one-hot's weights start at zero)",
           "from random weights, a first har-walk run still fell in 92 % of its episodes after 300k steps "
           "(mean episode 1.2 s; the label-free run: 20 %, 4.4 s)"),
)

HAR_WALK = Preset(
    name="har-walk",
    description="walk on stairs, slopes and flat ground, told the activity (the HAR label) in the observation.",
    env={**WALK_ENV, "gait": {**WALK_ENV["gait"], **dict(WALK_GAIT_SCHEDULE.target)},  # the walk's final reference
         "activity": {"activity": "random", "in_observation": True}, "reward_model": "both",
         "terrain": {"step_rise_range_m": (0.01, 0.05)}},
    ppo=PPOConfig(),
    total_timesteps=1_200_000,
    checkpoints=6,
    changes=HAR_WALK_CHANGES,
    init_from="walk",
)

TERRAINS = dataclasses.replace(
    HAR_WALK,
    name="terrains",
    description="har-walk without the activity in the observation: the label-free policy of the HAR comparison.",
    env={**HAR_WALK.env, "activity": {"activity": "random", "in_observation": False}},
    changes=HAR_WALK_CHANGES[:len(WALK_CHANGES)] + (
        Change("the same terrains and reward as har-walk, but the activity is not in the observation",
               "the 'RL without HAR' controller of the HAR paper's Table 4"),
    ) + HAR_WALK_CHANGES[len(WALK_CHANGES) + 1:],
)

PRESETS: Dict[str, Preset] = {p.name: p for p in (CASE_REPORT, WALK, QUICK, HAR_WALK, TERRAINS)}
"""Every preset by name."""


def get_preset(name: str) -> Preset:
    """The preset called ``name``."""
    try:
        return PRESETS[name]
    except KeyError:
        raise Exo2DError(f"unknown preset {name!r}: expected one of {', '.join(PRESETS)}") from None
