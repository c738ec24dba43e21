"""Distillation with real components: a real PPO start policy, the bundled expert, real Pymunk rollouts, real files."""

import dataclasses
import json
import os
import signal
import threading
from pathlib import Path

import numpy as np
import pytest
import torch

from exo2d.distill import DistillConfig, _activities, distill
from exo2d.env import Exo2DEnv
from exo2d.errors import Exo2DError
from exo2d.policies import load_policy
from exo2d.presets import PPOConfig, Preset, env_config_from_dict, get_preset
from exo2d.train import train

pytestmark = pytest.mark.slow  # each test trains PPO or runs a distillation


@pytest.fixture(scope="module")
def setting(tmp_path_factory):
    """The bundled har-walk as the expert of every activity, its env, and a barely trained start policy."""
    expert = load_policy("har-walk")
    env_config = env_config_from_dict(expert.info["env"])
    start = tmp_path_factory.mktemp("start") / "run"
    preset = Preset(name="har-walk", description="a start that has not learned to walk", env=expert.info["env"],
                    ppo=PPOConfig(n_envs=2, n_steps=256, batch_size=256, n_epochs=1), total_timesteps=512,
                    checkpoints=1, changes=get_preset("har-walk").changes)
    train(preset, start, steps=512, seed=0, progress_bar=False, gif_seconds=0.5, checkpoints=1)
    experts = {name: "har-walk" for name in env_config.activity.choices}
    return expert, env_config, start, experts


def _mean(policy, observations):
    with torch.no_grad():
        return policy.model.policy.get_distribution(torch.as_tensor(
            policy.normalizer.normalize_obs(observations))).distribution.mean.numpy()


def _observations(env_config, seed, steps=300):
    """Observations of the expert walking (not the data the student was fitted on)."""
    expert = load_policy("har-walk")
    env = Exo2DEnv(config=env_config.for_evaluation())
    obs, _ = env.reset(seed=seed)
    seen = []
    for _ in range(steps):
        seen.append(np.asarray(obs, dtype=np.float32))
        obs, _, terminated, truncated, _ = env.step(expert(obs))
        if terminated or truncated:
            obs, _ = env.reset()
    return np.asarray(seen)


def test_the_student_learns_to_act_as_its_expert_and_is_written_as_a_training_folder(setting, tmp_path):
    expert, env_config, start, experts = setting
    lines = []
    config = DistillConfig(iterations=2, steps_per_iteration=600, epochs=40, batch_size=128, learning_rate=1e-3, seed=3)
    result = distill(experts, env_config, tmp_path / "student", start_from=start, config=config,
                     progress=lines.append)
    assert not result.interrupted and [r["acting"] for r in result.iterations] == ["experts", "student"]
    assert len(lines) == 2 and "1/2" in lines[0] and "loss" in lines[1]
    assert result.iterations[1]["samples"] == 1200
    student = load_policy(tmp_path / "student")  # what evaluate, compare and render read
    before = load_policy(start)
    held_out = _observations(env_config, seed=12345)
    wanted = np.clip(_mean(expert, held_out), -1, 1)
    error_before = float(np.mean((np.clip(_mean(before, held_out), -1, 1) - wanted) ** 2))
    error_after = float(np.mean((np.clip(_mean(student, held_out), -1, 1) - wanted) ** 2))
    assert error_after < 0.3 * error_before, (error_before, error_after)
    info = json.loads((tmp_path / "student" / "preset.json").read_text())
    assert info["distillation"]["experts"] == experts and info["distillation"]["config"]["seed"] == 3
    assert info["env"] == json.loads((tmp_path / "student" / "preset.json").read_text())["env"]
    assert env_config_from_dict(info["env"]) == env_config
    with pytest.raises(Exo2DError, match="distilled policy, not a PPO run to resume"):
        train("har-walk", tmp_path / "student", steps=1024, resume=True, progress_bar=False)
    # the same seed, the same student, whatever threads torch was left with (it runs on one, as train does)
    assert info["distillation"]["torch_threads"] == 1
    torch.set_num_threads(2)
    again = distill(experts, env_config, tmp_path / "again", start_from=start, config=config)
    assert torch.get_num_threads() == 1
    assert again.iterations[1]["loss"] == result.iterations[1]["loss"]
    same = load_policy(tmp_path / "again").model.policy.state_dict()
    for name, value in student.model.policy.state_dict().items():
        assert torch.equal(value, same[name]), name


