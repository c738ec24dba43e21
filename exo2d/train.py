"""PPO training (Stable-Baselines3) with gamma = 1, checkpoints, GIFs and resuming.

``train(preset, out)`` writes into the folder ``out``:

* ``policy.zip`` and ``normalize.json``: the PPO model and its observation and
  reward statistics, with ``preset.json`` (the env config, the PPO settings and
  the observation layout);
* ``progress.csv``: one row per rollout (steps, wall time, episode return,
  distance, fall rate, episode length) and ``learning_curve.png``;
* ``checkpoints/``: the model every ``total / checkpoints`` steps, each with a GIF
  of a deterministic rollout, and ``training.gif``, a montage of those rollouts
  captioned with the steps and the distance walked.

Every file is written to a temporary name and moved into place, so a
checkpoint is never half-written. Ctrl-C and SIGTERM save the model and stop;
``resume=True`` continues from ``policy.zip`` up to the new total, or from the
last checkpoint if the run was killed before it could save (``resume_point``).
"""

from __future__ import annotations

import contextlib
import csv
import gc
import json
import math
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor, VecNormalize

from . import interrupt
from .body import BodyConfig
from .env import EnvConfig, Exo2DEnv, memory_source, observation_names
from .errors import Exo2DError
from .model_files import (ObservationNormalizer, RunningStatistics, load_statistics, restore_vec_normalize,
                          save_statistics, saved_steps)
from .presets import GaitSchedule, Preset, PPOConfig, env_config_from_dict, env_config_to_dict, get_preset
from .outputs import write_atomically, write_text
from .policies import MODEL_FILE, NORMALIZE_FILE, PRESET_FILE, TrainedPolicy
from .render import BipedRenderer, save_gif
from .shaping import GaitConfig

PROGRESS_FIELDS = ("steps", "wall_s", "episodes", "mean_return", "mean_distance_m", "fall_rate", "mean_episode_s",
                   "fps")
"""Columns of progress.csv."""


def _save_model(model: Any, normalizer: Any, folder: Path) -> None:
    """The model as SB3's zip (only its weights are ever read back) and the statistics as JSON, each atomically."""
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f".{MODEL_FILE}.tmp.zip"  # SB3 appends .zip to names without it
    try:
        model.save(tmp)
        os.replace(tmp, folder / MODEL_FILE)
    finally:
        if tmp.exists():
            tmp.unlink()
    save_statistics(normalizer, folder / NORMALIZE_FILE)


def _write_json(path: Path, data: Dict[str, Any]) -> None:
    write_text(path, json.dumps(data, indent=2))


TRAINING_INFO = ("distance", "fell")
"""The info keys training reads (VecMonitor's episode record); the training envs build only these."""


def _make_env(config: Dict[str, Any]) -> gym.Env:
    """A training env whose step info holds only ``TRAINING_INFO``: the env's whole info (contacts, joint angles,
    reward terms, ...) costs about a tenth of a step to build, and SB3's DummyVecEnv deep-copies every info dict of
    every step (25 us a step for the whole one)."""
    env_config = env_config_from_dict(config)
    env = Exo2DEnv(config=env_config)
    env.keep_info(TRAINING_INFO)
    if env_config.activity.run_up_policy is not None:
        from .run_up import run_up_env

        return run_up_env(env, env_config)
    return env


def make_vec_env(config: EnvConfig, ppo: PPOConfig, seed: int):
    """``ppo.n_envs`` envs in a VecMonitor (episode return, length, distance, fall)."""
    from functools import partial

    factory = partial(_make_env, env_config_to_dict(config))
    envs = [factory] * ppo.n_envs
    vec = SubprocVecEnv(envs) if ppo.subprocess else DummyVecEnv(envs)
    vec.seed(seed)
    return VecMonitor(vec, info_keywords=TRAINING_INFO)


@dataclass
class TrainResult:
    """What a training run produced."""

    folder: Path
    steps: int
    wall_s: float
    interrupted: bool
    checkpoints: List[Dict[str, Any]]


