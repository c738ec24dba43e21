"""Training with real Stable-Baselines3 PPO on tiny budgets: artifacts, resume, layouts, evaluate, Ctrl-C."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from exo2d.errors import Exo2DError
from helpers import exo2d_cli
from exo2d.policies import load_policy
from exo2d.presets import PPOConfig, Preset, get_preset
from exo2d.train import train

TINY = PPOConfig(n_envs=2, n_steps=256, batch_size=256, n_epochs=2)

pytestmark = pytest.mark.slow  # every test here trains PPO


def tiny(name="case-report", **env):
    base = get_preset(name)
    return Preset(name=base.name, description=base.description, env={**base.env, **env}, ppo=TINY,
                  total_timesteps=2048, checkpoints=2, changes=base.changes)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run") / "case"
    result = train(tiny(), folder, steps=2048, seed=0, progress_bar=False, gif_seconds=1.0)
    return folder, result


def test_training_writes_every_artifact(trained):
    folder, result = trained
    assert result.steps == 2048 and not result.interrupted
    for name in ("policy.zip", "normalize.json", "preset.json", "progress.csv", "learning_curve.png", "training.gif"):
        assert (folder / name).is_file() and (folder / name).stat().st_size > 0, name
    checkpoints = sorted((folder / "checkpoints").glob("steps_*"))
    assert [p.name for p in checkpoints] == ["steps_000001024", "steps_000002048"]
    for checkpoint in checkpoints:
        assert {"policy.zip", "normalize.json", "preset.json", "rollout.gif"} <= {p.name for p in checkpoint.iterdir()}
    with Image.open(folder / "training.gif") as gif:
        assert gif.n_frames == 2 * 31  # two checkpoints, 1 s rollouts at 30 Hz (if none fell)
    rows = (folder / "progress.csv").read_text().splitlines()
    assert rows[0].startswith("steps,wall_s") and [int(r.split(",")[0]) for r in rows[1:]] == [512, 1024, 1536, 2048]
    info = json.loads((folder / "preset.json").read_text())
    assert info["preset"] == "case-report" and info["ppo"]["gamma"] == 1.0 and len(info["observation_names"]) == 34
    assert not list(folder.rglob(".*.tmp*"))  # no temporary file left behind


def test_same_seed_same_policy(tmp_path, trained):
    folder, _ = trained
    again = tmp_path / "again"
    train(tiny(), again, steps=2048, seed=0, progress_bar=False, gif_seconds=0.5, checkpoints=1)
    a, b = load_policy(folder), load_policy(again)
    for pa, pb in zip(a.model.policy.parameters(), b.model.policy.parameters()):
        assert np.array_equal(pa.detach().numpy(), pb.detach().numpy())


def test_resume_continues_the_step_count(tmp_path):
    folder = tmp_path / "run"
    train(tiny(), folder, steps=1024, seed=1, progress_bar=False, gif_seconds=0.5, checkpoints=1)
    with pytest.raises(Exo2DError, match="already holds a trained policy"):
        train(tiny(), folder, steps=2048, seed=1, progress_bar=False)
    result = train(tiny(), folder, steps=2048, resume=True, progress_bar=False, gif_seconds=0.5, checkpoints=2)
    assert result.steps == 2048 and load_policy(folder).steps == 2048
    steps = [int(r.split(",")[0]) for r in (folder / "progress.csv").read_text().splitlines()[1:]]
    assert steps == [512, 1024, 1536, 2048]
    with pytest.raises(Exo2DError, match="already trained 2,048 steps"):
        train(tiny(), folder, steps=2048, resume=True, progress_bar=False)
    with pytest.raises(Exo2DError, match="trained with seed 1: a resumed run keeps it"):
        train(tiny(), folder, steps=4096, resume=True, seed=2, progress_bar=False)
    with pytest.raises(Exo2DError, match="trained with 2 envs: a resumed run keeps them"):
        train(tiny(), folder, steps=4096, resume=True, n_envs=4, progress_bar=False)
    # a folder another run left its progress in, without a policy: never mixed with a new run
    (folder / "policy.zip").unlink()
    with pytest.raises(Exo2DError, match="holds another run's progress.csv"):
        train(tiny(), folder, steps=1024, progress_bar=False)
    # the CLI refuses before it announces anything
    cli = run_cli("train", "--preset", "case-report", "--out", str(tmp_path / "run"), "--steps", "512")
    assert cli.returncode == 2 and cli.stdout == "" and "progress.csv" in cli.stderr


def test_a_run_killed_before_it_saved_resumes_from_its_last_checkpoint(tmp_path, trained):
    import shutil

    from exo2d.train import resume_point

    folder = tmp_path / "killed"
    shutil.copytree(trained[0], folder)
    assert resume_point(folder) == folder  # the run's own model, on a tie with its last checkpoint
    # an older policy.zip (saved at a Ctrl-C, resumed, then killed) loses to a later checkpoint
    shutil.copyfile(folder / "checkpoints" / "steps_000001024" / "policy.zip", folder / "policy.zip")
    assert resume_point(folder) == folder / "checkpoints" / "steps_000002048"
    # killed (kill -9, a power cut) after the first checkpoint, before it could save: no model of its own,
    # a half-written second checkpoint (no preset yet), and progress logged past the checkpoint
    for name in ("policy.zip", "normalize.json", "checkpoints/steps_000002048/preset.json"):
        (folder / name).unlink()
    assert resume_point(folder) == folder / "checkpoints" / "steps_000001024"
    with pytest.raises(Exo2DError, match="holds another run's progress.csv: use --resume"):
        train(tiny(), folder, steps=2048, progress_bar=False)
    result = train(tiny(), folder, steps=2048, resume=True, progress_bar=False, gif_seconds=0.2)
    assert result.steps == 2048 and load_policy(folder).steps == 2048
    steps = [int(r.split(",")[0]) for r in (folder / "progress.csv").read_text().splitlines()[1:]]
    assert steps == [512, 1024, 1536, 2048]  # the rows after the checkpoint dropped, then trained again
    assert (folder / "checkpoints" / "steps_000002048" / "preset.json").is_file()  # rewritten whole
    # nothing whole to resume from: refused by name before any work
    empty = tmp_path / "empty"
    (empty / "checkpoints" / "steps_000001024").mkdir(parents=True)
    (empty / "progress.csv").write_text("steps,wall_s\n512,1.0\n")
    with pytest.raises(Exo2DError, match="nothing to resume .no policy.zip, and no whole checkpoint"):
        train(tiny(), empty, steps=2048, resume=True, progress_bar=False)


def test_a_policy_of_another_observation_layout_is_refused(tmp_path, trained):
    folder, _ = trained
    other = tmp_path / "other"
    other.mkdir()
    for name in ("policy.zip", "normalize.json"):
        (other / name).write_bytes((folder / name).read_bytes())
    info = json.loads((folder / "preset.json").read_text())
    info["observation_names"] = info["observation_names"][:29] + ["activity_walk"] + info["observation_names"][29:]
    (other / "preset.json").write_text(json.dumps(info))
    with pytest.raises(Exo2DError, match="another observation layout: entry 29 is 'activity_walk' "
                                         "there and 'l_foot_contact'"):
        load_policy(other)


def test_a_model_for_another_env_is_refused(tmp_path, trained):
    from stable_baselines3 import PPO

    folder, _ = trained
    other = tmp_path / "pendulum"
    other.mkdir()
    PPO("MlpPolicy", "Pendulum-v1", n_steps=64, batch_size=64, device="cpu").save(other / "policy.zip")
    (other / "preset.json").write_text((folder / "preset.json").read_text())
    with pytest.raises(Exo2DError, match=r"do not fit a policy of 34 observations, 6 actions.*action_net.bias is "
                                         r"\(1,\) in the file, \(6,\) here"):
        load_policy(other)


def test_evaluate_json_matches_a_hand_rollout(trained):
    folder, _ = trained
    result = exo2d_cli("evaluate", str(folder), "--episodes", "2", "--seconds", "2", "--seed", "5", "--json")
    assert result.returncode == 0, result.stderr
    scores = json.loads(result.stdout)
    for key in ("mean_distance_m", "mean_speed_mps", "fall_rate", "mean_episode_s", "reward_terms",
                "step_frequency_hz", "foot_slip_m_per_step"):
        assert key in scores
    policy = load_policy(folder)
    env = policy.make_env(max_episode_seconds=2)
    distances, returns, lengths = [], [], []
    for seed in (5, 6):
        obs, _ = env.reset(seed=seed)
        total, info = 0.0, {}
        while True:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            total += reward
            if terminated or truncated:
                break
        distances.append(info["distance"])
        returns.append(total)
        lengths.append(info["time"])
    assert scores["mean_distance_m"] == pytest.approx(np.mean(distances))
    assert scores["mean_return"] == pytest.approx(np.mean(returns))
    assert scores["mean_episode_s"] == pytest.approx(np.mean(lengths))
    assert set(scores["reward_terms"]) == {"hip", "knee", "foot", "forward", "posture", "inclination"}
    assert set(scores) >= {"step_length_left_m", "step_length_right_m", "step_length_symmetry_pct",
                           "step_time_symmetry_pct", "double_support_fraction", "flight_fraction", "step_through"}


def test_render_and_evaluate_cli_with_a_trained_folder(tmp_path, trained):
    folder, _ = trained
    out = tmp_path / "walk.gif"
    result = exo2d_cli("render", str(folder), "--seconds", "1", "--out", str(out))
    assert result.returncode == 0, result.stderr
    with Image.open(out) as gif:
        assert gif.n_frames >= 2
    result = exo2d_cli("evaluate", str(tmp_path / "nothing"))
    assert result.returncode == 2 and result.stderr.startswith("exo2d: error:") and "Traceback" not in result.stderr


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_or_a_kill_saves_and_exits(tmp_path, signum):
    """Ctrl-C, or SIGTERM (a `kill`, a job's time limit): the model is saved and --resume can go on."""
    folder = tmp_path / "interrupted"
    process = subprocess.Popen([sys.executable, "-m", "exo2d", "train", "--preset", "case-report", "--steps",
                                "10000000",
                                "--n-envs", "2", "--out", str(folder), "--no-progress"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.time() + 120
    while not (folder / "progress.csv").exists() and time.time() < deadline:
        time.sleep(0.2)
    os.killpg(process.pid, signum)  # as Ctrl-C does: the trainer and its env workers all get it
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "interrupted at" in stdout and "Traceback" not in stderr and "Exception ignored" not in stderr
    assert load_policy(folder).steps > 0


def test_ctrl_c_stops_an_evaluation_with_one_line():
    process = subprocess.Popen([sys.executable, "-m", "exo2d", "evaluate", "walk", "--episodes", "1000"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    heading = process.stdout.readline()  # printed once the policy is loaded and the episodes begin
    assert heading.startswith("walk: 1000 episodes of up to")
    time.sleep(0.5)
    os.killpg(process.pid, signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert stderr.strip() == "exo2d: interrupted"


def test_the_walk_preset_trains_end_to_end(tmp_path):
    folder = tmp_path / "walk"
    result = train(tiny("walk"), folder, steps=1024, seed=0, progress_bar=False, gif_seconds=0.5, checkpoints=1)
    assert result.steps == 1024
    policy = load_policy(folder)
    assert policy.env_config.action_mode == "residual" and policy.env_config.gait.clock_hz == 0.9
    assert policy.make_env().observation_space.shape == (36,)
    assert {c["what"] for c in policy.info["changes"]} == {c.what for c in get_preset("walk").changes}


def test_a_warm_start_acts_like_its_source_whatever_the_added_entries_say():
    """init_from: the walk policy's weights in a net that also sees the activity one-hot."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from exo2d.env import observation_names
    from exo2d.train import make_vec_env, warm_start

    config = get_preset("har-walk").env_config()
    vec = VecNormalize(make_vec_env(config, TINY, seed=0))
    model = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0)
    names = list(observation_names(config))
    warm_start(model, vec, "walk", names)
    source = load_policy("walk")
    assert names[:-5] == list(source.info["observation_names"])
    obs, _ = source.make_env().reset(seed=0)
    expected = source(obs)
    for one_hot in np.eye(5):
        full = np.concatenate([obs, one_hot]).astype(np.float32)
        action, _ = model.predict(vec.normalize_obs(full), deterministic=True)
        assert np.allclose(action, expected, atol=1e-5)
    vec.close()


def test_a_warm_start_with_a_memory_acts_like_its_source_and_gives_the_memory_its_entries_statistics():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from exo2d.env import observation_names
    from exo2d.train import make_vec_env, warm_start

    config = get_preset("walk").env_config(memory_steps=(2,))
    vec = VecNormalize(make_vec_env(config, TINY, seed=0))
    model = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0)
    names = list(observation_names(config))
    warm_start(model, vec, "walk", names)
    source = load_policy("walk")
    source_names = list(source.info["observation_names"])
    rms = source.normalizer.obs_rms
    assert vec.obs_rms.var[names.index("r_knee_velocity_2_ago")] == rms.var[source_names.index("r_knee_velocity")]
    assert vec.obs_rms.mean[names.index("pelvis_vx_2_ago")] == rms.mean[source_names.index("pelvis_vx")]
    obs, _ = source.make_env().reset(seed=0)
    for past in (np.zeros(len(names) - len(obs)), np.linspace(-1, 1, len(names) - len(obs))):
        full = np.concatenate([obs, past]).astype(np.float32)
        action, _ = model.predict(vec.normalize_obs(full), deterministic=True)
        assert np.allclose(action, source(obs), atol=1e-5)
    vec.close()


def test_a_warm_start_with_a_wider_residual_asks_for_the_same_joint_offsets_in_radians():
    """--set residual_range_rad on a fine-tuning run: the action layer is rescaled, not reinterpreted."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from exo2d.env import observation_names
    from exo2d.train import make_vec_env, warm_start

    source = load_policy("walk")
    old_range = source.env_config.residual_range_rad
    config = get_preset("walk").env_config(residual_range_rad=2 * old_range)
    vec = VecNormalize(make_vec_env(config, TINY, seed=0))
    model = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0)
    warm_start(model, vec, "walk", list(observation_names(config)), config)
    obs, _ = source.make_env().reset(seed=0)
    with torch.no_grad():
        def offsets(policy, normalizer, residual):  # the Gaussian's mean and spread, in rad of joint offset
            distribution = policy.get_distribution(torch.as_tensor(normalizer.normalize_obs(obs)[None])).distribution
            return distribution.mean.numpy()[0] * residual, distribution.stddev.numpy()[0] * residual
        before = offsets(source.model.policy, source.normalizer, old_range)
        after = offsets(model.policy, vec, 2 * old_range)
    assert np.allclose(after[0], before[0], atol=1e-5) and np.allclose(after[1], before[1], atol=1e-6)
    assert not np.allclose(model.policy.state_dict()["action_net.bias"].numpy(),
                           source.model.policy.state_dict()["action_net.bias"].numpy())  # rescaled, not copied
    vec.close()


def test_a_warm_start_with_a_clock_rate_action_acts_like_its_source_with_the_clock_at_its_rate():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from exo2d.env import observation_names
    from exo2d.train import make_vec_env, warm_start

    config = get_preset("walk").env_config(clock_rate_action=0.5)
    vec = VecNormalize(make_vec_env(config, TINY, seed=0))
    model = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0)
    warm_start(model, vec, "walk", list(observation_names(config)), config)
    source = load_policy("walk")
    obs, _ = source.make_env().reset(seed=0)
    action, _ = model.predict(vec.normalize_obs(obs.astype(np.float32)), deterministic=True)
    assert action.shape == (7,) and action[6] == 0.0  # the clock at its own rate
    assert np.allclose(action[:6], source(obs), atol=1e-5)
    vec.close()


def test_a_warm_start_with_its_own_exploration_noise_keeps_the_sources_actions():
    """PPOConfig.warm_start_std: the Gaussian's spread replaced, its mean (the deterministic action) kept."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from exo2d.env import observation_names
    from exo2d.train import make_vec_env, warm_start

    config = get_preset("walk").env_config()
    vec = VecNormalize(make_vec_env(config, TINY, seed=0))
    model = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": [64, 64]}, device="cpu", seed=0)
    warm_start(model, vec, "walk", list(observation_names(config)), config, std=0.1)
    source = load_policy("walk")
    obs, _ = source.make_env().reset(seed=0)
    with torch.no_grad():
        distribution = model.policy.get_distribution(torch.as_tensor(vec.normalize_obs(obs)[None])).distribution
    assert np.allclose(distribution.stddev.numpy(), 0.1)
    assert not np.allclose(source.model.policy.log_std.detach().numpy(), np.log(0.1))  # a change, not the same
    assert np.allclose(np.clip(distribution.mean.numpy()[0], -1, 1), source(obs), atol=1e-5)
    vec.close()


def test_a_warm_start_into_a_wider_network_acts_like_its_source_and_a_deeper_or_narrower_one_is_refused():
    """net_arch (128, 96) from walk's (64, 64): the added units start with no say in any action or value."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from exo2d.env import observation_names
    from exo2d.train import make_vec_env, warm_start

    config = get_preset("har-walk").env_config(clock_rate_action=0.5)
    names = list(observation_names(config))
    vec = VecNormalize(make_vec_env(config, TINY, seed=0))
    model = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": [128, 96]}, device="cpu", seed=0)
    warm_start(model, vec, "walk", names, config)
    source = load_policy("walk")
    env = source.make_env()
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        full = np.concatenate([obs, np.eye(5)[seed]]).astype(np.float32)
        action, _ = model.predict(vec.normalize_obs(full), deterministic=True)
        assert np.allclose(action[:6], source(obs), atol=1e-5) and action[6] == 0.0
        with torch.no_grad():
            value = model.policy.predict_values(torch.as_tensor(vec.normalize_obs(full)[None])).item()
            their = source.model.policy.predict_values(torch.as_tensor(source.normalizer.normalize_obs(obs)[None]))
        assert value == pytest.approx(their.item(), abs=1e-4)
    hidden = model.policy.state_dict()["mlp_extractor.policy_net.0.weight"]
    assert hidden.shape == (128, len(names)) and hidden[64:].abs().sum() > 0  # the added units start at random
    for arch, says in (([64, 64, 64], "a deeper net_arch"), ([32, 64], "a narrower net_arch")):
        other = PPO("MlpPolicy", vec, policy_kwargs={"net_arch": arch}, device="cpu", seed=0)
        with pytest.raises(Exo2DError, match=says):
            warm_start(other, vec, "walk", names, config)
    vec.close()


def test_a_policy_with_a_clock_rate_action_trains_loads_and_is_refused_by_a_six_action_env(tmp_path):
    folder = tmp_path / "clock"
    train(tiny("walk", clock_rate_action=0.5), folder, steps=512, seed=0, progress_bar=False, gif_seconds=0.5,
          checkpoints=1)
    policy = load_policy(folder)
    env = policy.make_env()
    obs, _ = env.reset(seed=0)
    assert env.action_space.shape == (7,) and policy(obs).shape == (7,)
    env.step(policy(obs))
    with pytest.raises(Exo2DError, match="takes 7 actions and the env 6"):
        load_policy(folder, env_config=get_preset("walk").env_config())


def test_a_warm_start_from_a_policy_that_saw_more_is_refused(tmp_path):
    # the walk policy's observation has a gait clock, which the case-report env does not
    with pytest.raises(Exo2DError, match="cannot start from this policy.*clock_sin"):
        train(tiny(), tmp_path / "x", steps=512, seed=0, progress_bar=False, init_from="walk")


def test_training_another_body_saves_it_with_the_moved_reward_targets(tmp_path):
    from exo2d.body import BodyConfig

    small = BodyConfig.for_person(1.45, 45)
    folder = tmp_path / "small"
    result = run_cli("train", "--preset", "case-report", "--steps", "512", "--n-envs", "2", "--height", "1.45",
                     "--mass", "45", "--out", str(folder), "--no-progress")
    assert result.returncode == 0, result.stderr
    policy = load_policy(folder)
    assert policy.env_config.body == small
    assert policy.env_config.reward.foot_target == pytest.approx(-(small.thigh_length + small.shank_length))
    assert policy.env_config.reward.knee_target == pytest.approx(-small.thigh_length)


run_cli = exo2d_cli  # the command in this process (tests/helpers.py)


def test_fewer_envs_than_the_preset_shrink_its_minibatch_to_the_rollout(tmp_path):
    result = train("quick", tmp_path / "q", steps=512, n_envs=1, seed=0, progress_bar=False, gif_seconds=0.5,
                   checkpoints=1)
    ppo = json.loads((result.folder / "preset.json").read_text())["ppo"]
    assert (ppo["n_envs"], ppo["n_steps"], ppo["batch_size"]) == (1, 512, 512)  # walk's minibatch is 1,024
    assert result.steps == 512


def test_checkpoints_fall_between_rollouts_never_twice_in_one(tmp_path):
    """Asked for 10 checkpoints of a 2-rollout run: one per rollout, each after its update (not 10 copies)."""
    result = train(tiny(), tmp_path / "run", steps=1000, progress_bar=False, gif_seconds=0.2, checkpoints=10)
    assert result.steps == 1024  # whole rollouts of 2 x 256
    assert [c["steps"] for c in result.checkpoints] == [512, 1024]
    first = load_policy(tmp_path / "run" / "checkpoints" / "steps_000000512")
    last = load_policy(tmp_path / "run")
    assert any(not np.array_equal(a.detach().numpy(), b.detach().numpy())
               for a, b in zip(first.model.policy.parameters(), last.model.policy.parameters()))


def test_a_gait_schedule_moves_the_reference_and_each_checkpoint_saves_its_own(tmp_path):
    import dataclasses

    from exo2d.presets import GaitSchedule

    schedule = GaitSchedule(start_steps=512, end_steps=1536, target=(("swing_knee_peak", 0.25),))
    preset = dataclasses.replace(tiny("walk"), gait_schedule=schedule)
    folder = tmp_path / "walk"
    train(preset, folder, steps=1536, seed=0, progress_bar=False, gif_seconds=0.2, checkpoints=2)
    # the reference each model was last trained on: rollouts from 512 to 1024 steps at the start, then half way
    checkpoint = load_policy(folder / "checkpoints" / "steps_000001024")
    assert checkpoint.env_config.gait.swing_knee_peak == pytest.approx(0.35)
    assert load_policy(folder).env_config.gait.swing_knee_peak == pytest.approx(0.30)
    train(preset, folder, steps=2048, resume=True, progress_bar=False, gif_seconds=0.2, checkpoints=2)
    policy = load_policy(folder)  # resumed: the schedule went on from where it was, to its end
    assert policy.env_config.gait.swing_knee_peak == pytest.approx(0.25)
    assert policy.make_env().config.gait.swing_knee_peak == pytest.approx(0.25)
    assert policy.info["gait_schedule"]["start"]["swing_knee_peak"] == pytest.approx(0.35)


def test_a_gait_schedule_is_checked():
    from exo2d.presets import GaitSchedule

    with pytest.raises(Exo2DError, match="end_steps .* must be after start_steps"):
        GaitSchedule(start_steps=10, end_steps=10, target=())
    with pytest.raises(Exo2DError, match="'clock_hz' is not a GaitConfig field it can move"):
        GaitSchedule(start_steps=0, end_steps=10, target=(("clock_hz", 1.0),))


@pytest.mark.parametrize("seconds", [0, -1.0, float("nan"), "6"])
def test_a_bad_gif_length_is_refused_before_anything_is_written(tmp_path, seconds):
    with pytest.raises(Exo2DError, match=r"gif_seconds .* must be a number of seconds > 0 and <= 3600, got"):
        train(tiny(), tmp_path / "run", steps=512, progress_bar=False, gif_seconds=seconds)
    assert not (tmp_path / "run").exists()


def test_training_envs_pass_on_only_what_training_reads():
    """SB3 deep-copies every info of every step: the training envs keep the episode record's keys only, and
    the episode record (VecMonitor) still has its distance and fall."""
    import dataclasses

    from exo2d.train import TRAINING_INFO, make_vec_env

    config = dataclasses.replace(get_preset("case-report").env_config(), max_episode_seconds=1.0)
    vec = make_vec_env(config, TINY, seed=0)
    vec.reset()
    ended = None
    for _ in range(400):
        _, _, dones, infos = vec.step(np.zeros((TINY.n_envs, 6), dtype=np.float32))
        for done, info in zip(dones, infos):
            extra = {"TimeLimit.truncated", "terminal_observation", "episode"}
            assert set(info) <= set(TRAINING_INFO) | extra
            assert set(TRAINING_INFO) <= set(info)
            if done:
                ended = info
        if ended:
            break
    assert ended is not None, "no 1 s episode ended in 400 steps"
    assert {"distance", "fell", "r", "l"} <= set(ended["episode"])
    vec.close()


def test_training_freezes_the_garbage_collector_only_while_it_runs(tmp_path, monkeypatch):
    """gc.freeze keeps the libraries' objects out of the cyclic collector during learn; after it, nothing is left
    frozen, and a caller's own freeze is left alone."""
    import gc

    from stable_baselines3 import PPO

    seen = []
    learn = PPO.learn

    def spying_learn(self, *args, **kwargs):
        seen.append(gc.get_freeze_count())
        return learn(self, *args, **kwargs)

    monkeypatch.setattr(PPO, "learn", spying_learn)
    train(tiny(), tmp_path / "a", steps=512, progress_bar=False, gif_seconds=0.2, checkpoints=1)
    assert seen[0] > 0 and gc.get_freeze_count() == 0
    gc.freeze()
    try:
        train(tiny(), tmp_path / "b", steps=512, progress_bar=False, gif_seconds=0.2, checkpoints=1)
        assert gc.get_freeze_count() > 0  # still the caller's (its count falls only as frozen objects die)
    finally:
        gc.unfreeze()


def test_critic_warmup_holds_the_policy_while_the_value_network_learns_then_lets_both_learn(tmp_path):
    """PPOConfig.critic_warmup_steps: real PPO from the bundled walk; the policy is the source's to the bit through
    the warm-up (its noise too), the critic is not, and after it the policy moves."""
    import dataclasses

    import torch

    rollout = TINY.n_envs * TINY.n_steps
    walk = get_preset("walk")
    preset = dataclasses.replace(tiny("walk"), init_from="walk",
                                 ppo=dataclasses.replace(TINY, critic_warmup_steps=2 * rollout))
    folder = tmp_path / "warm"
    train(preset, folder, steps=2 * rollout, seed=0, progress_bar=False, gif_seconds=1.0, checkpoints=1)
    source, held = load_policy("walk").model.policy.state_dict(), load_policy(folder).model.policy.state_dict()
    actor = [k for k in source if k.startswith(("mlp_extractor.policy_net", "action_net")) or k == "log_std"]
    critic = [k for k in source if k.startswith(("mlp_extractor.value_net", "value_net"))]
    assert actor and critic and walk.env == preset.env
    assert all(torch.equal(source[k], held[k]) for k in actor)
    assert not all(torch.equal(source[k], held[k]) for k in critic)
    train(preset, folder, steps=3 * rollout, progress_bar=False, gif_seconds=1.0, resume=True, checkpoints=1)
    moved = load_policy(folder).model.policy.state_dict()
    assert not all(torch.equal(held[k], moved[k]) for k in actor)  # the warm-up is over: the policy learns too


def test_held_observation_statistics_stay_the_sources_through_training_and_a_resume(tmp_path):
    """PPOConfig.hold_obs_statistics: the saved statistics are the warm start's to the bit; without it they move."""
    import dataclasses

    rollout = TINY.n_envs * TINY.n_steps
    source = load_policy("walk").normalizer.obs_rms
    for hold in (True, False):
        preset = dataclasses.replace(tiny("walk"), init_from="walk",
                                     ppo=dataclasses.replace(TINY, hold_obs_statistics=hold))
        folder = tmp_path / f"hold-{hold}"
        train(preset, folder, steps=rollout, seed=0, progress_bar=False, gif_seconds=1.0, checkpoints=1)
        train(preset, folder, steps=2 * rollout, progress_bar=False, gif_seconds=1.0, resume=True, checkpoints=1)
        saved = load_policy(folder).normalizer.obs_rms
        same = np.array_equal(saved.mean, source.mean) and np.array_equal(saved.var, source.var)
        assert same == hold and (saved.count == source.count) == hold