def test_sigterm_stops_it_and_writes_the_student_so_far(setting, tmp_path):
    _, env_config, start, experts = setting
    timer = threading.Timer(4.0, os.kill, (os.getpid(), signal.SIGTERM))
    timer.start()
    try:
        result = distill(experts, env_config, tmp_path / "student", start_from=start,
                         config=DistillConfig(iterations=1000, steps_per_iteration=300, epochs=1))
    finally:
        timer.cancel()
    assert result.interrupted and 0 < len(result.iterations) < 1000
    info = json.loads((tmp_path / "student" / "preset.json").read_text())
    assert info["distillation"]["interrupted"] is True
    load_policy(tmp_path / "student")
    # and it goes on from there
    more = distill(experts, env_config, tmp_path / "more", start_from=tmp_path / "student",
                   config=DistillConfig(iterations=1, steps_per_iteration=100, epochs=1))
    assert not more.interrupted


def test_it_refuses_experts_that_do_not_fit_the_students_env_before_any_work(setting, tmp_path):
    _, env_config, start, experts = setting
    out = tmp_path / "student"
    with pytest.raises(Exo2DError, match="asks for stairs_down, and there is no expert"):
        distill({k: v for k, v in experts.items() if k != "stairs_down"}, env_config, out, start_from=start)
    with pytest.raises(Exo2DError, match="no activity 'stairs'"):
        distill({**experts, "stairs": "har-walk"}, env_config, out, start_from=start)
    with pytest.raises(Exo2DError, match="another observation layout|observation entries"):
        distill({**experts, "slope": "terrains"}, env_config, out, start_from=start)  # no activity one-hot
    moded = dataclasses.replace(env_config, activity=dataclasses.replace(
        env_config.activity, gaits=(("stairs_up", (("hip_swing_deg", 10.0),)),)))
    with pytest.raises(Exo2DError, match="stairs_up expert .* another stairs_up mode"):
        distill(experts, moded, out, start_from=start)
    stronger = dataclasses.replace(env_config, body=dataclasses.replace(env_config.body, max_ankle_torque=99.0))
    with pytest.raises(Exo2DError, match="another body"):
        distill(experts, stronger, out, start_from=start)
    with pytest.raises(Exo2DError, match="steps_per_iteration"):
        DistillConfig(steps_per_iteration=0)
    assert not out.exists()  # nothing was written


def test_the_mixed_env_has_every_activity_the_stairs_experts_modes_and_the_terrain_ranges(tmp_path):
    from exo2d.distill import mixed_env

    experts = {"walk": "har-walk", "stairs_up": "har-walk", "stairs_down": "har-walk", "slope": "har-walk"}
    env_config = mixed_env(experts, rise_range_m=(0.13, 0.17), slope_deg=8.0)
    walk = env_config_from_dict(load_policy("har-walk").info["env"])
    assert env_config.activity.choices == ("walk", "stairs_up", "stairs_down", "slope")
    assert env_config.activity.period_s == 0.0 and env_config.activity.gaits == walk.activity.gaits
    terrain = env_config.terrain
    assert (terrain.step_rise_range_m, terrain.step_rise_increment_m, terrain.step_run_m) == ((0.13, 0.17), None, 0.3)
    assert terrain.slope_range_deg == (-8.0, 8.0)
    assert dataclasses.replace(env_config, activity=walk.activity, terrain=walk.terrain) == walk  # the rest: walk's
    with pytest.raises(Exo2DError, match="no expert for slope"):
        mixed_env({k: v for k, v in experts.items() if k != "slope"})
    config = mixed_env(experts, rise_range_m=(0.01, 0.02), slope_deg=3.0, period_s=2.0).for_evaluation()
    changing, walker = Exo2DEnv(config=config), load_policy("har-walk", env_config=config)
    obs, _ = changing.reset(seed=0)
    seen = [changing.activity]
    for _ in range(int(4.5 * config.control_hz)):
        obs, _, terminated, truncated, _ = changing.step(walker(obs))
        seen.append(changing.activity)
        if terminated or truncated:
            break
    changes = [round(k / config.control_hz, 1) for k in range(1, len(seen)) if seen[k] != seen[k - 1]]
    assert changes and changes == [2.0, 4.0][:len(changes)], changes  # a new activity every 2 s
    assert len(changing.course.sections) >= 2  # with its ground (walk -> slope, say, lays one)
    with pytest.raises(Exo2DError, match="period_s"):
        mixed_env(experts, period_s=-1.0)
    assert mixed_env(experts, mode_blend_s=0.2).activity.mode_blend_s == 0.2
    assert mixed_env(experts, period_s=6.0, change_label_delay_s=(0.3, 0.8)).activity.change_label_delay_s == (0.3, 0.8)
    walked_in = mixed_env(experts, walk_first_s=(0.5, 4.0), change_label_delay_s=(0.2, 0.9)).activity
    assert walked_in.walk_first_s == (0.5, 4.0) and walked_in.choices == ("stairs_up", "stairs_down", "slope")
    assert _activities(mixed_env(experts, walk_first_s=(0.5, 4.0)))[0] == "walk"  # its expert is asked for
    assert mixed_env(experts, walk_first_s=(0.5, 4.0), walk_first_share=0.5).activity.walk_first_share == 0.5
    with pytest.raises(ValueError, match="mode_blend_s"):
        mixed_env(experts, mode_blend_s=-1.0)