def _rollout_frames(policy: TrainedPolicy, seconds: float, seed: int, caption: str) -> tuple:
    env = policy.make_env(max_episode_seconds=seconds)
    renderer = BipedRenderer()
    obs, _ = env.reset(seed=seed)
    frames = [renderer.draw(env.biped.pose(), env.course, caption=caption.format(distance=0.0))]
    info = {"distance": 0.0}
    for _ in range(env.config.max_episode_steps):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        frames.append(renderer.draw(env.biped.pose(), env.course, terms=env.last_reward_terms,
                                    caption=caption.format(distance=info["distance"])))
        if terminated or truncated:
            break
    return frames, float(info["distance"]), float(info.get("time", 0.0)), bool(info.get("fell", False))


def learning_curve(progress_csv: Path, out: Path, title: str = "") -> Path:
    """Plot return and distance against steps from ``progress.csv``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    with open(progress_csv) as handle:
        rows = [r for r in csv.DictReader(handle) if r["mean_return"] not in ("", "nan")]
    fig = Figure(figsize=(7, 4.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    steps = [int(r["steps"]) for r in rows]
    ax.plot(steps, [float(r["mean_return"]) for r in rows], color="tab:blue", label="episode return")
    ax.set_xlabel("training steps")
    ax.set_ylabel("episode return", color="tab:blue")
    ax2 = ax.twinx()
    ax2.plot(steps, [float(r["mean_distance_m"]) for r in rows], color="tab:green", label="distance (m)")
    ax2.set_ylabel("distance per episode (m)", color="tab:green")
    ax.set_title(title or "learning curve")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return write_atomically(out, lambda tmp: fig.savefig(tmp, format="png"))


class HeldStatistics(RunningMeanStd):
    """Observation statistics that stay as they are (``PPOConfig.hold_obs_statistics``): VecNormalize's updates do
    nothing."""

    def update(self, arr: np.ndarray) -> None:
        return None


def hold_statistics(vec: VecNormalize) -> None:
    """Keep ``vec``'s observation statistics from now on (``HeldStatistics``)."""
    held = HeldStatistics(shape=vec.obs_rms.mean.shape)
    held.mean, held.var, held.count = vec.obs_rms.mean.copy(), vec.obs_rms.var.copy(), vec.obs_rms.count
    vec.obs_rms = held


class CriticWarmup(BaseCallback):
    """Holds the policy (its layers, action head and exploration noise) while the value network alone learns, until
    ``steps`` env steps (``PPOConfig.critic_warmup_steps``): a warm-started policy whose critic never learnt its
    returns (a distilled student) is otherwise moved by advantages that are noise."""

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = steps

    def _policy_parameters(self) -> List[Any]:
        policy = self.model.policy
        return [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters(), policy.log_std]

    def _hold(self, held: bool) -> None:
        for parameter in self._policy_parameters():
            parameter.requires_grad_(not held)  # Adam skips a parameter without a gradient

    def _on_rollout_end(self) -> None:  # the update on this rollout comes next: held if the rollout ends within it
        self._hold(self.num_timesteps <= self.steps)

    def _on_training_end(self) -> None:
        self._hold(False)

    def _on_step(self) -> bool:
        return True


