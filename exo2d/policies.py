"""Trained policies: loading a training folder (or a bundled policy) and running it in the env.

A training folder holds ``policy.zip`` (the SB3 PPO model), ``normalize.json``
(its observation statistics) and ``preset.json`` (the env it was trained in,
with the observation layout and the PPO settings). Loading runs no code from
the files (``exo2d.model_files``): only the zip's weights are read, the
network is built from ``preset.json``. Folders from before, with a pickled
``vecnormalize.pkl``, load only with ``trust=True``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Optional, Tuple, Union

import numpy as np

from .env import EnvConfig, Exo2DEnv, action_size, observation_names
from .errors import Exo2DError
from .presets import env_config_from_dict

TRAINED = ("walk", "case-report", "har-walk", "terrains")
"""Bundled policies that are a preset's training: ``exo2d train --preset NAME --seed 0``."""
STUDENTS = ("stairs", "stairs-blind")
"""Bundled policies distilled from an expert per activity (``exo2d distill``, the training reference's stairs work):
``stairs`` is told the activity (exo2d compare's ``har-rl``), ``stairs-blind`` is not (its ``rl``)."""
BUNDLED = TRAINED + STUDENTS
"""Policies shipped with exo2d, by name."""
HAR_MODELS = {"svm": "har_model.skops", "svm-stream": "har_model_stream.skops"}
"""HAR models shipped with exo2d, by name: RBF SVMs trained on the shipped sample ('exo2d har train sample --split
subject'), ``svm`` on the paper's 2.56 s windows (128 samples), ``svm-stream`` on 0.64 s ones (``--window 32``), the
one exo2d compare streams a label from every 0.2 s."""

MODEL_FILE = "policy.zip"
NORMALIZE_FILE = "normalize.json"
OLD_NORMALIZE_FILE = "vecnormalize.pkl"
"""Observation statistics as exo2d wrote them before 0.x: a pickle, loaded only when trusted."""
PRESET_FILE = "preset.json"


def bundled_dir(name: str) -> Path:
    """The folder of the bundled policy ``name`` (a package folder, so ``-`` becomes ``_``)."""
    return Path(__file__).resolve().parent / "data" / "policies" / name.replace("-", "_")


def bundled_har_model(name: str = "svm") -> Path:
    """The shipped HAR model ``name`` (``HAR_MODELS``): by default the RBF SVM trained on the shipped sample
    ('exo2d har train sample --split subject')."""
    if name not in HAR_MODELS:
        raise Exo2DError(f"{name!r}: no such shipped HAR model ({', '.join(HAR_MODELS)})")
    return Path(__file__).resolve().parent / "data" / HAR_MODELS[name]


def har_model_path(model: Union[str, Path]) -> Path:
    """The HAR model file for ``model``: a shipped model's name (``HAR_MODELS``) or a file."""
    return bundled_har_model(str(model)) if str(model) in HAR_MODELS else Path(model)


def resolve(model: Union[str, Path]) -> Path:
    """The training folder for ``model``: a folder, a ``policy.zip`` inside one, or a bundled name."""
    path = Path(model)
    if path.is_dir():
        return path
    if path.is_file() and path.name.endswith(".zip"):
        return path.parent
    if str(model) in BUNDLED:
        folder = bundled_dir(str(model))
        if not (folder / MODEL_FILE).is_file():
            raise Exo2DError(f"the bundled policy {model!r} is missing from this installation ({folder})")
        return folder
    raise Exo2DError(f"{model}: no such training folder, policy.zip or bundled policy ({', '.join(BUNDLED)})")


