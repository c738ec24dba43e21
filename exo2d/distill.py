"""Distillation: one policy, told the activity label (or not), from an expert policy per activity.

A policy trained on one terrain forgets the others (the training reference: a
stairs-up specialist falls on flat ground within 3 s), and PPO on the whole mix
at once did not learn the stairs. So each activity gets its own expert, trained
where it is good, and one student network is fitted to them all (policy
distillation, Rusu et al. 2016) with DAgger (Ross, Gordon, Bagnell 2011):

1. the student starts as one trained policy (``start_from``: its weights and its
   observation statistics);
2. each iteration collects ``steps_per_iteration`` env steps in the student's env
   (every activity of ``env_config``), the first iteration acting with the
   experts, every later one with the student, so the student also learns what to
   do in the states its own mistakes lead to;
3. every observation is labelled with the mean action of the expert of the
   activity label the env shows at that step;
4. the student's mean action is fitted to all the data so far (mean squared error).

An expert's actions mean the same in the student's env only if the body, the
controller and the reference gait of its label are the same there: ``distill``
refuses an expert that differs, naming the setting.

The same experts teach an ``rl`` student, one not told the label
(``DistillConfig(told=False)``, ``blind_student_env``): its observation has no
activity one-hot and its reference gait no mode, so nothing tells it the
terrain but its own body. The experts still act by the env's label; each
expert's action is turned into the one that asks the joints for the same
targets from the gait without a mode (``Exo2DEnv.mode_offset``), within the
student's ``blind_residual_range_rad``. The table of ``exo2d compare`` then
shows what the label buys with everything else the same. The output is a training
folder like ``exo2d train``'s (``policy.zip``, ``normalize.json``,
``preset.json``), which ``exo2d evaluate``, ``compare``, ``render`` and
``train --init-from`` read. Ctrl-C or SIGTERM stops after the current step and
writes the student as its last fit left it; ``start_from`` the written folder
goes on from there (the collected data is not kept).
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import shutil
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import interrupt
from .activity import ACTIVITIES
from .checks import Count, Number, Positive, Switch, validate
from .errors import Exo2DError
from .outputs import check_folder, write_atomically, write_text

CONTROL_FIELDS = ("body", "control_hz", "physics_hz", "action_mode", "servo_gain", "residual_range_rad",
                  "servo_feedforward", "alternate_legs", "switch_rule", "switch_period_s", "min_swing_s",
                  "max_swing_s", "touchdown_ahead_m", "first_moving_leg", "stance_stiffness", "stance_damping",
                  "stance_actuated", "mirror_phase", "clock_rate_action", "gait")
"""The ``EnvConfig`` fields that decide what an action does: an expert must have the student env's (its gait but
for the reward weights, ``shaping.GAIT_REWARD_FIELDS``)."""


@dataclass(frozen=True)
class DistillConfig:
    """How the student is fitted."""

    iterations: Count = 6
    """DAgger iterations: the first collects with the experts acting, each later one with the student."""
    steps_per_iteration: Count = 60_000
    """Env steps collected per iteration (30 a second of simulated time)."""
    epochs: Count = 20
    """Passes over all the data collected so far, after each iteration."""
    batch_size: Count = 2048
    """Minibatch size of the fit."""
    learning_rate: Positive = 3e-4
    """Adam's step size for the student's policy layers (its value layers are left as they were)."""
    target_clip: Annotated[float, Number(ge=1.0, le=10.0)] = 1.2
    """The experts' mean actions are clipped to +- this before the fit: the env clips every action at 1, so
    beyond that only the sign matters, and a mean of 3 would cost the fit as much as a wrong one."""
    seed: Annotated[int, Number(whole=True, ge=0)] = 0
    """Seeds the env's episodes and the fit's minibatches: the same seed, the same student."""
    told: Switch = True
    """The student is told the activity label (``har-rl``). False: an ``rl`` student, taught by the same experts
    (``blind_student_env``): no label in its observation and no gait mode, so each expert's action is turned into
    the one that asks for the same joint targets from the env's own gait."""
    blind_residual_range_rad: Annotated[Optional[float], Number(gt=0, le=math.pi, optional=True, unit="rad")] = None
    """An ``rl`` student's ``EnvConfig.residual_range_rad`` (None: the env's). The stairs modes move the knees up to
    1.3 rad from the walk's reference, which offsets of the walk's 0.25 cannot reach."""

    def __post_init__(self) -> None:
        validate(self)
        if self.told and self.blind_residual_range_rad is not None:
            raise Exo2DError("DistillConfig.blind_residual_range_rad is the range of a student not told the label: "
                             "it needs told=False")


