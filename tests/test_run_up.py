"""Run-up starts with real components: the bundled har-walk walking real Pymunk physics in, real PPO training."""

import dataclasses

import numpy as np
import pytest

from exo2d.activity import ActivityConfig
from exo2d.env import MEMORY_ENTRIES, Exo2DEnv
from exo2d.errors import Exo2DError
from exo2d.policies import load_policy
from exo2d.presets import PPOConfig, Preset, env_config_from_dict, get_preset
from exo2d.run_up import RunUp, adapted_lead, load_lead, load_legs, run_up_env
from exo2d.train import make_vec_env, train


@pytest.fixture(scope="module")
def stairs_config():
    """har-walk's env, every episode on stairs up, walked in by the bundled har-walk."""
    values = load_policy("har-walk").info["env"]
    config = env_config_from_dict(values)
    activity = dataclasses.replace(config.activity, choices=("stairs_up",), run_up_policy="har-walk",
                                   run_up_s=(1.0, 2.0))
    assert activity.activity == "random"  # as training has it: a draw from the choices, here always stairs up
    return dataclasses.replace(config, activity=activity, max_episode_seconds=6.0)


def test_the_lead_walks_the_episode_in_then_the_stairs_begin_ahead(stairs_config):
    env = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), stairs_config.activity.run_up_s)
    base = env.unwrapped
    times, distances = [], []
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        times.append(base.time)
        distances.append(base.distance)
        assert base.activity == "stairs_up" and base.course.kind == "stairs_up"
        names = list(base.observation_names)
        assert obs[names.index("activity_stairs_up")] == 1.0 and obs[names.index("activity_walk")] == 0.0
        front = max(leg[2][0] for leg in base.joint_positions())
        first_stair = base.course.sections[-1].x0
        assert front < first_stair <= front + stairs_config.activity.terrain_lead_m + 0.05
        rise = base.course.height_at(first_stair + 0.01) - base.course.height_at(front)
        assert rise == pytest.approx(base.stair_rise_m)
    assert all(1.0 <= t <= 2.0 + 1e-9 for t in times) and len(set(times)) > 1  # drawn, within run_up_s
    assert min(d / t for d, t in zip(distances, times)) > 0.5  # it arrives walking, not from rest
    again, _ = env.reset(seed=0)
    first, _ = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 2.0)).reset(seed=0)
    np.testing.assert_array_equal(again, first)  # the same seed, the same start
    _, reward, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert np.isfinite(reward) and base.time > times[0]


def test_with_a_label_delay_the_policy_is_told_walk_until_the_delay_is_over(stairs_config):
    env = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 1.0), label_delay_s=(0.5, 0.5))
    base = env.unwrapped
    walk = list(base.observation_names).index("activity_walk")
    obs, _ = env.reset(seed=0)
    assert (base.activity, base.label, obs[walk]) == ("stairs_up", "walk", 1.0)  # the stairs are there, untold
    told = []
    for _ in range(int(0.7 * stairs_config.control_hz)):
        obs, _, terminated, _, _ = env.step(np.zeros(env.action_space.shape))
        told.append((round(base.time - env.run_up_s, 2), base.label, obs[walk]))
        if terminated:
            break
    first = next(t for t, label, _ in told if label == "stairs_up")
    assert first == pytest.approx(0.5, abs=0.02)
    assert all(shown == (1.0 if label == "walk" else 0.0) for _, label, shown in told)  # the observation says so
    obs, _ = env.reset(seed=1)
    assert base.label == "walk" and base.course.kind == "stairs_up"  # every episode again


def test_with_a_walk_on_the_lead_walks_into_the_stairs_untold_before_the_handover(stairs_config):
    """The late label spent by the walk: the lead goes on, told "walk", on the stairs' ground; then the handover."""
    at_change = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 1.0))
    walked_on = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 1.0), walk_on_s=(0.4, 0.4))
    period = 1.0 / stairs_config.control_hz
    for seed in range(2):
        at_change.reset(seed=seed)
        obs, _ = walked_on.reset(seed=seed)
        base, before = walked_on.unwrapped, at_change.unwrapped
        assert base.course.sections[-1].x0 == pytest.approx(before.course.sections[-1].x0)  # laid at the change
        assert walked_on.run_up_s == pytest.approx(at_change.run_up_s + 0.4, abs=period + 1e-9)
        assert walked_on.run_up_m > at_change.run_up_m + 0.1  # the lead walked on after the change
        assert (base.activity, base.label) == ("stairs_up", "stairs_up")  # told at the handover
        assert obs[list(base.observation_names).index("activity_stairs_up")] == 1.0
    both = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 1.0), walk_on_s=(0.4, 0.4),
                 label_delay_s=(0.2, 0.2))
    both.reset(seed=0)
    assert both.unwrapped.label == "walk"  # and with a label delay still untold after the handover
    config = dataclasses.replace(stairs_config, activity=dataclasses.replace(stairs_config.activity,
                                                                             run_up_walk_on_s=(0.4, 0.4)))
    assert run_up_env(Exo2DEnv(config=config), config).walk_on_s == (0.4, 0.4)  # asked for by the config
    with pytest.raises(Exo2DError, match="walk_on_s"):
        RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 1.0), walk_on_s=(0.5, 0.2))
    with pytest.raises(ValueError, match="run_up_walk_on_s"):
        ActivityConfig(activity="stairs_up", run_up_policy="har-walk", run_up_walk_on_s=(0.5, 0.2))