def test_a_walk_expert_trained_with_run_ups_gives_a_student_env_without_them(tmp_path):
    import shutil

    from exo2d.distill import mixed_env
    from exo2d.policies import PRESET_FILE

    walker = tmp_path / "walk-on-landings"
    shutil.copytree(load_policy("har-walk").folder, walker)
    preset = json.loads((walker / PRESET_FILE).read_text())
    env = preset.get("env", preset)
    env["activity"].update(run_up_policy="har-walk", run_up_legs=[["stairs_up", "har-walk", [2.0, 5.0]]])
    (walker / PRESET_FILE).write_text(json.dumps(preset))
    assert load_policy(str(walker)).env_config.activity.run_up_legs  # trained so
    experts = {"walk": str(walker), "stairs_up": "har-walk", "stairs_down": "har-walk", "slope": "har-walk"}
    student = mixed_env(experts)
    assert student.activity.run_up_policy is None and student.activity.run_up_legs == ()
    evaluation = load_policy(str(walker)).env_config.for_evaluation().activity
    assert evaluation.run_up_policy is None and evaluation.run_up_legs == ()


def test_an_expert_on_another_ankle_range_is_refused_or_brings_it_as_its_labels_ankle_stops(tmp_path):
    import shutil

    from exo2d.distill import blind_student_env, check_expert, mixed_env
    from exo2d.policies import PRESET_FILE

    descender = tmp_path / "wider-ankle"
    shutil.copytree(load_policy("har-walk").folder, descender)
    preset = json.loads((descender / PRESET_FILE).read_text())
    preset.get("env", preset)["body"]["ankle_range_deg"] = [-50.0, 30.0]
    (descender / PRESET_FILE).write_text(json.dumps(preset))
    experts = {"walk": "har-walk", "stairs_up": "har-walk", "stairs_down": str(descender), "slope": "har-walk"}
    plain = mixed_env(experts)
    assert plain.activity.ankle_ranges == () and plain.body.ankle_range_deg == (-50.0, 20.0)
    with pytest.raises(Exo2DError, match=r"stairs_down expert .* another body"):
        check_expert("stairs_down", load_policy(str(descender)), plain)
    moded = mixed_env(experts, ankle_modes=True)
    assert moded.activity.ankle_ranges == (("stairs_down", (-50.0, 30.0)),)
    assert moded.body == plain.body  # the body stays the walk expert's; the label moves the ankle's stops
    check_expert("stairs_down", load_policy(str(descender)), moded)
    with pytest.raises(Exo2DError, match=r"stairs_up expert .* another body"):  # its label keeps the body's stops
        check_expert("stairs_up", load_policy(str(descender)), moded)
    assert blind_student_env(moded).activity.ankle_ranges == ()  # nothing tells a blind student the label
    # a descender trained in the ankle-mode env itself (the body's 20 degrees, 30 while told stairs down) brings
    # the same mode, and is checked as the body its label leaves it
    in_mode = tmp_path / "in-mode"
    shutil.copytree(load_policy("har-walk").folder, in_mode)
    preset = json.loads((in_mode / PRESET_FILE).read_text())
    preset.get("env", preset)["activity"]["ankle_ranges"] = [["stairs_down", [-50.0, 30.0]]]
    (in_mode / PRESET_FILE).write_text(json.dumps(preset))
    also = mixed_env(dict(experts, stairs_down=str(in_mode)), ankle_modes=True)
    assert also.activity.ankle_ranges == moded.activity.ankle_ranges and also.body == plain.body
    check_expert("stairs_down", load_policy(str(in_mode)), also)
    with pytest.raises(Exo2DError, match=r"stairs_down expert .* another body"):  # not in the plain body
        check_expert("stairs_down", load_policy(str(in_mode)), plain)


KEPT = Path(__file__).resolve().parents[1] / "benchmarks" / "experts" / "seed1"