@dataclass
class DistillResult:
    """What ``distill`` wrote and measured."""

    folder: Path
    """The student's training folder."""
    iterations: List[Dict[str, float]]
    """Per iteration: steps, episodes, falls (of the policy acting), samples, loss (the fit's last epoch), seconds."""
    interrupted: bool
    """Stopped early by Ctrl-C or SIGTERM (the student as its last fit left it was written)."""


def _activities(env_config: Any) -> List[str]:
    """The activities the student's env asks for."""
    activity = env_config.activity
    if activity.activity is None:
        raise Exo2DError("distill: the student's env has no activity (EnvConfig.activity.activity is None): "
                         "set it to 'random' with the activities in ActivityConfig.choices")
    names = list(activity.choices) if activity.activity == "random" else [activity.activity]
    if activity.activity == "random" and activity.walk_first_s[1] > 0:
        names.insert(0, "walk")  # each episode walked in first
    return list(dict.fromkeys(names))


def _ankle_under(env_config: Any, label: str) -> Tuple[float, float]:
    """The ankle's stops in ``env_config`` while told ``label``: its mode's (``ActivityConfig.ankle_ranges``), else
    the body's."""
    return env_config.activity.ankle_range_of(label, env_config.body.ankle_range_deg)


def check_expert(label: str, expert: Any, env_config: Any, who: str = "distill: the {label} expert",
                 ignore: Tuple[str, ...] = ()) -> None:
    """Refuse an expert whose actions would mean something else in the student's env, naming the setting
    (``who`` names the expert in the message; ``ignore``: fields the caller adapts itself)."""
    from .presets import env_config_from_dict
    from .shaping import gait_controls

    trained = env_config_from_dict(expert.info["env"])  # its own env (load_policy gave it the student's)
    for name in (f for f in CONTROL_FIELDS if f not in ignore):
        theirs, ours = getattr(trained, name), getattr(env_config, name)
        if name == "gait":  # its reward weights change what the expert learnt, not what its actions do
            theirs, ours = gait_controls(theirs), gait_controls(ours)
        if name == "body":  # each body as its label leaves it: the ankle stops a mode sets (ActivityConfig.ankle_ranges)
            ours = dataclasses.replace(ours, ankle_range_deg=_ankle_under(env_config, label))
            theirs = dataclasses.replace(theirs, ankle_range_deg=_ankle_under(trained, label))
        if theirs != ours:
            raise Exo2DError(f"{who.format(label=label)} ({expert.folder}) was trained with another {name} than "
                             f"this env: {getattr(trained, name)!r} there, {getattr(env_config, name)!r} here")
    theirs, ours = trained.activity.gait_changes_of(label), env_config.activity.gait_changes_of(label)
    if tuple(theirs or ()) != tuple(ours or ()):
        raise Exo2DError(f"{who.format(label=label)} ({expert.folder}) has another {label} mode "
                         f"(ActivityConfig.gaits) than this env: {tuple(theirs or ())!r} there, "
                         f"{tuple(ours or ())!r} here")


CLOCK_MODE_FIELDS = ("cadence", "clock_wait_mps")
"""Gait-mode settings that change the clock, not the pose: a student not told the label cannot follow them."""


def blind_student_env(env_config: Any, residual_range_rad: Optional[float] = None) -> Any:
    """The env of a student not told the activity (an ``rl`` controller), from ``env_config``, the told one: no
    activity one-hot, no gait modes (nothing the label selects), the label's "walk" at the start gone, and
    ``residual_range_rad`` (None: the env's). Refuses what a mode does that it could not follow."""
    activity = env_config.activity
    for label, changes in activity.gaits:
        clock = [name for name, _ in changes if name in CLOCK_MODE_FIELDS]
        if clock:
            raise Exo2DError(f"distill: the {label} mode (ActivityConfig.gaits) sets {clock[0]}, which changes the "
                             "gait clock: a student not told the label cannot be taught it (only pose changes)")
    if activity.gaits and env_config.servo_feedforward:
        raise Exo2DError("distill: a student not told the label needs EnvConfig.servo_feedforward off: with it, a "
                         "gait mode also changes the joints' feedforward speeds")
    if env_config.action_mode != "residual" and activity.gaits:
        raise Exo2DError(f"distill: gait modes with action_mode {env_config.action_mode!r}: a student not told the "
                         "label is taught through residual actions only")
    blind = dataclasses.replace(activity, in_observation=False, gaits=(), ankle_ranges=(), first_label_s=0.0)
    return dataclasses.replace(env_config, activity=blind, residual_range_rad=(
        env_config.residual_range_rad if residual_range_rad is None else residual_range_rad))


