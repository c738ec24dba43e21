"""Model files that run no code when loaded: students share them.

A pickle (and so joblib, SB3's ``PPO.load`` and ``VecNormalize.load``) can run
any code the moment it is read. exo2d's files are read without unpickling
anything:

* **the policy** (``policy.zip``, as SB3 writes it): only its weights are read,
  with ``torch.load(weights_only=True)`` (SB3's ``load_from_zip_file`` with
  ``load_data=False``); the network is built from ``preset.json``'s PPO
  settings, and the step count is read from the zip's ``data`` JSON without
  deserialising any of its pickled entries.
* **the observation statistics** (``normalize.json``): VecNormalize's running
  means and variances as plain JSON.
* **the HAR model** (``.skops``): the fitted scikit-learn Pipeline with skops,
  which refuses any type not on a list of known scikit-learn and NumPy types,
  and the rest as plain values.

Files from before (``vecnormalize.pkl``, ``.joblib``) are pickles: they load only
when asked with ``trust=True`` (``--trust`` at the command line), with a warning.
"""

from __future__ import annotations

import json
import math
import os
import warnings
import zipfile
from pathlib import Path
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np

from .errors import Exo2DError

PathLike = Union[str, os.PathLike]

STATISTICS_FORMAT = "exo2d-observation-statistics"


# -- observation statistics ------------------------------------------------------------------------


class RunningStatistics:
    """Mean, variance and count of a running quantity (the fields of SB3's ``RunningMeanStd``)."""

    def __init__(self, mean: Any, var: Any, count: float) -> None:
        self.mean = np.asarray(mean, dtype=np.float64)
        self.var = np.asarray(var, dtype=np.float64)
        self.count = float(count)


class ObservationNormalizer:
    """What evaluation needs of VecNormalize: ``(obs - mean) / sqrt(var + epsilon)``, clipped to +-clip_obs."""

    def __init__(self, obs_rms: RunningStatistics, clip_obs: float, epsilon: float, norm_obs: bool = True,
                 ret_rms: Optional[RunningStatistics] = None, clip_reward: float = 10.0, gamma: float = 0.99,
                 norm_reward: bool = True) -> None:
        self.obs_rms, self.ret_rms = obs_rms, ret_rms
        self.clip_obs, self.clip_reward, self.epsilon = float(clip_obs), float(clip_reward), float(epsilon)
        self.norm_obs, self.norm_reward, self.gamma = bool(norm_obs), bool(norm_reward), float(gamma)
        self.training = False

    def normalize_obs(self, obs: Any) -> np.ndarray:
        obs = np.asarray(obs)
        if not self.norm_obs:
            return obs
        scaled = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon)
        return np.clip(scaled, -self.clip_obs, self.clip_obs).astype(obs.dtype if obs.dtype.kind == "f" else np.float32)


def statistics_dict(normalizer: Any) -> Dict[str, Any]:
    """VecNormalize's (or an ``ObservationNormalizer``'s) statistics as plain JSON values."""
    def rms(stats: Any) -> Dict[str, Any]:  # .tolist(): a list for the observation, a number for the return
        return {"mean": np.asarray(stats.mean).tolist(), "var": np.asarray(stats.var).tolist(),
                "count": float(stats.count)}

    return {
        "format": STATISTICS_FORMAT, "version": 1,
        "obs": rms(normalizer.obs_rms), "ret": rms(normalizer.ret_rms) if normalizer.ret_rms is not None else None,
        "clip_obs": float(normalizer.clip_obs), "clip_reward": float(normalizer.clip_reward),
        "epsilon": float(normalizer.epsilon), "gamma": float(normalizer.gamma),
        "norm_obs": bool(normalizer.norm_obs), "norm_reward": bool(normalizer.norm_reward),
    }


def save_statistics(normalizer: Any, path: PathLike) -> Path:
    """Write the observation (and return) statistics to ``path`` as JSON, atomically."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(statistics_dict(normalizer)))
    os.replace(tmp, path)
    return path


def _vector(value: Any, what: str, path: Path, size: Optional[int] = None) -> np.ndarray:
    array = np.asarray(value, dtype=np.float64)
    if array.ndim != 1 or (size is not None and len(array) != size) or not np.all(np.isfinite(array)):
        raise Exo2DError(f"{path}: {what} must be a list of {size or 'some'} finite numbers")
    return array


def load_statistics(path: PathLike) -> ObservationNormalizer:
    """Read statistics written by ``save_statistics`` (plain JSON: nothing in it can run)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (UnicodeDecodeError, ValueError) as exc:
        raise Exo2DError(f"{path}: not JSON observation statistics ({exc})") from None
    if not (isinstance(data, dict) and data.get("format") == STATISTICS_FORMAT):
        raise Exo2DError(f"{path}: not exo2d observation statistics (no \"format\": \"{STATISTICS_FORMAT}\")")
    try:
        mean = _vector(data["obs"]["mean"], "obs.mean", path)
        var = _vector(data["obs"]["var"], "obs.var", path, len(mean))
        if np.any(var < 0):
            raise Exo2DError(f"{path}: obs.var must be >= 0")
        ret = None
        if data.get("ret") is not None:  # the return's statistics: one number each
            ret = RunningStatistics(float(data["ret"]["mean"]), float(data["ret"]["var"]), float(data["ret"]["count"]))
        numbers = {key: float(data[key]) for key in ("clip_obs", "clip_reward", "epsilon", "gamma")}
    except Exo2DError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise Exo2DError(f"{path}: observation statistics with a missing or bad field ({exc})") from None
    if not all(math.isfinite(v) and v >= 0 for v in numbers.values()):
        raise Exo2DError(f"{path}: clip_obs, clip_reward, epsilon and gamma must be finite numbers >= 0")
    return ObservationNormalizer(RunningStatistics(mean, var, float(data["obs"]["count"])), ret_rms=ret,
                                 norm_obs=bool(data.get("norm_obs", True)),
                                 norm_reward=bool(data.get("norm_reward", True)),
                                 **numbers)