def test_a_student_not_told_the_label_learns_the_experts_joint_targets_from_the_gait_without_a_mode(tmp_path):
    import zipfile

    from stable_baselines3.common.save_util import json_to_data

    from exo2d.compare import load_controllers
    from exo2d.distill import blind_student_env, mixed_env
    from exo2d.env import observation_names

    experts = {"walk": str(KEPT / "slope"), "slope": str(KEPT / "slope"), "stairs_up": str(KEPT / "up-9"),
               "stairs_down": str(KEPT / "down-8-602k")}  # kept experts; the climber's mode moves knees 1.3 rad
    told = mixed_env(experts, mode_blend_s=0.2)
    told = dataclasses.replace(told, activity=dataclasses.replace(told.activity, choices=("stairs_up",)))
    config = DistillConfig(iterations=2, steps_per_iteration=600, epochs=40, batch_size=128, learning_rate=1e-3,
                           seed=3, told=False, blind_residual_range_rad=1.5)
    result = distill(experts, told, tmp_path / "rl", config=config)
    assert [r["acting"] for r in result.iterations] == ["experts", "student"]
    student = load_policy(tmp_path / "rl")
    names = student.info["observation_names"]
    assert not [name for name in names if name.startswith("activity_")]
    assert len(names) == len(observation_names(told)) - 5  # the five activities' one-hot
    assert student.env_config == blind_student_env(told, 1.5)
    assert (student.env_config.activity.gaits, student.env_config.activity.one_hot) == ((), False)
    assert student.env_config.residual_range_rad == 1.5
    assert "not told the activity" in student.info["description"]
    with zipfile.ZipFile(tmp_path / "rl" / "policy.zip") as archive:  # SB3's own record of the space fits it too
        data = json_to_data(archive.read("data").decode("utf-8"))
    assert data["observation_space"].shape == (len(names),) and data["num_timesteps"] == student.model.num_timesteps
    # Held out: the climber climbing in the told env, at the student's range; what the student should ask for is
    # the climber's joint targets from the gait without a mode.
    rollout = dataclasses.replace(told.for_evaluation(), terrain=told.terrain, residual_range_rad=1.5)
    climber = load_policy(experts["stairs_up"], env_config=told)
    env = Exo2DEnv(config=rollout)
    shown = [list(observation_names(rollout)).index(name) for name in names]
    obs, _ = env.reset(seed=12345)
    seen, wanted, offsets = [], [], []
    for _ in range(200):
        offset = np.asarray(env.mode_offset())
        action = np.clip(_mean(climber, obs[None])[0], -1, 1)
        seen.append(obs[shown])
        wanted.append((action[:6] * 0.25 + offset) / 1.5)
        offsets.append(offset / 1.5)
        obs, _, terminated, truncated, _ = env.step(np.concatenate([action[:6] * 0.25 / 1.5, action[6:]]))
        if terminated or truncated:
            obs, _ = env.reset()
    asked = np.clip(_mean(student, np.asarray(seen)), -1, 1)[:, :6]
    error = float(np.mean((asked - np.asarray(wanted)) ** 2))
    without_mode = float(np.mean(np.asarray(offsets) ** 2))  # a student that ignored the mode's offsets
    assert error < 0.3 * without_mode, (error, without_mode)
    # compare takes it as its rl, never as its har-rl
    assert [c.name for c in load_controllers(rl_model=str(tmp_path / "rl"))] == ["pd", "rl", "har-rl"]
    with pytest.raises(Exo2DError, match="trained with the activity"):
        load_controllers(har_rl_model=str(tmp_path / "rl"))


def test_a_student_not_told_the_label_is_refused_what_it_could_not_be_taught():
    from exo2d.distill import blind_student_env

    told = env_config_from_dict(load_policy(str(KEPT / "up-9")).info["env"])
    clocked = dataclasses.replace(told, activity=dataclasses.replace(
        told.activity, gaits=(("stairs_down", (("hip_swing_deg", 10.0), ("cadence", 0.6))),)))
    with pytest.raises(Exo2DError, match="stairs_down mode .* sets cadence"):
        blind_student_env(clocked)
    with pytest.raises(Exo2DError, match="servo_feedforward"):
        blind_student_env(dataclasses.replace(told, servo_feedforward=True))
    with pytest.raises(Exo2DError, match="blind_residual_range_rad .* told=False"):
        DistillConfig(blind_residual_range_rad=1.0)
    with pytest.raises(Exo2DError, match="blind_residual_range_rad"):
        DistillConfig(told=False, blind_residual_range_rad=-1.0)
    assert blind_student_env(told).residual_range_rad == told.residual_range_rad