def _blind_policy(start: Any, names: List[str], residual_range_rad: float) -> Tuple[Any, Any]:
    """``start`` (a loaded, told policy) as a student of observation ``names`` (its own less the one-hot) and
    actions of ``residual_range_rad``: the same network without the one-hot's inputs, its joint actions scaled so
    that it asks for the targets it asked for under the walk's mode; and its observation statistics less the
    one-hot's. It starts out acting as ``start`` told "walk"."""
    import torch
    from stable_baselines3.common.policies import ActorCriticPolicy

    from .model_files import ObservationNormalizer, RunningStatistics
    from .train import ACTION_KEYS, FIRST_LAYERS

    theirs = list(start.info["observation_names"])
    keep = [theirs.index(name) for name in names]
    dropped = [i for i, name in enumerate(theirs) if name not in names]
    told_walk = np.array([[1.0 if theirs[i] == "activity_walk" else 0.0 for i in dropped]])
    told_walk = start.normalizer.normalize_obs(_fill(told_walk, dropped, len(theirs)))[0, dropped]
    old = start.model.policy
    policy = ActorCriticPolicy(_box(len(names)), old.action_space, lambda _: 0.0,
                               net_arch=list(start.info["ppo"]["net_arch"]),
                               log_std_init=float(start.info["ppo"].get("log_std_init", 0.0)))
    ratio = start.env_config.residual_range_rad / residual_range_rad
    state, folded = {}, {}
    for key, value in old.state_dict().items():
        value = value.clone()
        if key in FIRST_LAYERS:  # the label's inputs as the start saw them told "walk", in the layer's bias
            folded[key.replace(".weight", ".bias")] = value[:, dropped] @ torch.as_tensor(told_walk,
                                                                                           dtype=value.dtype)
            value = value[:, keep]
        elif key in ACTION_KEYS:  # the six joints' rows; a clock-rate action is not an offset
            value[:6] = value[:6] + math.log(ratio) if key == "log_std" else value[:6] * ratio
        state[key] = value
    for key, extra in folded.items():
        state[key] = state[key] + extra
    policy.load_state_dict(state)
    policy.set_training_mode(False)
    rms = start.normalizer.obs_rms
    normalizer = ObservationNormalizer(RunningStatistics(rms.mean[keep], rms.var[keep], rms.count),
                                       start.normalizer.clip_obs, start.normalizer.epsilon,
                                       start.normalizer.norm_obs, start.normalizer.ret_rms,
                                       start.normalizer.clip_reward, start.normalizer.gamma,
                                       start.normalizer.norm_reward)
    return policy, normalizer


def _fill(values: np.ndarray, columns: List[int], size: int) -> np.ndarray:
    """A row of ``size`` observation entries, ``values`` in ``columns`` and the rest 0 (for normalising a part)."""
    row = np.zeros((1, size), dtype=np.float32)
    row[:, columns] = values
    return row


def _box(size: int) -> Any:
    import gymnasium as gym

    return gym.spaces.Box(-np.inf, np.inf, (size,), np.float32)


def _mean_actions(policy: Any, observations: np.ndarray) -> np.ndarray:
    import torch

    with torch.no_grad():
        return policy.get_distribution(torch.as_tensor(observations, dtype=torch.float32)).distribution.mean.numpy()