def test_a_share_of_the_episodes_starts_at_rest(stairs_config):
    env = RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config), (1.0, 2.0), share=0.5)
    base = env.unwrapped
    starts = []
    for seed in range(12):
        env.reset(seed=seed)
        starts.append(base.time)
        assert base.activity == "stairs_up" and base.label == "stairs_up"
    at_rest = [t for t in starts if t == 0.0]
    assert 0 < len(at_rest) < len(starts) and all(1.0 <= t <= 2.0 + 1e-9 for t in starts if t > 0)
    assert env.reset(seed=3)[0].tolist() == RunUp(Exo2DEnv(config=stairs_config), load_lead(stairs_config),
                                                  (1.0, 2.0), share=0.5).reset(seed=3)[0].tolist()


@pytest.mark.slow  # trains PPO
def test_training_walks_every_episode_in_and_evaluation_starts_at_rest(stairs_config, tmp_path):
    from exo2d.presets import env_config_to_dict

    ppo = PPOConfig(n_envs=2, n_steps=64, batch_size=64, n_epochs=1)
    vec = make_vec_env(stairs_config, ppo, seed=0)
    vec.reset()
    assert all(e.unwrapped.activity == "stairs_up" and e.unwrapped.time >= 1.0 for e in vec.venv.envs)
    vec.close()
    assert stairs_config.for_evaluation().activity.run_up_policy is None
    preset = Preset(name="har-walk", description="stairs, walked in", env=env_config_to_dict(stairs_config), ppo=ppo,
                    total_timesteps=128, checkpoints=1, changes=get_preset("har-walk").changes)
    result = train(preset, tmp_path / "run", steps=128, seed=0, progress_bar=False, gif_seconds=0.5, checkpoints=1)
    trained = load_policy(result.folder)
    assert trained.env_config.activity.run_up_policy == "har-walk"  # saved with it, for --resume


def test_a_run_up_is_refused_where_it_cannot_work(stairs_config):
    with pytest.raises(Exo2DError, match="run_up_policy.*ActivityConfig.activity"):
        ActivityConfig(run_up_policy="har-walk")
    for bad in (3.0, "", True):
        with pytest.raises(Exo2DError, match=r"ActivityConfig.run_up_policy must be None or a policy"):
            ActivityConfig(activity="walk", run_up_policy=bad)
    with pytest.raises(ValueError, match="run_up_s"):
        ActivityConfig(activity="stairs_up", run_up_policy="har-walk", run_up_s=(3.0, 1.0))
    with pytest.raises(Exo2DError, match="must end before"):
        RunUp(Exo2DEnv(config=stairs_config), lambda obs: obs, (1.0, 7.0))
    other_body = dataclasses.replace(stairs_config, body=dataclasses.replace(stairs_config.body, max_knee_torque=
                                                                                stairs_config.body.max_knee_torque + 1))
    with pytest.raises(Exo2DError, match="run-up policy.*another body"):
        load_lead(other_body)