def restore_vec_normalize(venv: Any, statistics: ObservationNormalizer) -> Any:
    """A training VecNormalize around ``venv`` that carries on from ``statistics`` (to resume a run)."""
    from stable_baselines3.common.vec_env import VecNormalize

    vec = VecNormalize(venv, norm_obs=statistics.norm_obs, norm_reward=statistics.norm_reward,
                       clip_obs=statistics.clip_obs, clip_reward=statistics.clip_reward, gamma=statistics.gamma,
                       epsilon=statistics.epsilon)
    for mine, saved in ((vec.obs_rms, statistics.obs_rms), (vec.ret_rms, statistics.ret_rms)):
        if saved is not None:
            mine.mean, mine.var, mine.count = saved.mean.copy(), saved.var.copy(), saved.count
    return vec


def load_pickled_statistics(path: PathLike, trust: bool = False) -> ObservationNormalizer:
    """An old ``vecnormalize.pkl``: a pickle, read only with ``trust=True`` (and a warning)."""
    import pickle

    path = Path(path)
    if not trust:
        raise Exo2DError(f"{path}: old observation statistics, stored as a pickle, which can run code when loaded; "
                         f"if you made it or trust it, load it with --trust (trust=True), which rewrites nothing")
    warnings.warn(f"{path}: loading a pickle because you trust it (it could run code)", stacklevel=2)
    try:
        with open(path, "rb") as handle:
            old = pickle.load(handle)
        return ObservationNormalizer(RunningStatistics(old.obs_rms.mean, old.obs_rms.var, old.obs_rms.count),
                                     old.clip_obs, old.epsilon, old.norm_obs,
                                     RunningStatistics(old.ret_rms.mean, old.ret_rms.var, old.ret_rms.count),
                                     old.clip_reward, old.gamma, old.norm_reward)
    except Exception as exc:  # a truncated or foreign file
        raise Exo2DError(f"{path}: cannot be read as observation statistics ({type(exc).__name__}: {exc})") from None


# -- the policy ----------------------------------------------------------------------------------------


class PolicyWeights:
    """A PPO policy network loaded from its weights alone: what evaluation uses of an SB3 ``PPO``."""

    def __init__(self, policy: Any, num_timesteps: int) -> None:
        self.policy = policy
        self.num_timesteps = int(num_timesteps)
        self.observation_space = policy.observation_space
        self.action_space = policy.action_space

    def predict(self, observation: Any, deterministic: bool = True):
        return self.policy.predict(observation, deterministic=deterministic)


def saved_steps(zip_path: PathLike) -> int:
    """``num_timesteps`` from an SB3 zip's ``data`` JSON, read as JSON only (its pickled entries stay unread)."""
    zip_path = Path(zip_path)
    try:
        with zipfile.ZipFile(zip_path) as archive:
            data = json.loads(archive.read("data").decode("utf-8"))
        steps = data["num_timesteps"]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
        raise Exo2DError(f"{zip_path}: not an SB3 model zip ({type(exc).__name__}: {exc})") from None
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
        raise Exo2DError(f"{zip_path}: num_timesteps in its data must be a whole number >= 0, got {steps!r}")
    return steps


def load_policy_weights(zip_path: PathLike, observation_size: int, action_size: int, net_arch: Sequence[int],
                        log_std_init: float = 0.0) -> PolicyWeights:
    """Build SB3's MlpPolicy for these sizes and load ``zip_path``'s weights into it, unpickling nothing."""
    import gymnasium as gym
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.save_util import load_from_zip_file

    zip_path = Path(zip_path)
    steps = saved_steps(zip_path)
    try:
        _, params, _ = load_from_zip_file(zip_path, device="cpu", load_data=False)
    except Exception as exc:  # torch.load(weights_only=True) refuses anything but tensors; or a broken zip
        raise Exo2DError(f"{zip_path}: its weights cannot be read safely ({type(exc).__name__}: "
                         f"{str(exc).splitlines()[0] if str(exc) else ''})") from None
    if "policy" not in params:
        raise Exo2DError(f"{zip_path}: no policy weights (policy.pth) in the zip")
    box = gym.spaces.Box(-np.inf, np.inf, (observation_size,), np.float32)
    actions = gym.spaces.Box(-1.0, 1.0, (action_size,), np.float32)
    policy = ActorCriticPolicy(box, actions, lambda _: 0.0, net_arch=list(net_arch), log_std_init=log_std_init)
    expected = policy.state_dict()
    saved = params["policy"]
    for name in sorted(set(expected) | set(saved)):
        theirs = tuple(saved[name].shape) if name in saved else None
        ours = tuple(expected[name].shape) if name in expected else None
        if theirs != ours:
            raise Exo2DError(f"{zip_path}: the weights do not fit a policy of {observation_size} observations, "
                             f"{action_size} actions and layers {list(net_arch)}: {name} is {theirs or 'missing'} "
                             f"in the file, {ours or 'absent'} here")
    policy.load_state_dict(saved)
    policy.set_training_mode(False)
    return PolicyWeights(policy, steps)