def _write_student(folder: Path, start: Any, policy: Any, normalizer: Any, env_config: Any,
                   record: Dict[str, Any]) -> None:
    """The student's training folder: the start policy's zip with the student's weights (and, for another
    observation, its observation space), its statistics, and a preset.json of the student's env with the
    distillation's record."""
    import torch
    from stable_baselines3.common.save_util import data_to_json

    from .env import observation_names
    from .model_files import save_statistics
    from .policies import MODEL_FILE, NORMALIZE_FILE, PRESET_FILE
    from .presets import env_config_to_dict

    weights = io.BytesIO()
    torch.save(policy.state_dict(), weights)
    source = start.folder / MODEL_FILE
    names = list(observation_names(env_config))

    def entry(name: str, old: zipfile.ZipFile) -> bytes:
        if name == "policy.pth":
            return weights.getvalue()
        if name == "data" and names != list(start.info["observation_names"]):  # JSON: its pickles stay unread
            data = json.loads(old.read(name).decode("utf-8"))
            data["observation_space"] = json.loads(data_to_json({"observation_space": _box(len(names))}))[
                "observation_space"]
            return json.dumps(data, indent=4).encode("utf-8")
        return old.read(name)

    def write_zip(tmp: str) -> None:  # the zip's other entries are copied as bytes, never unpickled
        with zipfile.ZipFile(source) as old, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as new:
            for item in old.infolist():
                if item.filename == "policy.optimizer.pth":
                    continue  # the start's optimiser state does not fit the student; fine-tuning starts afresh
                new.writestr(item, entry(item.filename, old))

    write_atomically(folder / MODEL_FILE, write_zip)
    if normalizer is start.normalizer:
        write_atomically(folder / NORMALIZE_FILE, lambda tmp: shutil.copyfile(start.folder / NORMALIZE_FILE, tmp))
    else:
        save_statistics(normalizer, folder / NORMALIZE_FILE)
    info = dict(start.info)
    info.update(env=env_config_to_dict(env_config), observation_names=names, distillation=record)
    told = "" if env_config.activity.one_hot else ", not told the activity,"
    info["description"] = (f"distilled{told} from an expert per activity (" +
                           ", ".join(f"{k}: {v}" for k, v in record["experts"].items()) + ")")
    write_text(folder / PRESET_FILE, json.dumps(info, indent=2))


def mixed_env(experts: Mapping[str, Union[str, Path]], rise_range_m: tuple = (0.12, 0.18), run_m: float = 0.3,
              slope_deg: float = 10.0, period_s: float = 0.0, mode_blend_s: Optional[float] = None,
              first_label_s: float = 0.0, ankle_modes: bool = False,
              change_label_delay_s: Tuple[float, float] = (0.0, 0.0),
              walk_first_s: Tuple[float, float] = (0.0, 0.0), walk_first_share: float = 1.0) -> Any:
    """A student's env for ``experts`` (walk, stairs_up, stairs_down, slope): the walk expert's env with every
    activity in the draw, each stairs expert's mode for its label, stairs of ``run_m`` tread drawn from
    ``rise_range_m`` each episode, and slopes from -``slope_deg`` to +``slope_deg``. ``period_s`` 0: one
    activity an episode; else a new one every ``period_s`` seconds, its ground laid ahead of the walker (the
    changes of the transition course). ``mode_blend_s`` (None: the walk expert's) is how fast a new label's mode
    blends in (``ActivityConfig.mode_blend_s``): that of experts trained walked in with a short blend.
    ``first_label_s`` (``ActivityConfig.first_label_s``): each episode starts told "walk" for this long, as in
    ``exo2d compare`` before the HAR model's first window is in; the walk expert teaches until then.
    ``change_label_delay_s`` (``ActivityConfig.change_label_delay_s``, with ``period_s``): each change is told
    that late, and the expert of the label still told teaches until then, as a controller switched by a streamed
    label acts. ``walk_first_s`` (``ActivityConfig.walk_first_s``): each episode walks first for a drawn time, then
    stairs up, stairs down or a slope begins as a change does (the adaptation test's walk and change); in
    ``walk_first_share`` of the episodes, the others starting in their activity as without it.
    ``ankle_modes``: an expert whose ankle range under its label (its body's, or its own ``ankle_ranges`` entry for
    that label) differs from the walk expert's brings it as its label's
    ankle stops (``ActivityConfig.ankle_ranges``), as an exoskeleton's mode may set them; else such an expert is
    refused (``check_expert``: another body)."""
    from .policies import PRESET_FILE, resolve
    from .presets import env_config_from_dict

    def trained_env(source: Union[str, Path]) -> Dict[str, Any]:  # its preset.json only: no weights loaded
        try:
            return json.loads((resolve(source) / PRESET_FILE).read_text())["env"]
        except (OSError, ValueError, KeyError) as exc:
            raise Exo2DError(f"mixed_env: {source}: no readable {PRESET_FILE} with its env ({exc})") from None

    names = ("walk", "stairs_up", "stairs_down", "slope")
    missing = [name for name in names if name not in experts]
    if missing:
        raise Exo2DError(f"mixed_env: no expert for {missing[0]} (it needs {', '.join(names)})")
    values = trained_env(experts["walk"])
    modes = []
    for label in ("stairs_up", "stairs_down"):
        theirs = trained_env(experts[label]).get("activity", {}).get("gaits", [])
        modes += [entry for entry in theirs if entry[0] == label]
    ankles = []
    walk_ankle = env_config_from_dict(values).body.ankle_range_deg
    for label in names[1:] if ankle_modes else ():
        theirs = _ankle_under(env_config_from_dict(trained_env(experts[label])), label)
        if tuple(theirs) != tuple(walk_ankle):
            ankles.append([label, list(theirs)])
    if not (isinstance(period_s, (int, float)) and period_s >= 0):
        raise Exo2DError(f"mixed_env: period_s must be a number >= 0 (s), got {period_s!r}")
    values["activity"].update(activity="random", in_observation=True, choices=list(names), period_s=float(period_s),
                              gaits=modes, ankle_ranges=ankles, run_up_policy=None,
                              run_up_legs=[])  # the walk expert's run-ups stay its own
    if mode_blend_s is not None:
        values["activity"]["mode_blend_s"] = mode_blend_s
    values["activity"]["first_label_s"] = first_label_s
    values["activity"]["change_label_delay_s"] = list(change_label_delay_s)
    values["activity"]["walk_first_s"] = list(walk_first_s)
    values["activity"]["walk_first_share"] = walk_first_share
    if walk_first_s[1] > 0:
        values["activity"]["choices"] = [name for name in names if name != "walk"]  # the walk comes first
    values["terrain"].update(step_run_m=run_m, step_rise_range_m=list(rise_range_m), step_rise_increment_m=None,
                             slope_deg=slope_deg, slope_range_deg=[-slope_deg, slope_deg])
    return env_config_from_dict(values)