class TrainingCallback(BaseCallback):
    """Logs progress.csv each rollout and writes a checkpoint (model + GIF) every ``every`` steps."""

    def __init__(self, folder: Path, every: int, preset_info: Dict[str, Any], seed: int, gif_seconds: float,
                 wall_before: float, schedule: Optional[GaitSchedule] = None,
                 start_gait: Optional[GaitConfig] = None) -> None:
        super().__init__()
        self.folder, self.every, self.preset_info = folder, every, preset_info
        self.seed, self.gif_seconds, self.wall_before = seed, gif_seconds, wall_before
        self.schedule, self.start_gait = schedule, start_gait
        self.checkpoints: List[Dict[str, Any]] = []
        self.stop = interrupt.StopRequest()
        """Set by Ctrl-C or SIGTERM (``interrupt.stop_on_signal``): training ends at the next step."""

    def _on_training_start(self) -> None:
        self.started = self.last_time = time.perf_counter()
        self.last_steps = self.num_timesteps
        self.last_checkpoint = (self.num_timesteps // self.every) * self.every

    def _on_rollout_start(self) -> None:
        # Between rollouts: the weights have just been updated on the last one (within a rollout they do not change).
        if self.num_timesteps - self.last_checkpoint >= self.every:
            self.last_checkpoint = (self.num_timesteps // self.every) * self.every
            self.checkpoint()
        if self.schedule is not None:  # the reference gait's curriculum: this rollout's reference
            gait = self.schedule.gait_at(self.start_gait, self.num_timesteps)
            if asdict(gait) != self.preset_info["env"]["gait"]:
                self.training_env.env_method("set_reference_gait", gait)
                self.preset_info["env"]["gait"] = asdict(gait)  # saved with the model trained on it from now on

    def _on_step(self) -> bool:
        return not self.stop.requested

    def _on_rollout_end(self) -> None:
        episodes = list(self.model.ep_info_buffer)  # the last 100 episodes (VecMonitor)
        now = time.perf_counter()
        fps = (self.num_timesteps - self.last_steps) / max(now - self.last_time, 1e-9)
        self.last_time, self.last_steps = now, self.num_timesteps

        def mean(key: str) -> float:
            return float(np.mean([e[key] for e in episodes])) if episodes else float("nan")

        row = {
            "steps": self.num_timesteps,
            "wall_s": f"{self.wall_before + now - self.started:.1f}",
            "episodes": len(episodes),
            "mean_return": f"{mean('r'):.3f}",
            "mean_distance_m": f"{mean('distance'):.3f}",
            "fall_rate": f"{mean('fell'):.3f}",
            "mean_episode_s": f"{mean('l') / self.preset_info['control_hz']:.3f}",
            "fps": f"{fps:.0f}",
        }
        fields = PROGRESS_FIELDS
        if self.preset_info["env"].get("terrain", {}).get("step_rise_increment_m") is not None:
            # the adaptive stair curriculum: the envs' mean stair height now
            row["stair_rise_m"] = f"{np.mean(self.training_env.get_attr('stair_rise_m')):.4f}"
            fields = PROGRESS_FIELDS + ("stair_rise_m",)
        path = self.folder / "progress.csv"
        new = not path.exists()
        with open(path, "a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=fields)
            if new:
                writer.writeheader()
            writer.writerow(row)

    def checkpoint(self) -> Dict[str, Any]:
        """Save the model now into ``checkpoints/steps_N/`` with a GIF of a deterministic rollout."""
        steps = self.num_timesteps
        folder = self.folder / "checkpoints" / f"steps_{steps:09d}"
        normalizer = self.model.get_env()
        _save_model(self.model, normalizer, folder)
        _write_json(folder / PRESET_FILE, self.preset_info)
        policy = TrainedPolicy(self.model, _frozen(normalizer), env_config_from_dict(self.preset_info["env"]),
                               self.preset_info, folder)
        frames, distance, seconds, fell = _rollout_frames(policy, self.gif_seconds, self.seed,
                                                          caption=f"{steps:,} steps   distance {{distance:5.2f}} m")
        save_gif(frames, folder / "rollout.gif", fps=self.preset_info["control_hz"])
        record = {"steps": steps, "distance_m": distance, "seconds": seconds, "fell": fell,
                  "gif": str(folder / "rollout.gif"), "frames": frames}
        self.checkpoints.append(record)
        return record


def _frozen(normalizer: VecNormalize) -> ObservationNormalizer:
    """A copy of VecNormalize's statistics, without its envs, that evaluation does not update."""
    obs = normalizer.obs_rms
    return ObservationNormalizer(RunningStatistics(obs.mean.copy(), obs.var.copy(), obs.count), normalizer.clip_obs,
                                 normalizer.epsilon, normalizer.norm_obs)


ACTION_KEYS = ("action_net.weight", "action_net.bias", "log_std")
"""The policy's parameters with one row per action."""
FIRST_LAYERS = ("mlp_extractor.policy_net.0.weight", "mlp_extractor.value_net.0.weight")
"""The parameters that weigh the observation's entries."""


def warm_start(model: Any, normalizer: Any, source: Union[str, os.PathLike], env_names: List[str],
               env_config: Optional[EnvConfig] = None, std: Optional[float] = None) -> None:
    """Copy a trained policy's weights and observation statistics into a new ``model`` (fine-tuning).

    The source's observation entries must all be in ``env_names`` (the new env
    may add entries, such as the activity one-hot); the first layer's weights
    of added entries start at zero, so the new model starts out acting exactly
    like the source. Added entries get mean 0.25 and variance 0.19 (a one-hot
    over four activities) in the observation statistics; an added memory entry
    (``EnvConfig.memory_steps``) gets those of the entry it remembers. An added
    clock-rate action (``EnvConfig.clock_rate_action``) starts at 0, the clock
    at its own rate, with the source's mean exploration noise. With
    ``env_config`` (the new env's) and residual actions in both envs, a wider
    or narrower ``residual_range_rad`` rescales the action layer and the
    exploration noise, so that every joint offset the source asked for (in
    radians) is asked for again; only offsets beyond the old range, which the
    source's clipping cut off, now reach further. A wider ``net_arch`` (as many layers, each at least as wide)
    gets the source's units and starts out acting exactly like it. ``std`` (``PPOConfig.warm_start_std``) sets every
    action's exploration noise to that standard deviation instead of the source's.
    """
    from .policies import load_policy

    trained = load_policy(source)
    source_names = list(trained.info["observation_names"])
    missing = [name for name in source_names if name not in env_names]
    if missing:
        raise Exo2DError(f"{source}: cannot start from this policy: this env has no "
                         f"{', '.join(missing)} in its observation")
    index = [env_names.index(name) for name in source_names]
    target = model.policy.state_dict()
    theirs = trained.model.policy.state_dict()
    extra = [key for key in target if key not in theirs]
    if extra:
        raise Exo2DError(f"{source}: cannot start from this policy: this network has {extra[0]}, it does not "
                         "(a deeper net_arch?)")
    for key, value in theirs.items():
        if key not in target:
            raise Exo2DError(f"{source}: cannot start from this policy: its network has {key}, this one does not")
        columns = index if key in FIRST_LAYERS else list(range(value.shape[-1]))
        target[key] = _embedded(key, value, target[key], columns, source)
    old, new = trained.env_config, env_config
    if (new is not None and old.action_mode == new.action_mode == "residual"
            and old.residual_range_rad != new.residual_range_rad):
        ratio = old.residual_range_rad / new.residual_range_rad  # the same offsets in rad, in the new action's units
        for key in ACTION_KEYS:  # the six joints' entries (a clock-rate action is not an offset)
            target[key] = target[key].clone()
            target[key][:6] = target[key][:6] + math.log(ratio) if key == "log_std" else target[key][:6] * ratio
    if std is not None:
        target["log_std"] = torch.full_like(target["log_std"], math.log(std))
    model.policy.load_state_dict(target)
    if trained.normalizer is not None:
        rms, source_rms = normalizer.obs_rms, trained.normalizer.obs_rms
        rms.mean[:] = 0.25
        rms.var[:] = 0.19
        rms.mean[index] = source_rms.mean
        rms.var[index] = source_rms.var
        for i, name in enumerate(env_names):  # a remembered entry starts with the statistics of the entry itself
            remembered = memory_source(name)
            if remembered is not None and name not in source_names and remembered[0] in source_names:
                rms.mean[i] = source_rms.mean[source_names.index(remembered[0])]
                rms.var[i] = source_rms.var[source_names.index(remembered[0])]
        rms.count = source_rms.count


def _embedded(key: str, value: Any, goal: Any, columns: List[int], source: Any) -> Any:
    """``value``, one of the source network's parameters, placed in ``goal``, the new network's, so that the new
    network computes what the source did.

    A weight's ``columns`` are where its inputs went (the observation's entries the source saw, or the first units
    of a wider layer below); the other inputs get weight 0. A wider layer's added units keep their random start:
    their outputs reach nothing (the layer above gives them weight 0), so they can learn without changing a
    single action at first (Net2Net's function-preserving growth, Chen et al. 2016). An added clock-rate action
    starts at 0 (the clock at its own rate) with the source's mean exploration noise.
    """
    rows = value.shape[0]
    if key in ACTION_KEYS:  # a row per action: the same actions, or a clock-rate action added to the six joints'
        rows_fit = goal.shape[0] == rows or (rows == 6 and goal.shape[0] == 7)
    else:  # a row per unit: a layer as wide or wider (the value head's one row stays one)
        rows_fit = goal.shape[0] >= rows
    if goal.ndim != value.ndim or not rows_fit or (value.ndim == 2 and goal.shape[1] <= max(columns)):
        raise Exo2DError(f"{source}: cannot start from this policy: {key} is {tuple(value.shape)} there and "
                         f"{tuple(goal.shape)} here (a narrower net_arch?)")
    placed = goal.clone()
    if key in ACTION_KEYS:  # an added action row (the clock's rate) acts as "its own rate", not at random
        placed[rows:] = value.mean() if key == "log_std" else 0.0
    if value.ndim == 2:
        placed[:rows] = 0.0
        placed[:rows, columns] = value
    else:
        placed[:rows] = value
    return placed


def _new_model(vec: Any, ppo_config: PPOConfig, seed: int) -> Any:
    """SB3's PPO with the preset's settings: every hyperparameter comes from ``PPOConfig``."""
    return PPO(
        "MlpPolicy", vec, gamma=ppo_config.gamma, gae_lambda=ppo_config.gae_lambda,
        learning_rate=ppo_config.learning_rate, n_steps=ppo_config.n_steps, batch_size=ppo_config.batch_size,
        n_epochs=ppo_config.n_epochs, clip_range=ppo_config.clip_range, ent_coef=ppo_config.ent_coef,
        max_grad_norm=ppo_config.max_grad_norm, seed=seed, device="cpu", verbose=0,
        policy_kwargs={"net_arch": list(ppo_config.net_arch), "log_std_init": ppo_config.log_std_init},
    )


def bundled_stand_in(preset: Preset, seed: Optional[int] = None, body: Optional[BodyConfig] = None,
                     init_from: Optional[str] = None) -> Optional[Path]:
    """The bundled policy that is this training's result, if one is: the same env, seed and start, no other body.

    ``quick`` is ``walk``'s training stopped sooner, so the bundled ``walk``
    stands in for it too.
    """
    from .policies import TRAINED, bundled_dir

    if body is not None or (init_from is not None and init_from != preset.init_from):
        return None
    for name in TRAINED:
        folder = bundled_dir(name)
        if not (folder / PRESET_FILE).is_file():
            continue
        info = json.loads((folder / PRESET_FILE).read_text())
        same_env = env_config_from_dict(info["env"]) == preset.final_env_config(info["total_timesteps"])
        if same_env and info["seed"] == (0 if seed is None else seed) and info.get("init_from") == preset.init_from:
            return folder
    return None


def copy_bundled_result(source: Path, out: Union[str, os.PathLike]) -> Path:
    """Copy a bundled policy's files into the training folder ``out`` (the fast path's stand-in for training)."""
    import shutil

    folder = Path(out)
    check_out_folder(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name in (MODEL_FILE, NORMALIZE_FILE, PRESET_FILE, "evaluation.json"):
        if (source / name).is_file():
            write_atomically(folder / name, lambda tmp: shutil.copyfile(source / name, tmp))
    return folder


def resume_point(folder: Union[str, os.PathLike]) -> Optional[Path]:
    """The folder a run in ``folder`` resumes from (None: nothing to resume).

    That is the run's own saved model (``policy.zip``, written when training
    ends, at Ctrl-C or SIGTERM), or its last whole checkpoint if that has more
    steps: a run killed before it could save (a power cut, ``kill -9``, a
    session's hard end) resumes from the checkpoint and loses only the steps
    after it. A checkpoint is whole once its model, statistics and preset are
    all on disk (each is written atomically, the preset last).
    """
    from .model_files import saved_steps

    folder = Path(folder)
    points = [folder] if (folder / MODEL_FILE).is_file() and (folder / NORMALIZE_FILE).is_file() else []
    points += [c for c in sorted((folder / "checkpoints").glob("steps_*"))
               if all((c / name).is_file() for name in (MODEL_FILE, NORMALIZE_FILE, PRESET_FILE))]
    if not points:
        return None
    steps = [saved_steps(point / MODEL_FILE) for point in points]
    return points[int(np.argmax(steps))]  # the first of the most steps: the run's own model on a tie


def _drop_progress_after(folder: Path, steps: int) -> None:
    """Rewrite progress.csv without the rows logged after ``steps`` (the steps a resumed run trains again)."""
    path = folder / "progress.csv"
    if not path.is_file():
        return
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        fields, rows = reader.fieldnames, list(reader)
    kept = [row for row in rows if int(row["steps"]) <= steps]
    if fields and len(kept) < len(rows):
        def write(tmp: str) -> None:
            with open(tmp, "w", newline="") as out:
                writer = csv.DictWriter(out, fieldnames=fields)
                writer.writeheader()
                writer.writerows(kept)

        write_atomically(path, write)


def check_out_folder(folder: Union[str, os.PathLike], resume: bool = False) -> None:
    """Refuse, before any work, a folder that already holds a run (without ``resume``) or holds none (with it)."""
    folder = Path(folder)
    if resume and resume_point(folder) is None:
        if (folder / MODEL_FILE).is_file():
            raise Exo2DError(f"{folder}: no {NORMALIZE_FILE} to resume from (a folder from an older exo2d?)")
        raise Exo2DError(f"{folder}: nothing to resume (no {MODEL_FILE}, and no whole checkpoint in "
                         f"{folder / 'checkpoints'})")
    if not resume and (folder / MODEL_FILE).exists():
        raise Exo2DError(f"{folder} already holds a trained policy: use --resume to continue it, or another --out")
    if not resume and (folder / "progress.csv").exists():
        raise Exo2DError(f"{folder} holds another run's progress.csv: use --resume to continue it, or another --out")


def train(preset: Union[str, Preset], out: Union[str, os.PathLike], steps: Optional[int] = None,
          seed: Optional[int] = None,
          n_envs: Optional[int] = None, resume: bool = False, progress_bar: bool = True,
          gif_seconds: float = 6.0, checkpoints: Optional[int] = None, init_from: Optional[str] = None,
          body: Optional[BodyConfig] = None) -> TrainResult:
    """Train ``preset`` for ``steps`` env steps (the preset's budget by default) into folder ``out``.

    ``n_envs`` overrides the preset's number of envs (its minibatch shrinks to
    the rollout if it must). ``init_from`` (a training folder or bundled policy; default: the preset's
    ``init_from``) starts from that policy's weights instead of random ones.
    ``body`` trains another body (e.g. ``BodyConfig.for_person(1.50, 50)``), with
    the reward's knee and foot targets moved to its legs (``RewardConfig.for_legs``).
    ``seed`` defaults to 0; a resumed run keeps its own seed, envs and body.
    """
    preset = get_preset(preset) if isinstance(preset, str) else preset
    folder = Path(out)
    check_out_folder(folder, resume)
    total = int(steps if steps is not None else preset.total_timesteps)
    if total < 1:
        raise Exo2DError(f"steps must be >= 1, got {total}")
    if not (isinstance(gif_seconds, (int, float)) and 0 < gif_seconds <= 3600):  # checked before hours of training
        raise Exo2DError(f"gif_seconds (each checkpoint's GIF) must be a number of seconds > 0 and <= 3600, "
                         f"got {gif_seconds!r}")
    ppo_config = preset.ppo
    if n_envs is not None:  # a minibatch cannot be larger than the rollout: it shrinks with fewer envs
        ppo_config = replace(ppo_config, n_envs=n_envs,
                             batch_size=min(ppo_config.batch_size, n_envs * ppo_config.n_steps))
    env_config = preset.env_config()
    if body is not None:
        env_config = replace(env_config, body=body,
                             reward=env_config.reward.for_legs(body.thigh_length, body.shank_length))
    schedule, start_gait = preset.gait_schedule, env_config.gait
    torch.set_num_threads(1)  # small networks: one thread is fastest and reproducible
    if resume:
        if body is not None:
            raise Exo2DError("a resumed run keeps the body it was trained with: leave out the body (--height, --mass)")
        point = resume_point(folder)
        info = json.loads((point / PRESET_FILE).read_text())  # a checkpoint's: with the reference gait it had
        if "distillation" in info:  # exo2d.distill wrote it: no PPO run to continue
            raise Exo2DError(f"{folder} holds a distilled policy, not a PPO run to resume: fine-tune it with "
                             f"--init-from {folder} and another --out")
        if info["preset"] != preset.name:
            raise Exo2DError(f"{folder} was trained with preset {info['preset']!r}, not {preset.name!r}")
        if seed is not None and seed != info["seed"]:
            raise Exo2DError(f"{folder} was trained with seed {info['seed']}: a resumed run "
                             "keeps it (leave out --seed)")
        if n_envs is not None and n_envs != info["ppo"]["n_envs"]:
            raise Exo2DError(f"{folder} was trained with {info['ppo']['n_envs']} envs: a resumed run keeps them "
                             f"(leave out --n-envs)")
        env_config = env_config_from_dict(info["env"])  # with the reference gait the run had reached
        saved = info.get("gait_schedule")
        schedule = None if saved is None else GaitSchedule(saved["start_steps"], saved["end_steps"],
                                                           tuple(tuple(pair) for pair in saved["target"]))
        start_gait = GaitConfig(**saved["start"]) if saved is not None else env_config.gait
        ppo_config = PPOConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in info["ppo"].items()})
        seed = info["seed"]
    else:
        seed = 0 if seed is None else seed
    folder.mkdir(parents=True, exist_ok=True)
    preset_info = {
        "preset": preset.name,
        "description": preset.description,
        "changes": [asdict(c) for c in preset.changes],
        "env": env_config_to_dict(env_config),
        "ppo": asdict(ppo_config),
        "seed": seed,
        "total_timesteps": total,
        "control_hz": env_config.control_hz,
        "observation_names": list(observation_names(env_config)),
        "init_from": init_from if init_from is not None else preset.init_from,
        "gait_schedule": None if schedule is None else {**asdict(schedule), "start": asdict(start_gait)},
    }
    vec = make_vec_env(env_config, ppo_config, seed)
    try:
        if resume:  # a new model with the run's own settings, its weights and statistics read back (no pickles)
            vec = restore_vec_normalize(vec, load_statistics(point / NORMALIZE_FILE))
            model = _new_model(vec, ppo_config, seed)
            try:
                model.set_parameters(str(point / MODEL_FILE), exact_match=True, device="cpu")
            except Exception as exc:  # weights of another network, or a broken zip
                raise Exo2DError(f"{point / MODEL_FILE}: cannot be read to resume ({type(exc).__name__}: "
                                 f"{str(exc).splitlines()[0] if str(exc) else ''})") from None
            model.num_timesteps = saved_steps(point / MODEL_FILE)
            done_before = model.num_timesteps
            if done_before >= total:
                raise Exo2DError(f"{folder} has already trained {done_before:,} steps; ask for more with --steps")
            _drop_progress_after(folder, done_before)
            start_wall = _last_wall(folder)
        else:
            vec = VecNormalize(vec, norm_obs=True, norm_reward=ppo_config.normalize_reward, gamma=ppo_config.gamma)
            model = _new_model(vec, ppo_config, seed)
            if preset_info["init_from"]:
                warm_start(model, vec, preset_info["init_from"], preset_info["observation_names"], env_config,
                           std=ppo_config.warm_start_std or None)
            done_before = 0
            start_wall = 0.0
        if preset_info["init_from"] and ppo_config.hold_obs_statistics:
            hold_statistics(vec)
        _write_json(folder / PRESET_FILE, preset_info)
        n_checkpoints = checkpoints if checkpoints is not None else preset.checkpoints
        rollout = ppo_config.n_envs * ppo_config.n_steps
        total = -(-total // rollout) * rollout  # SB3 trains whole rollouts: say so to its progress bar
        every = max(rollout, total // max(1, n_checkpoints))  # a checkpoint at most every rollout
        callback = TrainingCallback(folder, every, preset_info, seed, gif_seconds, wall_before=start_wall,
                                    schedule=schedule, start_gait=start_gait)
        interrupted = False
        started = time.perf_counter()
        try:
            # SIGTERM (a `kill`, a job's time limit) is handled as Ctrl-C is: save, then exit.
            with interrupt.stop_on_signal(callback.stop), _collector_spares_what_exists():
                callbacks = [callback, CriticWarmup(ppo_config.critic_warmup_steps)] if (
                    preset_info["init_from"] and ppo_config.critic_warmup_steps) else callback
                model.learn(total_timesteps=total - done_before, callback=callbacks, progress_bar=progress_bar,
                            reset_num_timesteps=not resume)
        except KeyboardInterrupt:
            interrupted = True
        interrupted = interrupted or callback.stop.requested
        wall = time.perf_counter() - started
        _save_model(model, vec, folder)
        _write_json(folder / PRESET_FILE, preset_info)  # with the reference gait the run ended with
        last = callback.checkpoints[-1]["steps"] if callback.checkpoints else None
        if not interrupted and (last is None or model.num_timesteps - last >= rollout):
            callback.checkpoint()  # the end of training, unless a checkpoint was written within the last rollout
        _write_outputs(folder, callback.checkpoints, preset)
        return TrainResult(folder, int(model.num_timesteps), wall, interrupted,
                           [{k: v for k, v in c.items() if k != "frames"} for c in callback.checkpoints])
    finally:
        vec.close()


@contextlib.contextmanager
def _collector_spares_what_exists():
    """Keep the objects alive now (torch's, SB3's, the model's: millions) out of Python's cyclic garbage collector
    while training (``gc.freeze``); the same results, sooner.

    Every env reset leaves a Pymunk space's worth of reference cycles for the
    collector, so its full collections keep coming, and each one walked every
    object in the process: a sixth of the wall time of a training's first 40k
    steps (``benchmarks/train_time.py``). Does nothing if objects are frozen already.
    """
    if gc.get_freeze_count():
        yield
        return
    gc.collect()
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def _last_wall(folder: Path) -> float:
    try:
        with open(folder / "progress.csv") as handle:
            rows = list(csv.DictReader(handle))
        return float(rows[-1]["wall_s"]) if rows else 0.0
    except (FileNotFoundError, KeyError, ValueError):
        return 0.0


def _write_outputs(folder: Path, checkpoints: List[Dict[str, Any]], preset: Preset) -> None:
    if (folder / "progress.csv").exists():
        learning_curve(folder / "progress.csv", folder / "learning_curve.png", title="exo2d "
                                                                                     f"train --preset {preset.name}")
    frames = [frame for c in checkpoints for frame in c["frames"]]
    if not frames:  # resumed runs: rebuild the montage from the checkpoints' GIFs on disk
        frames = _frames_from_gifs(sorted((folder / "checkpoints").glob("steps_*/rollout.gif")))
    if frames:
        save_gif(frames, folder / "training.gif", fps=30)


def _frames_from_gifs(paths: List[Path]) -> List[np.ndarray]:
    from PIL import Image, ImageSequence

    frames = []
    for path in paths:
        with Image.open(path) as gif:
            frames += [np.asarray(frame.convert("RGB")) for frame in ImageSequence.Iterator(gif)]
    return frames
