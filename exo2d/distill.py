"""Distillation: one policy, told the activity label, from an expert policy per activity.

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
refuses an expert that differs, naming the setting. The output is a training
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
import shutil
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Callable, Dict, List, Mapping, Optional, Tuple, Union

import numpy as np

from . import interrupt
from .activity import ACTIVITIES
from .checks import Count, Number, Positive, validate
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

    def __post_init__(self) -> None:
        validate(self)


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
    return list(dict.fromkeys(names))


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
        if theirs != ours:
            raise Exo2DError(f"{who.format(label=label)} ({expert.folder}) was trained with another {name} than "
                             f"this env: {getattr(trained, name)!r} there, {getattr(env_config, name)!r} here")
    theirs, ours = trained.activity.gait_changes_of(label), env_config.activity.gait_changes_of(label)
    if tuple(theirs or ()) != tuple(ours or ()):
        raise Exo2DError(f"{who.format(label=label)} ({expert.folder}) has another {label} mode "
                         f"(ActivityConfig.gaits) than this env: {tuple(theirs or ())!r} there, "
                         f"{tuple(ours or ())!r} here")


def _mean_actions(policy: Any, observations: np.ndarray) -> np.ndarray:
    import torch

    with torch.no_grad():
        return policy.get_distribution(torch.as_tensor(observations, dtype=torch.float32)).distribution.mean.numpy()


def _write_student(folder: Path, start: Any, policy: Any, env_config: Any, record: Dict[str, Any]) -> None:
    """The student's training folder: the start policy's zip with the student's weights, its statistics, and a
    preset.json of the student's env with the distillation's record."""
    import torch

    from .policies import MODEL_FILE, NORMALIZE_FILE, PRESET_FILE
    from .presets import env_config_to_dict

    weights = io.BytesIO()
    torch.save(policy.state_dict(), weights)
    source = start.folder / MODEL_FILE

    def write_zip(tmp: str) -> None:  # the zip's other entries are copied as bytes, never unpickled
        with zipfile.ZipFile(source) as old, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as new:
            for item in old.infolist():
                if item.filename == "policy.optimizer.pth":
                    continue  # the start's optimiser state does not fit the student; fine-tuning starts afresh
                new.writestr(item, weights.getvalue() if item.filename == "policy.pth" else old.read(item.filename))

    write_atomically(folder / MODEL_FILE, write_zip)
    write_atomically(folder / NORMALIZE_FILE, lambda tmp: shutil.copyfile(start.folder / NORMALIZE_FILE, tmp))
    info = dict(start.info)
    info.update(env=env_config_to_dict(env_config), distillation=record)
    info["description"] = ("distilled from an expert per activity (" +
                           ", ".join(f"{k}: {v}" for k, v in record["experts"].items()) + ")")
    write_text(folder / PRESET_FILE, json.dumps(info, indent=2))


def mixed_env(experts: Mapping[str, Union[str, Path]], rise_range_m: tuple = (0.12, 0.18), run_m: float = 0.3,
              slope_deg: float = 10.0, period_s: float = 0.0, mode_blend_s: Optional[float] = None,
              first_label_s: float = 0.0) -> Any:
    """A student's env for ``experts`` (walk, stairs_up, stairs_down, slope): the walk expert's env with every
    activity in the draw, each stairs expert's mode for its label, stairs of ``run_m`` tread drawn from
    ``rise_range_m`` each episode, and slopes from -``slope_deg`` to +``slope_deg``. ``period_s`` 0: one
    activity an episode; else a new one every ``period_s`` seconds, its ground laid ahead of the walker (the
    changes of the transition course). ``mode_blend_s`` (None: the walk expert's) is how fast a new label's mode
    blends in (``ActivityConfig.mode_blend_s``): that of experts trained walked in with a short blend.
    ``first_label_s`` (``ActivityConfig.first_label_s``): each episode starts told "walk" for this long, as in
    ``exo2d compare`` before the HAR model's first window is in; the walk expert teaches until then."""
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
    if not (isinstance(period_s, (int, float)) and period_s >= 0):
        raise Exo2DError(f"mixed_env: period_s must be a number >= 0 (s), got {period_s!r}")
    values["activity"].update(activity="random", in_observation=True, choices=list(names), period_s=float(period_s),
                              gaits=modes, run_up_policy=None, run_up_legs=[])  # the walk expert's run-ups stay its own
    if mode_blend_s is not None:
        values["activity"]["mode_blend_s"] = mode_blend_s
    values["activity"]["first_label_s"] = first_label_s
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

    from .env import Exo2DEnv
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
    start = load_policy(start_from, env_config=env_config)  # a copy of its own: the student is fitted in place
    folder = check_folder(out)
    if (folder / "policy.zip").exists() and folder.resolve() != start.folder.resolve():
        raise Exo2DError(f"{folder} already holds a policy: choose another out, or go on from it "
                         f"with start_from={str(folder)!r}")
    if start.normalizer is None:
        raise Exo2DError(f"distill: {start.folder} has no observation statistics to start the student from")
    student = start.model.policy
    normalize = start.normalizer.normalize_obs
    actor = list(student.mlp_extractor.policy_net.parameters()) + list(student.action_net.parameters())
    optimizer = torch.optim.Adam(actor, lr=config.learning_rate)
    generator = torch.Generator().manual_seed(config.seed)
    # The rollouts: the student's env without its training-only endings (speed line, flight limit), its
    # terrain ranges kept, so the data covers the stairs and slopes it will meet.
    rollout = dataclasses.replace(env_config.for_evaluation(), terrain=env_config.terrain)
    env = Exo2DEnv(config=rollout)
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
                seen = normalize(np.asarray(obs, dtype=np.float32))
                observations.append(seen)
                targets.append(np.clip(target, -config.target_clip, config.target_clip))
                acting = target if iteration == 0 else _mean_actions(student, seen[None])[0]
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
                    loss = ((predicted - data_y[batch]) ** 2).mean()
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
              "config": dataclasses.asdict(config), "iterations": log, "interrupted": stop.requested}
    _write_student(folder, start, student, env_config, record)
    return DistillResult(folder=folder, iterations=log, interrupted=stop.requested)