def distill(experts: Mapping[str, Union[str, Path]], env_config: Any, out: Union[str, Path],
            start_from: Optional[Union[str, Path]] = None, config: DistillConfig = DistillConfig(),
            progress: Optional[Callable[[str], None]] = None) -> DistillResult:
    """Fit one student policy to ``experts`` (activity -> training folder or bundled policy) in ``env_config``
    (the student's env: every activity it asks for needs an expert) and write it to folder ``out``.

    ``start_from`` (default: the walk expert, else the first) gives the student's first weights and its
    observation statistics. ``progress`` receives a line per iteration.
    """
    import torch

    from .env import Exo2DEnv, observation_names
    from .policies import load_policy

    if not isinstance(config, DistillConfig):
        raise Exo2DError(f"distill: config must be a DistillConfig, got {config!r}")
    unknown = sorted(set(experts) - set(ACTIVITIES))
    if unknown:
        raise Exo2DError(f"distill: no activity {unknown[0]!r}: experts are named by activity "
                         f"({', '.join(ACTIVITIES)})")
    missing = [name for name in _activities(env_config) if name not in experts]
    if missing:
        raise Exo2DError(f"distill: the student's env asks for {missing[0]}, and there is no expert for it "
                         f"(experts: {', '.join(experts) or 'none'})")
    loaded = {label: load_policy(source, env_config=env_config) for label, source in experts.items()}
    for label, expert in loaded.items():
        check_expert(label, expert, env_config)
    if start_from is None:
        start_from = experts["walk"] if "walk" in experts else next(iter(experts.values()))
    # The student's own env: the told one, or for a student not told the label the same without it.
    student_env = env_config if config.told else blind_student_env(env_config, config.blind_residual_range_rad)
    seen_names = list(observation_names(student_env))
    start = load_policy(start_from)  # a copy of its own: the student is fitted in place
    folder = check_folder(out)
    if (folder / "policy.zip").exists() and folder.resolve() != start.folder.resolve():
        raise Exo2DError(f"{folder} already holds a policy: choose another out, or go on from it "
                         f"with start_from={str(folder)!r}")
    if start.normalizer is None:
        raise Exo2DError(f"distill: {start.folder} has no observation statistics to start the student from")
    start_names = list(start.info["observation_names"])
    if start_names == seen_names:  # a student of this env already (one to go on from)
        start = load_policy(start_from, env_config=student_env)
        student, normalizer = start.model.policy, start.normalizer
    else:  # a told policy: for a student not told the label, without the label's inputs
        start = load_policy(start_from, env_config=env_config)
        student, normalizer = ((start.model.policy, start.normalizer) if config.told else
                               _blind_policy(start, seen_names, student_env.residual_range_rad))
    normalize = normalizer.normalize_obs
    actor = list(student.mlp_extractor.policy_net.parameters()) + list(student.action_net.parameters())
    # One thread, as exo2d.train: the networks are small (faster so, and much faster beside another run), and
    # the experts' actions and the fit then come out the same on a machine of any core count: same seed, same
    # student. (Torch's default, a thread per core, splits the sums differently on another machine.)
    torch.set_num_threads(1)
    optimizer = torch.optim.Adam(actor, lr=config.learning_rate)
    generator = torch.Generator().manual_seed(config.seed)
    # The rollouts: the told env (the experts act by its label) without its training-only endings (speed line,
    # flight limit), its terrain ranges kept, so the data covers the stairs and slopes it will meet; with the
    # student's own action range.
    rollout = dataclasses.replace(env_config.for_evaluation(), terrain=env_config.terrain,
                                  residual_range_rad=student_env.residual_range_rad)
    shown = [list(observation_names(rollout)).index(name) for name in seen_names]  # what the student sees of it
    scale = env_config.residual_range_rad / student_env.residual_range_rad  # an expert's joint offsets, rescaled
    env = Exo2DEnv(config=rollout)
    # The fit's error in the experts' units: a joint's error in rad over the experts' range, whatever the student's.
    weights = torch.ones(len(env.action_space.low))
    weights[:6] = 1.0 / scale ** 2
    observations: List[np.ndarray] = []
    targets: List[np.ndarray] = []
    log: List[Dict[str, float]] = []
    with interrupt.stop_on_signal() as stop:
        obs, info = env.reset(seed=config.seed)
        for iteration in range(config.iterations):
            started, episodes, falls = time.perf_counter(), 0, 0
            for _ in range(config.steps_per_iteration):
                if stop.requested:
                    break
                expert = loaded[info["activity_label"]]
                target = _mean_actions(expert.model.policy, expert.normalizer.normalize_obs(
                    np.asarray(obs, dtype=np.float32))[None])[0]
                seen = normalize(np.asarray(obs, dtype=np.float32)[shown])
                shift = np.zeros_like(target)  # the student's action less the env's (the label's mode, rescaled)
                if not config.told:  # the expert's joint targets, asked for from the gait without a mode
                    shift[:6] = np.asarray(env.mode_offset()) / student_env.residual_range_rad
                    target[:6] = np.clip(target[:6], -1.0, 1.0) * scale
                observations.append(seen)
                targets.append(np.clip(target + shift, -config.target_clip, config.target_clip))
                acting = target if iteration == 0 else np.clip(_mean_actions(student, seen[None])[0], -1, 1) - shift
                obs, _, terminated, truncated, info = env.step(np.clip(acting, -1.0, 1.0))
                if terminated or truncated:
                    episodes += 1
                    falls += int(bool(info.get("fell")))
                    obs, info = env.reset()
            if stop.requested:
                break
            collected = time.perf_counter()
            data_x = torch.as_tensor(np.asarray(observations))
            data_y = torch.as_tensor(np.asarray(targets))
            student.set_training_mode(True)
            total = 0.0
            for _ in range(config.epochs):
                if stop.requested:  # a fit takes up to a minute or two: stop within it, the student as it is
                    break
                total = 0.0
                order = torch.randperm(len(data_x), generator=generator)
                for begin in range(0, len(order), config.batch_size):
                    batch = order[begin:begin + config.batch_size]
                    predicted = student.get_distribution(data_x[batch]).distribution.mean
                    loss = (((predicted - data_y[batch]) ** 2) * weights).mean()
                    optimizer.zero_grad()
                    loss.backward()
                    optimizer.step()
                    total += loss.item() * len(batch)
            student.set_training_mode(False)
            log.append({"iteration": iteration, "acting": "experts" if iteration == 0 else "student",
                        "steps": config.steps_per_iteration, "episodes": episodes, "falls": falls,
                        "samples": len(data_x), "loss": total / len(data_x),
                        "seconds": round(time.perf_counter() - started, 1)})
            if progress is not None:
                progress(f"iteration {iteration + 1}/{config.iterations}: {config.steps_per_iteration:,} steps with "
                         f"the {log[-1]['acting']} acting, {falls} falls in {episodes} episodes "
                         f"({collected - started:.0f} s); fitted {len(data_x):,} samples, loss {log[-1]['loss']:.4f} "
                         f"({time.perf_counter() - collected:.0f} s)")
    env.close()
    record = {"experts": {label: str(source) for label, source in experts.items()}, "start_from": str(start_from),
              "config": dataclasses.asdict(config), "iterations": log, "interrupted": stop.requested,
              "torch_threads": torch.get_num_threads()}
    _write_student(folder, start, student, normalizer, student_env, record)
    return DistillResult(folder=folder, iterations=log, interrupted=stop.requested)