@dataclass
class TrainedPolicy:
    """A PPO policy with its observation normalisation and the env config it was trained in."""

    model: Any
    """The policy: an SB3 PPO model while training, a ``model_files.PolicyWeights`` when loaded from disk."""
    normalizer: Any
    """The observation statistics (``normalize_obs``), or None."""
    env_config: EnvConfig
    """The env it was trained in."""
    info: Dict[str, Any]
    """The contents of preset.json."""
    folder: Path
    """Where it was loaded from."""

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        action, _ = self.model.predict(obs, deterministic=True)
        return action

    def make_env(self, render_mode: Optional[str] = None, **overrides: Any) -> Exo2DEnv:
        """An env like the one the policy was trained in."""
        return Exo2DEnv(render_mode=render_mode, config=self.env_config, **overrides)

    @property
    def steps(self) -> int:
        """Training steps behind the policy."""
        return int(self.model.num_timesteps)


def check_layout(trained: Tuple[str, ...], env: Tuple[str, ...], source: str) -> None:
    """Refuse a policy whose observation layout is not the env's, naming the first difference."""
    if tuple(trained) == tuple(env):
        return
    for i, (a, b) in enumerate(zip(trained, env)):
        if a != b:
            raise Exo2DError(f"{source}: the policy was trained on another observation layout: entry {i} is "
                             f"{a!r} there and {b!r} in this env ({len(trained)} against {len(env)} entries)")
    raise Exo2DError(f"{source}: the policy was trained on {len(trained)} observation entries, this env has {len(env)}")


def load_policy(model: Union[str, Path], env_config: Optional[EnvConfig] = None, trust: bool = False) -> TrainedPolicy:
    """Load a trained policy (a training folder, its ``policy.zip`` or a bundled name), running no code from it.

    With ``env_config``, the policy is checked against that env's observation
    layout; otherwise it runs in the env it was trained in. ``trust=True``
    allows an old folder's pickled ``vecnormalize.pkl`` (with a warning).
    """
    from .model_files import load_pickled_statistics, load_policy_weights, load_statistics

    folder = resolve(model)
    model_path = folder / MODEL_FILE
    if not model_path.is_file():
        raise Exo2DError(f"{folder}: no {MODEL_FILE} (train one with 'exo2d train --out {folder}')")
    try:
        info = json.loads((folder / PRESET_FILE).read_text())
        trained_config = env_config_from_dict(info["env"])
        trained_names = tuple(info["observation_names"])
        net_arch = [int(n) for n in info["ppo"]["net_arch"]]
        log_std_init = float(info["ppo"].get("log_std_init", 0.0))
    except FileNotFoundError:
        raise Exo2DError(f"{folder}: no {PRESET_FILE} beside {MODEL_FILE}: not a "
                         "folder written by 'exo2d train'") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise Exo2DError(f"{folder / PRESET_FILE}: not a valid exo2d training record ({exc})") from None
    config = env_config if env_config is not None else trained_config
    env_names = observation_names(config)
    check_layout(trained_names, env_names, str(folder))
    if action_size(config) != action_size(trained_config):
        raise Exo2DError(f"{folder}: this policy takes {action_size(trained_config)} actions and the env "
                         f"{action_size(config)} (EnvConfig.clock_rate_action: {trained_config.clock_rate_action} "
                         f"there, {config.clock_rate_action} here)")
    weights = load_policy_weights(model_path, len(env_names), action_size(config), net_arch, log_std_init)
    normalize_path = folder / NORMALIZE_FILE
    if normalize_path.is_file():
        normalizer = load_statistics(normalize_path)
    elif (folder / OLD_NORMALIZE_FILE).is_file():
        normalizer = load_pickled_statistics(folder / OLD_NORMALIZE_FILE, trust=trust)
    else:  # every exo2d training writes it: without it the policy sees unscaled inputs
        raise Exo2DError(f"{folder}: no {NORMALIZE_FILE} beside {MODEL_FILE}; the policy needs its observation "
                         "statistics (without them it walks wrong), so copy the whole training folder")
    shape = normalizer.obs_rms.mean.shape
    if shape != (len(env_names),):
        raise Exo2DError(f"{normalize_path}: observation statistics of shape {shape}, this env has ({len(env_names)},)")
    return TrainedPolicy(weights, normalizer, config, info, folder)