def test_legs_after_the_walk_start_the_episode_on_the_landing_after_a_climb(stairs_config):
    activity = dataclasses.replace(stairs_config.activity, choices=("walk",),
                                   run_up_legs=(("stairs_up", "har-walk", (2.0, 2.5)),))
    config = dataclasses.replace(stairs_config, activity=activity, max_episode_seconds=8.0)
    env = RunUp(Exo2DEnv(config=config), load_lead(config), config.activity.run_up_s, legs=load_legs(config),
                label_delay_s=(0.3, 0.3))
    base = env.unwrapped
    for seed in range(3):
        env.reset(seed=seed)
        assert 3.0 <= base.time <= 4.5 + 1e-9
        assert (base.activity, base.label) == ("walk", "stairs_up")  # the late label still says the climb
        kinds = [section.kind for section in base.course.sections]
        assert kinds == ["flat", "stairs_up", "flat"]
        landing = base.course.sections[-1]
        assert landing.y0 >= 2 * base.stair_rise_m - 1e-9  # climbed at least two stairs to a level landing
        assert base.course.height_at(landing.x0 + 1.0) == pytest.approx(landing.y0)
    (name, climber, seconds), = load_legs(stairs_config, [("stairs_up", "har-walk", (1.0, 1.0))])  # given, not set
    assert (name, seconds, climber.folder) == ("stairs_up", (1.0, 1.0), load_lead(stairs_config, "har-walk").folder)
    with pytest.raises(Exo2DError, match="unknown activity 'stairs'"):
        RunUp(Exo2DEnv(config=config), load_lead(config), (1.0, 2.0), legs=(("stairs", load_lead(config), (1, 2)),))
    with pytest.raises(Exo2DError, match=r"its legs included\) must end before the episode's 8.0 s"):
        RunUp(Exo2DEnv(config=config), load_lead(config), (1.0, 2.0), legs=(("stairs_up", load_lead(config), (1, 6)),))


@pytest.mark.parametrize("legs, match", [
    ((("stairs_up", "har-walk"),), r"each leg is \(activity, policy, \(low, high\) seconds\), got"),
    ((("stairs", "har-walk", (1, 2)),), "unknown activity 'stairs'"),
    ((("stairs_up", "", (1, 2)),), "the policy of a leg must be a bundled name or a training folder, got ''"),
    ((("stairs_up", "har-walk", (2, 1)),), r"a leg.s seconds must be \(low, high\) with 0 < low <= high <= 60, got \(2.0, 1.0\)"),
    ((("stairs_up", "har-walk", (1, float("nan"))),), "a leg.s seconds must be .* got"),
])
def test_a_bad_leg_is_refused_naming_it(legs, match):
    with pytest.raises(Exo2DError, match=r"ActivityConfig.run_up_legs: " + match):
        ActivityConfig(activity="walk", run_up_policy="har-walk", run_up_legs=legs)
    with pytest.raises(Exo2DError, match="run_up_legs follow the walking run-up: set ActivityConfig.run_up_policy"):
        ActivityConfig(activity="walk", run_up_legs=(("stairs_up", "har-walk", (1, 2)),))


def test_an_adapted_lead_acts_as_in_its_own_env_with_a_scan_a_longer_memory_and_wider_actions():
    own = load_policy("har-walk").env_config
    wider = dataclasses.replace(own, terrain_scan_m=(0.2, 0.4), memory_steps=(1, 2, 4), residual_range_rad=0.5)
    lead, policy = adapted_lead("har-walk", wider), load_policy("har-walk")
    assert lead.folder == policy.folder
    env_own, env_wider = Exo2DEnv(config=own), Exo2DEnv(config=wider)
    obs_own, _ = env_own.reset(seed=3)
    obs_wider, _ = env_wider.reset(seed=3)
    assert len(obs_wider) == len(obs_own) + 2 + 3 * len(MEMORY_ENTRIES)
    for _ in range(20):
        asked, adapted = np.clip(policy(obs_own), -1, 1), lead(obs_wider)
        # the same joint offsets in radians: half the action in an env of twice the range
        np.testing.assert_allclose(adapted * wider.residual_range_rad, asked * own.residual_range_rad, atol=1e-6)
        obs_own, *_ = env_own.step(asked)
        obs_wider, *_ = env_wider.step(adapted)
    same = adapted_lead("har-walk", own)
    assert same.index is None and same.scale is None  # in its own env it is the policy itself


def test_a_lead_is_refused_where_its_actions_or_readings_cannot_be_carried_over():
    own = load_policy("har-walk").env_config
    with pytest.raises(Exo2DError, match=r"residual_range_rad this env cannot rescale to: 0.25 there, 0.1 here"):
        adapted_lead("har-walk", dataclasses.replace(own, residual_range_rad=0.1))
    with pytest.raises(Exo2DError, match="reads 'activity_walk', which this env's observation has not"):
        adapted_lead("har-walk", dataclasses.replace(own, activity=ActivityConfig()))
    with pytest.raises(Exo2DError, match="another servo_gain than this env"):
        adapted_lead("har-walk", dataclasses.replace(own, servo_gain=5.0))
    # the gait's reward weights change what a policy learnt, not what its actions do: they may differ
    for change in ({"foothold_weight": 50.0}, {"slip_weight": 5.0}):
        adapted_lead("har-walk", dataclasses.replace(own, gait=dataclasses.replace(own.gait, **change)))
    with pytest.raises(Exo2DError, match="another gait than this env"):  # its reference gait may not
        adapted_lead("har-walk", dataclasses.replace(own, gait=dataclasses.replace(own.gait, clock_hz=1.2)))
