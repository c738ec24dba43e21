"""Model files that run no code when loaded: crafted files are refused and their payloads never run."""

import base64
import json
import pickle
import shutil
import zipfile

import numpy as np
import pytest

from exo2d.errors import Exo2DError
from exo2d.model_files import load_statistics, save_statistics, saved_steps
from exo2d.policies import bundled_dir, load_policy


class Payload:
    """Unpickling this creates the file ``marker``: what a crafted model file could do instead."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


class OldVecNormalize:
    """What an old folder's vecnormalize.pkl held: VecNormalize's statistics and settings, without its envs."""


def rewrite_zip(path, replace):
    """Rewrite the zip at ``path`` with the members in ``replace`` (name -> bytes) swapped in."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    members.update(replace)
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)


@pytest.fixture()
def walk_copy(tmp_path):
    folder = tmp_path / "walk"
    shutil.copytree(bundled_dir("walk"), folder)
    return folder


def test_a_crafted_weights_file_is_refused_and_its_payload_does_not_run(walk_copy, tmp_path):
    marker = tmp_path / "ran"
    rewrite_zip(walk_copy / "policy.zip", {"policy.pth": pickle.dumps(Payload(marker))})
    with pytest.raises(Exo2DError, match="its weights cannot be read safely"):
        load_policy(walk_copy)
    assert not marker.exists()


def test_pickled_entries_in_the_zips_data_are_never_deserialised(walk_copy, tmp_path):
    marker = tmp_path / "ran"
    with zipfile.ZipFile(walk_copy / "policy.zip") as archive:
        data = json.loads(archive.read("data"))
    evil = {":type:": "<class 'function'>", ":serialized:": base64.b64encode(pickle.dumps(Payload(marker))).decode()}
    data["policy_class"] = evil
    data["lr_schedule"] = evil
    rewrite_zip(walk_copy / "policy.zip", {"data": json.dumps(data).encode()})
    policy = load_policy(walk_copy)
    assert not marker.exists()
    reference = load_policy("walk")
    obs, _ = reference.make_env().reset(seed=3)
    np.testing.assert_array_equal(policy(obs), reference(obs))
    assert policy.steps == reference.steps == saved_steps(bundled_dir("walk") / "policy.zip") > 0


def test_old_pickled_statistics_load_only_when_trusted(walk_copy, tmp_path):
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    marker = tmp_path / "ran"
    stats = load_statistics(walk_copy / "normalize.json")
    (walk_copy / "normalize.json").unlink()
    (walk_copy / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    with pytest.raises(Exo2DError, match="stored as a pickle, which can run code when loaded.*--trust"):
        load_policy(walk_copy)
    assert not marker.exists()

    old = OldVecNormalize()
    old.obs_rms, old.ret_rms = RunningMeanStd(shape=stats.obs_rms.mean.shape), RunningMeanStd(shape=())
    old.obs_rms.mean, old.obs_rms.var = stats.obs_rms.mean, stats.obs_rms.var
    for name in ("clip_obs", "clip_reward", "epsilon", "gamma"):
        setattr(old, name, getattr(stats, name))
    old.norm_obs = old.norm_reward = True
    (walk_copy / "vecnormalize.pkl").write_bytes(pickle.dumps(old))
    with pytest.warns(UserWarning, match="loading a pickle because you trust it"):
        trusted = load_policy(walk_copy, trust=True)
    obs, _ = trusted.make_env().reset(seed=0)
    np.testing.assert_array_equal(trusted(obs), load_policy("walk")(obs))


def test_statistics_round_trip_and_normalise_as_vecnormalize_does(tmp_path):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from exo2d.env import Exo2DEnv

    vec = VecNormalize(DummyVecEnv([Exo2DEnv]), gamma=1.0)
    vec.reset()
    for _ in range(50):
        vec.step(np.random.default_rng(0).uniform(-1, 1, (1, 6)))
    path = save_statistics(vec, tmp_path / "normalize.json")
    loaded = load_statistics(path)
    obs = np.random.default_rng(1).normal(0, 3, (4, vec.observation_space.shape[0])).astype(np.float32)
    np.testing.assert_allclose(loaded.normalize_obs(obs), vec.normalize_obs(obs), rtol=1e-6, atol=1e-6)
    assert loaded.gamma == 1.0 and loaded.ret_rms.count == pytest.approx(vec.ret_rms.count)


@pytest.mark.parametrize("text, message", [
    ("not json", "not JSON observation statistics"),
    ('{"format": "something else"}', "not exo2d observation statistics"),
    ('{"format": "exo2d-observation-statistics", "obs": {"mean": [0, 1], "var": [1]}}', "obs.var must be a list of 2"),
    ('{"format": "exo2d-observation-statistics", "obs": {"mean": [0], "var": '
     '[-1], "count": 1}}', "obs.var must be >= 0"),
])
def test_bad_statistics_name_the_problem(tmp_path, text, message):
    (tmp_path / "normalize.json").write_text(text)
    with pytest.raises(Exo2DError, match=message):
        load_statistics(tmp_path / "normalize.json")
