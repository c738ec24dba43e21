"""The env with real Pymunk physics: API, determinism, alternation, episode ends, bad input."""

import dataclasses
import math
import os
import signal
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pymunk
import pytest

import exo2d
from exo2d import chipmunk
from exo2d.body import Biped, BodyConfig
from exo2d.env import Exo2DEnv, observation_names
from exo2d.errors import Exo2DError
from exo2d.reward import GROUND_POS, hip_inclination_deg, reward_terms
from exo2d.shaping import GaitConfig

# Several tests step on past a fall on purpose (the same physics, compared step by step): the env's warning about
# that is what a user needs, not these tests (test_stepping_on_after_the_episode_ended_warns_once_per_episode).
pytestmark = pytest.mark.filterwarnings("ignore:Exo2DEnv.step\\(\\) after the episode ended")


def rollout(env, actions, seed):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        out.append(obs)
    return np.array(out)


def random_actions(n, seed=0):
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, 6)).astype(np.float32)


def test_registered_with_gymnasium():
    env = gym.make(exo2d.ENV_ID)
    assert isinstance(env.unwrapped, Exo2DEnv)
    assert env.action_space.shape == (6,)
    assert env.observation_space.shape == (34,) == (len(observation_names()),)
    env.close()


def test_gymnasium_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_env(gym.make(exo2d.ENV_ID, render_mode="rgb_array").unwrapped, skip_render_check=False)


def test_sb3_check_env_passes():
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(Exo2DEnv(), warn=True)


def test_reset_pose_matches_the_reward_frame():
    env = Exo2DEnv(reset_noise_rad=0.0)
    obs, info = env.reset(seed=0)
    p = env.joint_positions()
    assert p[:, 0, 1] == pytest.approx([0.0, 0.0], abs=2e-3)  # hips at standing height
    assert p[:, 1, 1] == pytest.approx([-0.4, -0.4], abs=2e-3)  # knees at k*
    assert p[:, 2, 1] == pytest.approx([GROUND_POS] * 2, abs=2e-3)  # ankles at f*
    assert p[1, 0, 0] - p[0, 0, 0] == pytest.approx(0.2)  # hips 0.2 m apart, left behind
    assert info["next_moving_leg"] == "left"
    names = env.observation_names
    assert obs[names.index("time_remaining")] == 1.0
    assert obs[names.index("next_drives_left")] == 1.0 and obs[names.index("next_drives_right")] == 0.0


def test_same_seed_same_actions_same_observations():
    actions = random_actions(90)
    a = rollout(Exo2DEnv(alternate_legs=False, fall_height=-10, fall_tilt_deg=179), actions, seed=3)
    b = rollout(Exo2DEnv(alternate_legs=False, fall_height=-10, fall_tilt_deg=179), actions, seed=3)
    np.testing.assert_array_equal(a, b)
    c = rollout(Exo2DEnv(alternate_legs=False, fall_height=-10, fall_tilt_deg=179), actions, seed=4)
    assert not np.array_equal(a[0], c[0])


def test_reset_clears_the_previous_episode():
    env = Exo2DEnv()
    first = rollout(env, random_actions(20), seed=5)
    rollout(env, random_actions(50, seed=1), seed=9)
    again = rollout(env, random_actions(20), seed=5)
    np.testing.assert_array_equal(first, again)


def test_only_the_moving_legs_torques_are_applied():
    env = Exo2DEnv()
    base = random_actions(6, seed=2)
    ref = rollout(env, base, seed=1)
    legs = []
    env.reset(seed=1)
    for a in base:
        legs.append(env.next_moving_leg)
        env.step(a)
    assert legs == ["left", "right"] * 3  # the paper's alternation, every step
    changed = base.copy()
    for k, leg in enumerate(legs):
        stance = slice(3, 6) if leg == "left" else slice(0, 3)
        changed[k, stance] = -changed[k, stance]
    np.testing.assert_array_equal(ref, rollout(env, changed, seed=1))
    # ...while changing the moving leg's action does change the next step.
    moved = base.copy()
    moved[0, 0:3] = -moved[0, 0:3]
    assert not np.array_equal(ref[1], rollout(env, moved, seed=1)[1])


def test_all_six_torques_apply_without_alternation():
    base = random_actions(1, seed=2)
    changed = base.copy()
    changed[0, 3:6] = -changed[0, 3:6]  # the right leg is the "stance" leg of step 0
    env = Exo2DEnv(alternate_legs=False)
    assert not np.array_equal(rollout(env, base, seed=1)[1], rollout(env, changed, seed=1)[1])
    obs, _ = env.reset(seed=1)
    names = env.observation_names
    assert obs[names.index("next_drives_left")] == obs[names.index("next_drives_right")] == 1.0


def test_info_reward_terms_are_the_reward_of_the_moving_leg():
    env = Exo2DEnv()
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        before = env.joint_positions()
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-0.3, 0.3, 6))
        m = ("left", "right").index(info["moving_leg"])
        p = env.joint_positions()
        expected = reward_terms(p[m, 0], p[m, 1], p[m, 2], before[m, 0, 0], p[0, 0], p[1, 0])
        assert info["reward_terms"] == pytest.approx(expected.as_dict())
        assert sum(info["reward_terms"].values()) == pytest.approx(reward)
        assert set(info) >= {"reward_terms", "moving_leg", "next_moving_leg", "distance", "fell"}
        if terminated or truncated:
            break


def test_keep_info_keeps_only_the_keys_asked_for_and_changes_nothing_else():
    from exo2d.presets import WALK
    from exo2d.train import TRAINING_INFO

    full, lean = Exo2DEnv(config=WALK.env_config()), Exo2DEnv(config=WALK.env_config())
    lean.keep_info(TRAINING_INFO)
    for env in (full, lean):
        env.reset(seed=3)
    for action in random_actions(60, seed=3):
        obs_f, reward_f, term_f, trunc_f, info_f = full.step(action)
        obs_l, reward_l, term_l, trunc_l, info_l = lean.step(action)
        assert np.array_equal(obs_f, obs_l) and reward_f == reward_l and (term_f, trunc_f) == (term_l, trunc_l)
        assert set(info_l) == set(TRAINING_INFO)
        assert all(info_l[key] == info_f[key] for key in TRAINING_INFO)
        if term_f or trunc_f:
            break
    lean.keep_info(("flight", "time"))
    assert set(lean.step(np.zeros(6, dtype=np.float32))[4]) == {"flight", "time"}
    lean.keep_info(None)
    assert set(lean.step(np.zeros(6, dtype=np.float32))[4]) == set(info_f)
    with pytest.raises(Exo2DError, match="'joint_angles' is not one of the info keys it can keep"):
        lean.keep_info(["distance", "joint_angles"])
    with pytest.raises(Exo2DError, match="a list of info keys, got the string 'distance'"):
        lean.keep_info("distance")


@pytest.mark.parametrize("rule", ["step", "timer", "touchdown"])
def test_zero_torque_stands_on_the_stance_springs_or_falls_cleanly(rule):
    env = Exo2DEnv(switch_rule=rule, max_episode_seconds=3.0)
    obs, _ = env.reset(seed=0)
    for _ in range(env.config.max_episode_steps):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        if terminated or truncated:
            break
    if rule == "step":  # both legs held in turn: the body stands the whole time
        assert truncated and not terminated and not info["fell"]


def test_timer_rule_switches_every_period():
    env = Exo2DEnv(switch_rule="timer", switch_period_s=0.2)  # 6 control steps at 30 Hz
    env.reset(seed=0)
    legs = []
    for _ in range(18):
        legs.append(env.next_moving_leg)
        *_, info = env.step(np.zeros(6))
        if info["fell"]:
            break
    assert legs[:12] == ["left"] * 6 + ["right"] * 6


def test_a_fall_terminates_the_episode():
    env = Exo2DEnv(alternate_legs=False)  # nothing holds an unpowered body up
    env.reset(seed=0)
    for step in range(300):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        if terminated:
            break
    assert terminated and info["fell"] and not truncated
    height = obs[env.observation_names.index("pelvis_height")]
    tilt = abs(math.degrees(obs[env.observation_names.index("pelvis_angle")]))
    assert height < env.config.fall_height or tilt > env.config.fall_tilt_deg
    assert step < 60  # an unpowered biped collapses within 2 s


def test_truncated_at_the_maximum_episode_time():
    env = Exo2DEnv(max_episode_seconds=0.5)
    env.reset(seed=0)
    for step in range(1, 100):
        obs, reward, terminated, truncated, info = env.step(np.zeros(6))
        if terminated or truncated:
            break
    assert truncated and not terminated and step == 15
    assert info["time"] == pytest.approx(0.5)
    assert obs[env.observation_names.index("time_remaining")] == 0.0


def test_a_physics_blow_up_ends_the_episode_with_a_finite_observation():
    env = Exo2DEnv()
    obs, _ = env.reset(seed=0)
    env.biped.pelvis.velocity = (1e3, 0.0)  # as if the solver had exploded
    obs2, reward, terminated, truncated, info = env.step(np.zeros(6))
    assert terminated and info["physics_blowup"] and reward == 0.0
    assert np.isfinite(obs2).all()


def test_distance_grows_when_the_body_is_pushed_forward():
    env = Exo2DEnv()
    env.reset(seed=0)
    for body in env.biped._bodies:
        body.velocity = (0.5, 0.0)
    *_, info = env.step(np.zeros(6))
    assert info["distance"] > 0.0
    assert info["reward_terms"]["forward"] > 0.0


@pytest.mark.parametrize(
    "action, message",
    [
        (np.array([0, 0, np.nan, 0, 0, 0]), "l_foot=nan"),
        (np.array([0, 0, 0, np.inf, 0, 0]), "finite"),
        (np.zeros(5), r"shape \(6,\)"),
        (np.zeros((2, 6)), r"shape \(6,\)"),
        ("left", "6 numbers"),
    ],
)
def test_bad_actions_raise_a_clear_error(action, message):
    env = Exo2DEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_out_of_range_actions_are_clipped():
    a = rollout(Exo2DEnv(), [np.full(6, 5.0)], seed=0)
    b = rollout(Exo2DEnv(), [np.ones(6)], seed=0)
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"switch_rule": "sometimes"}, "switch_rule"),
        ({"physics_hz": 100.0}, "whole multiple"),
        ({"max_episode_seconds": 0}, "max_episode_seconds"),
        ({"stance_stiffness": (1.0, 2.0)}, "stance_stiffness"),
        ({"first_moving_leg": "middle"}, "first_moving_leg"),
        ({"mirror_phase": True}, "mirror_phase needs gait"),
        ({"servo_feedforward": 1}, "servo_feedforward"),
        ({"mirror_phase": "yes", "gait": GaitConfig(clock_hz=1.0)}, "mirror_phase must be"),
        ({"speed": 3}, "unknown Exo2DEnv option"),
        ({"body": BodyConfig(thigh_length=0.45), "alternate_legs": "yes"}, "alternate_legs"),
    ],
)
def test_invalid_config_is_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Exo2DEnv(**kwargs)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"thigh_length": -0.4}, "thigh_length"),
        ({"max_knee_torque": float("nan")}, "max_knee_torque"),
        ({"knee_range_deg": (0.0, -140.0)}, "knee_range_deg"),
        ({"hip_range_deg": (10.0, 120.0)}, "containing 0"),
        ({"hips_on_one_axis": 1}, "hips_on_one_axis"),
    ],
)
def test_invalid_body_parameters_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        BodyConfig(**kwargs)


def test_another_body_changes_the_standing_height():
    tall = BodyConfig(thigh_length=0.48, shank_length=0.45)
    env = Exo2DEnv(body=tall, reset_noise_rad=0.0)
    env.reset(seed=0)
    p = env.joint_positions()
    assert p[:, 2, 1] == pytest.approx([-0.93, -0.93], abs=2e-3)
    assert tall.standing_hip_height == pytest.approx(0.06 + 0.93)


def test_knees_never_hyperextend_and_joints_stay_in_range():
    env = Exo2DEnv(alternate_legs=False, fall_height=-10, fall_tilt_deg=179, max_episode_seconds=4)
    env.reset(seed=0)
    names = env.observation_names
    ranges = env.config.body.joint_ranges
    idx = [names.index(f"{j}_angle") for j in ("l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot")]
    for a in random_actions(120, seed=7):
        obs, *_ = env.step(a)
        angles = obs[idx]
        # Pymunk's limits are soft: they act once violated, so allow 0.1 rad (6 degrees).
        assert np.all(angles >= ranges[:, 0] - 0.1) and np.all(angles <= ranges[:, 1] + 0.1)
        assert angles[1] <= 0.1 and angles[4] <= 0.1


def test_joint_motors_apply_the_commanded_torque():
    space = pymunk.Space()
    body = Biped(space, BodyConfig(), np.zeros(6), ground_height=lambda x: -10.0)  # floating, no ground
    # small ankle torques: a light foot reaches the speed limit within a substep
    torques = [80.0, -40.0, 2.0, 0.0, 20.0, -3.0]
    body.set_torques(torques)
    dt = 1 / 240
    space.step(dt)
    applied = [motor.impulse / dt for motor in body.motors]
    assert applied == pytest.approx([abs(t) for t in torques], rel=1e-9)
    # Each torque acts on the child in its own direction (equal and opposite on the parent).
    for _ in range(10):
        space.step(dt)
    angles = body.joint_angles()
    assert np.all(np.sign(angles[[0, 1, 2, 4, 5]]) == np.sign([80.0, -40.0, 2.0, 20.0, -3.0]))
    momentum = sum(b.mass * np.array(b.velocity) for b in body._bodies)
    assert np.allclose(momentum, 0.0, atol=1e-9)  # internal torques do not push the body


def test_actuators_stop_adding_speed_at_their_speed_limit():
    space = pymunk.Space()
    config = BodyConfig(max_knee_speed=5.0)
    body = Biped(space, config, np.zeros(6), ground_height=lambda x: -10.0)
    body.set_torques([0.0, -80.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(12):
        space.step(1 / 240)
    assert body.state().joint_velocities[1] == pytest.approx(-5.0, abs=0.05)


def test_body_shapes_never_collide_with_each_other():
    env = Exo2DEnv()
    env.reset(seed=0)
    groups = {shape.filter.group for shape in env.biped._shapes}
    assert groups == {1}


def test_flight_ends_the_episode_when_asked():
    env = Exo2DEnv(flight_limit_s=0.1)
    env.reset(seed=0)
    env.step(np.zeros(6))
    for body in env.biped._bodies:
        body.velocity = (0.0, 3.0)  # throw the whole body up
    for step in range(1, 30):
        *_, terminated, truncated, info = env.step(np.zeros(6))
        if terminated:
            break
    assert info["flight"] and not info["fell"]
    assert step == 3  # 0.1 s = 3 steps at 30 Hz with both feet off the ground


def test_standing_still_ends_the_episode_with_a_minimum_speed():
    env = Exo2DEnv(min_speed_mps=0.5, min_speed_grace_s=1.0)
    env.reset(seed=0)
    for step in range(1, 100):
        *_, terminated, truncated, info = env.step(np.zeros(6))
        if terminated:
            break
    assert info["too_slow"] and not info["fell"]
    assert info["time"] <= 1.2  # standing still (drifting back a little) falls behind the line by the time it starts


def test_an_actuated_stance_hip_takes_the_action():
    env = Exo2DEnv(stance_actuated=("hip",))
    base = random_actions(1, seed=3)
    hip, knee = base.copy(), base.copy()
    hip[0, 3] = -hip[0, 3]  # the right leg is the stance leg of step 0
    knee[0, 4:6] = -knee[0, 4:6]
    ref = rollout(env, base, seed=1)
    assert not np.array_equal(ref, rollout(env, hip, seed=1))
    np.testing.assert_array_equal(ref, rollout(env, knee, seed=1))


def test_position_mode_tracks_joint_angle_targets():
    env = Exo2DEnv(action_mode="position", alternate_legs=False)
    env.reset(seed=0)
    ranges = env.config.body.joint_ranges
    target = np.array([0.3, -0.5, 0.1, -0.1, -0.2, 0.0])  # a step-like pose (rad)
    action = -1 + 2 * (target - ranges[:, 0]) / (ranges[:, 1] - ranges[:, 0])
    for _ in range(45):
        obs, reward, terminated, truncated, info = env.step(action)
    np.testing.assert_allclose(env.biped.joint_angles(), target, atol=0.05)
    assert [m.max_force for m in env.biped.motors] == pytest.approx(env.config.body.max_torques)
    with pytest.raises(ValueError, match="action_mode"):
        Exo2DEnv(action_mode="velocity")


def test_a_body_for_another_person_scales_lengths_and_masses_not_motors():
    from exo2d.body import BodyConfig

    assert BodyConfig.for_person(1.63, 65) == BodyConfig()
    small = BodyConfig.for_person(1.63 / 2, 65 / 2)
    assert small.thigh_length == pytest.approx(0.2) and small.pelvis_mass == pytest.approx(7.5)
    assert small.max_knee_torque == BodyConfig().max_knee_torque
    assert BodyConfig.for_person(1.5, 50, max_knee_torque=100.0).max_knee_torque == 100.0
    with pytest.raises(ValueError, match="height_m"):
        BodyConfig.for_person(0, 50)
    with pytest.raises(ValueError, match="height_m must be a person's, 0.8 to 2.4, got 100"):
        BodyConfig.for_person(100, 50)  # a 49 m leg
    with pytest.raises(ValueError, match="mass_kg must be a person's, 10 to 250, got 1000000000"):
        BodyConfig.for_person(1.7, 1e9)
    on_one_axis = BodyConfig.for_person(1.63 / 2, 65 / 2, base=BodyConfig(hips_on_one_axis=True))
    assert on_one_axis.hips_on_one_axis and on_one_axis.thigh_length == pytest.approx(0.2)


@pytest.mark.slow
def test_training_another_body_keeps_the_presets_hips(tmp_path):
    """`exo2d train --preset walk --height ...` scales walk's own body: the hips stay on one axis."""
    from exo2d.cli import main
    from exo2d.policies import load_policy

    status = main(["train", "--preset", "walk", "--height", "1.45", "--mass", "45", "--steps", "256", "--n-envs", "2",
                   "--out", str(tmp_path / "small"), "--no-progress"])
    body = load_policy(tmp_path / "small").env_config.body
    assert status == 0 and body.hips_on_one_axis and body.thigh_length == pytest.approx(0.4 * 1.45 / 1.63)


class _CtrlC(Exception):
    pass


@pytest.mark.parametrize("fast", [True, False], ids=["direct-chipmunk", "public-pymunk"])
def test_a_ctrl_c_during_the_contact_readout_is_not_lost(monkeypatch, fast):
    """Pymunk calls the contact readout from C, which prints and drops exceptions: a Ctrl-C must come out after it."""
    if not fast and not hasattr(signal, "pthread_sigmask"):
        pytest.skip("the public-API readout defers Ctrl-C with signal masks, which this platform lacks")
    monkeypatch.setattr(chipmunk, "FAST", fast)
    sent = []

    def send_ctrl_c_once():
        if not sent:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)

    if fast:  # the cffi callback that collects each contact looks up its list through _ffi.from_handle
        real_ffi = chipmunk._ffi

        class SignallingFFI:
            def __getattr__(self, name):
                return getattr(real_ffi, name)

            def from_handle(self, data):
                send_ctrl_c_once()
                return real_ffi.from_handle(data)

        monkeypatch.setattr(chipmunk, "_ffi", SignallingFFI())
    else:  # Pymunk's each_arbiter callback reads the sole's speed at each contact
        original = pymunk.Body.velocity_at_world_point

        def ctrl_c_once(body, point):
            send_ctrl_c_once()
            return original(body, point)

        monkeypatch.setattr(pymunk.Body, "velocity_at_world_point", ctrl_c_once)
    env = Exo2DEnv()
    env.reset(seed=0)
    assert isinstance(env.biped, chipmunk.FastBiped) is fast
    assert not fast or env.biped._contact_reader.fast

    def interrupt(signum, frame):
        raise _CtrlC

    previous = signal.signal(signal.SIGINT, interrupt)
    try:
        with pytest.raises(_CtrlC):
            for _ in range(5):
                env.step(np.zeros(6))
    finally:
        signal.signal(signal.SIGINT, previous)
    assert sent


def test_the_plain_biped_uses_only_pymunks_public_api():
    """exo2d.body imports nothing of exo2d.chipmunk: a student reads the body in plain Pymunk."""
    import ast

    import exo2d.body

    tree = ast.parse(Path(exo2d.body.__file__).read_text())
    imported = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    imported |= {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names}
    assert not any("chipmunk" in name or "cffi" in name for name in imported if name)
    attributes = {node.attr for node in ast.walk(tree) if isinstance(node, ast.Attribute)}
    assert not attributes & {"_space", "_body", "_constraint", "_shape"}  # Pymunk's internal C pointers


def test_the_direct_chipmunk_paths_are_in_use():
    """The fast readers, setters and stepper of exo2d.chipmunk work with the installed Pymunk (else the env is ~1.6x
    slower)."""
    env = Exo2DEnv()
    env.reset(seed=0)
    assert isinstance(env.biped, chipmunk.FastBiped)
    assert env.biped._reader.fast and env.biped._contact_reader.fast and env._stepper.fast
    assert all(isinstance(setter.func, type(chipmunk._lib.cpSpaceStep)) for setter in env.biped._set_rate)


def test_bodies_added_to_the_envs_space_leave_the_fast_readout_right():
    """Chipmunk reallocates its batch array when the space grows: the reader must follow it, not read freed memory."""
    env = Exo2DEnv()
    env.reset(seed=0)
    env.step(np.zeros(6))
    for i in range(40):  # a row of balls far ahead: more bodies than the array had room for
        ball = pymunk.Body(1.0, 1.0)
        ball.position = (50.0 + i, 5.0)
        env.space.add(ball, pymunk.Circle(ball, 0.1))
    for _ in range(5):
        env.step(np.zeros(6))
        reader = env.biped._reader
        assert reader.fast and np.array_equal(reader.read(), reader._read_properties())


def test_callbacks_on_the_envs_space_work_with_the_direct_stepping():
    """A collision callback may add a body (Pymunk defers it), and post-step callbacks run, as with Space.step."""
    env = Exo2DEnv()
    env.reset(seed=0)
    added, ran = [], []

    def add_a_ball(arbiter, space, data):
        if not added:
            ball = pymunk.Body(1.0, 1.0)
            ball.position = (5.0, 5.0)
            space.add(ball, pymunk.Circle(ball, 0.1))
            added.append(ball)

    env.space.on_collision(begin=add_a_ball)  # the feet touch the ground in the first steps
    for _ in range(3):
        env.step(np.zeros(6))
    assert added and added[0] in env.space.bodies
    env.space.add_post_step_callback(lambda space, key: ran.append(key), "after")
    env.step(np.zeros(6))
    assert ran == ["after"]


def test_pymunks_bookkeeping_step_changes_nothing():
    """The direct stepping flushes Pymunk's waiting work with Space.step(0.0): the physics must not notice."""
    actions = random_actions(60, seed=3)
    plain = rollout(Exo2DEnv(), actions, seed=4)
    env = Exo2DEnv()
    observations = [env.reset(seed=4)[0]]
    for a in actions:
        env.space.add_post_step_callback(lambda space, key: None, "noop")
        observations.append(env.step(a)[0])
    np.testing.assert_array_equal(np.array(observations), plain)


def _episode_record(env, seed, steps, scale):
    rng = np.random.default_rng(seed)
    record = [env.reset(seed=seed)]
    for _ in range(steps):
        step = env.step(rng.uniform(-scale, scale, 6).astype(np.float32))
        record.append(step)
        if step[2] or step[3]:
            record.append(env.reset(seed=seed + 1))
    return repr(record)  # floats in full precision, arrays and dicts included


@pytest.mark.parametrize("options", [{}, {"preset": "walk"}, {"action_mode": "position", "measure_effort": True},
                                     {"alternate_legs": False, "switch_rule": "touchdown"}],
                         ids=["case-report", "walk", "position-effort", "touchdown"])
def test_the_direct_chipmunk_paths_give_exactly_the_public_apis_numbers(monkeypatch, options):
    from exo2d.presets import get_preset

    options = dict(options)
    config = get_preset(options.pop("preset")).env_config() if "preset" in options else None
    records = []
    for fast in (True, False):
        monkeypatch.setattr(chipmunk, "FAST", fast)
        env = Exo2DEnv(config=config, **options)
        records.append(_episode_record(env, seed=5, steps=150, scale=0.5))
        assert type(env.biped) is (chipmunk.FastBiped if fast else Biped) and env._stepper.fast is fast
        assert not fast or (env.biped._reader.fast and env.biped._contact_reader.fast)
    assert records[0] == records[1]


def test_hips_on_one_axis_share_the_pelvis_centre_and_the_inclination_uses_markers_on_the_pelvis():
    env = Exo2DEnv(body=BodyConfig(hips_on_one_axis=True), alternate_legs=False)
    env.reset(seed=3)
    for action in random_actions(20, seed=3):
        _, _, _, _, info = env.step(action)
    hips = env.joint_positions()[:, 0]
    assert np.allclose(hips[0], hips[1], atol=2e-3)  # one axis (up to the pivots' constraint error)
    markers = env.biped.hip_points(env.biped.state())
    (lx, ly), (rx, ry) = markers
    assert math.hypot(rx - lx, ry - ly) == pytest.approx(0.2)
    pelvis_tilt = math.degrees(env.biped.state().pelvis_angle)
    assert hip_inclination_deg(*markers) == pytest.approx(pelvis_tilt, abs=1e-9)
    assert info["reward_terms"]["inclination"] == pytest.approx(2.0 * max(0.0, 1 - abs(pelvis_tilt) / 45.0))


def test_a_trunk_is_an_upper_body_braced_to_the_pelvis():
    """Its mass raises the pelvis's centre of mass and multiplies its moment; the observation stays the same."""
    plain = Exo2DEnv(body=BodyConfig(hips_on_one_axis=True), render_mode="rgb_array")
    trunk = Exo2DEnv(body=BodyConfig(hips_on_one_axis=True, trunk_mass=10.0, trunk_length=0.5),
                     render_mode="rgb_array")
    frames = []
    for env in (plain, trunk):
        env.reset(seed=0)
        frames.append(env.render())
    p, t = plain.biped.pelvis, trunk.biped.pelvis
    assert t.mass == pytest.approx(p.mass + 10.0) and trunk.config.body.total_mass == pytest.approx(45.0)
    centre = 10.0 * (0.04 + 0.5) / 2 / 25.0  # the trunk's segment runs from the pelvis box's top to 0.5 m
    assert tuple(t.center_of_gravity) == pytest.approx((0.0, centre))
    assert t.moment + t.mass * centre ** 2 > 10 * p.moment  # about the hip axis
    assert plain.biped.pose().trunk is None
    base, top = trunk.biped.pose().trunk
    assert top - base == pytest.approx((0.0, 0.46), abs=0.01)  # upright at the start
    assert plain.observation_space.shape == trunk.observation_space.shape
    assert not np.array_equal(*frames)  # drawn
    assert BodyConfig.for_person(1.63 * 1.2, 65 * 2, base=trunk.config.body).trunk_length == pytest.approx(0.6)
    with pytest.raises(Exo2DError, match="trunk_mass"):
        BodyConfig(trunk_mass=-1.0)


def test_phase_mirroring_is_the_same_physics_seen_with_left_and_right_swapped():
    """The mirrored env, given the swapped action in the second half of each stride, moves exactly as the plain
    one; its observation there is the plain one with the legs swapped and the clock half a stride on."""
    options = dict(body=BodyConfig(hips_on_one_axis=True), alternate_legs=False, action_mode="residual",
                   residual_range_rad=0.25, switch_rule="clock", gait=GaitConfig(clock_hz=0.9))
    plain, mirrored = Exo2DEnv(**options), Exo2DEnv(mirror_phase=True, **options)
    names = plain.observation_names

    def other_side(name):
        for a, b in (("l_", "r_"), ("r_", "l_")):
            if name.startswith(a):
                return b + name[2:]
        for a, b in (("_left", "_right"), ("_right", "_left")):
            if name.endswith(a):
                return name[: -len(a)] + b
        return name

    swap = [names.index(other_side(n)) for n in names]
    obs_p, _ = plain.reset(seed=4)
    obs_m, _ = mirrored.reset(seed=4)
    halves = set()
    for step, action in enumerate(random_actions(60, seed=4)):
        phase = (step / 30 * 0.9) % 1.0
        second_half = phase >= 0.5
        halves.add(second_half)
        if second_half:
            expected = obs_p[swap]
            expected[names.index("clock_sin")] *= -1
            expected[names.index("clock_cos")] *= -1
            assert np.array_equal(obs_m, expected)
            action_m = np.concatenate([action[3:], action[:3]])
        else:
            assert np.array_equal(obs_m, obs_p)
            action_m = action
        obs_p, r_p, *_ = plain.step(action)
        obs_m, r_m, *_ = mirrored.step(action_m)
        assert r_m == r_p
    assert halves == {False, True}


def test_servo_feedforward_tracks_the_moving_reference_more_closely():
    """A proportional servo trails a moving target by speed / gain; adding the reference's speed removes the lag."""
    from exo2d.shaping import reference_pose

    options = dict(body=BodyConfig(hips_on_one_axis=True), alternate_legs=False, action_mode="residual",
                   residual_range_rad=0.25, switch_rule="clock", gait=GaitConfig(clock_hz=0.9))
    errors = {}
    for feedforward in (False, True):
        env = Exo2DEnv(servo_feedforward=feedforward, **options)
        env.reset(seed=0)
        error = []
        for _ in range(15):  # half a second: the swinging right knee and ankle move fastest
            _, _, terminated, _, info = env.step(np.zeros(6, dtype=np.float32))
            reference = np.array(reference_pose(info["time"] * 0.9))
            error.append(np.abs(np.array(env.biped.state().joint_angles) - reference))
            assert not terminated
        errors[feedforward] = np.mean(error, axis=0)
    assert errors[True][4] < 0.5 * errors[False][4]  # the right knee


def test_the_minimum_speed_line_can_speed_up():
    """min_speed_final_mps: the line leaves x = 0 at the grace time and speeds up to the final speed."""
    from exo2d.env import EnvConfig, Exo2DEnv

    ramped = EnvConfig(min_speed_mps=0.5, min_speed_grace_s=1.0, min_speed_final_mps=1.0, min_speed_ramp_s=2.0,
                       fall_height=-5.0, fall_tilt_deg=179.0)
    env = Exo2DEnv(config=ramped)
    env.reset(seed=0)
    speeds = []
    for _ in range(150):
        env.step(np.zeros(6))
        speeds.append(env._line_speed())
    times = np.arange(1, 151) / 30
    np.testing.assert_allclose(speeds, 0.5 + 0.5 * np.clip((times - 1.0) / 2.0, 0, 1), atol=1e-9)
    # the line's position is the integral of that speed: a walker standing still is caught once it passes x = 0
    env = Exo2DEnv(config=ramped)
    env.reset(seed=0)
    for step in range(300):
        _, _, terminated, _, info = env.step(np.zeros(6))
        if terminated:
            break
    assert info["too_slow"] and 0.8 <= info["time"] <= 1.2  # near where the line passes x = 0
    with pytest.raises(ValueError, match="min_speed_final_mps must be a number >= min_speed_mps"):
        EnvConfig(min_speed_mps=0.5, min_speed_final_mps=0.4)
    with pytest.raises(ValueError, match="min_speed_final_mps needs min_speed_mps"):
        EnvConfig(min_speed_final_mps=0.4)


@pytest.mark.parametrize("action, message", [
    (np.zeros(6) + 0j, "6 numbers .* real ones; got complex128"),
    (["0"] * 6, "6 numbers .* real ones; got <U1"),
    ([None] * 6, "6 numbers .* real ones; got object"),
    (np.ma.masked_array(np.zeros(6), mask=[0, 1, 0, 0, 0, 0]), r"masked array \(masked: l_knee\)"),
])
def test_an_action_that_is_not_six_real_numbers_is_refused_by_name(action, message):
    env = Exo2DEnv()
    env.reset(seed=0)
    with pytest.raises(Exo2DError, match=message):
        env.step(action)
    env.step(np.ma.masked_array(np.zeros(6)))  # a masked array with nothing masked is six numbers
    env.step([0, 0, 0, 0, 0, 1])  # and so are whole numbers


def test_reset_options_must_be_a_dict():
    with pytest.raises(Exo2DError, match=r"reset\(options=...\) must be a dict \(or None\), got 'x'"):
        Exo2DEnv().reset(options="x")


def test_stepping_on_after_the_episode_ended_warns_once_per_episode():
    env = Exo2DEnv(max_episode_seconds=0.1)
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(3):
            *_, truncated, _ = env.step(np.zeros(6))
    assert truncated
    with pytest.warns(UserWarning, match="after the episode ended"):
        env.step(np.zeros(6))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once per episode, and none after a reset
        env.step(np.zeros(6))
        env.reset(seed=1)
        env.step(np.zeros(6))


def test_quick_is_walk_stopped_sooner():
    """quick trains exactly walk's run (env, PPO, curriculum), for fewer steps: its policy is walk's checkpoint at
    its budget (checked to the bit in the learning benchmark), and the bundled walk stands in for it."""
    import dataclasses

    from exo2d.presets import QUICK, WALK

    assert QUICK.total_timesteps < WALK.total_timesteps
    assert QUICK.gait_schedule.end_steps < QUICK.total_timesteps  # the curriculum is over before it stops
    same = ("env", "ppo", "gait_schedule", "changes", "init_from")
    assert all(getattr(QUICK, name) == getattr(WALK, name) for name in same)
    differ = {f.name for f in dataclasses.fields(QUICK) if getattr(QUICK, f.name) != getattr(WALK, f.name)}
    assert differ == {"name", "description", "total_timesteps", "checkpoints"}
    from exo2d.policies import bundled_dir
    from exo2d.train import bundled_stand_in

    assert bundled_stand_in(QUICK, seed=0) == bundled_stand_in(WALK, seed=0) == bundled_dir("walk")


def test_a_pace_ends_the_episode_when_the_pelvis_goes_faster_over_its_window():
    """max_speed_mps: the mean speed over the activity's last window, from the activity's start (real physics)."""
    from exo2d.activity import ActivityConfig
    from exo2d.env import EnvConfig, Exo2DEnv

    config = EnvConfig(activity=ActivityConfig(activity="walk"), max_speed_mps=[["walk", 0.5]],
                       max_speed_window_s=0.5, fall_height=-5.0, fall_tilt_deg=179.0)
    assert config.max_speed_mps == (("walk", 0.5),)  # JSON's lists, as --set gives them, become pairs
    env = Exo2DEnv(config=config)

    def steps_to_end(push_after: int):
        env.reset(seed=0)
        for step in range(1, 60):
            if step == push_after:
                for body in env.biped._bodies:
                    body.velocity = (3.0, 0.0)  # throw the whole body forwards
            *_, terminated, _, info = env.step(np.zeros(6))
            if terminated:
                return step, info
        return step, info

    still, info = steps_to_end(push_after=1000)
    assert still == 59 and not info["too_fast"]  # standing keeps the pace
    step, info = steps_to_end(push_after=1)
    assert info["too_fast"] and not info["fell"]
    assert 15 <= step <= 17  # the window (15 control steps) must fill first
    # a change of activity starts the window again; another activity has no pace
    env.reset(seed=0)
    for body in env.biped._bodies:
        body.velocity = (3.0, 0.0)
    for step in range(1, 30):
        if step == 10:
            env.set_activity("slope")
        *_, terminated, _, info = env.step(np.zeros(6))
        assert not terminated, step
    assert not info["too_fast"]
    assert config.for_evaluation().max_speed_mps == ()  # training only


def test_pushes_change_the_whole_bodys_speed_at_drawn_times_the_same_for_the_same_seed():
    """push_mps: a shove of every segment's forward speed, every push_interval_s (real physics), training only."""
    from exo2d.env import EnvConfig, Exo2DEnv

    def speeds(config, seed):
        env = Exo2DEnv(config=config)
        env.reset(seed=seed)
        out = []
        for _ in range(45):
            before = [body.velocity.x for body in env.biped._bodies]
            env.step(np.zeros(6))
            out.append((before, [body.velocity.x for body in env.biped._bodies]))
        return out

    calm = EnvConfig(fall_height=-5.0, fall_tilt_deg=179.0)
    pushed = dataclasses.replace(calm, push_mps=1.0, push_interval_s=(0.5, 0.5))
    quiet, shoved = speeds(calm, 0), speeds(pushed, 0)
    assert [np.allclose(q, s) for q, s in zip(quiet, shoved)].index(False) == 15  # the first push at 0.5 s
    first = np.subtract(shoved[15][0], quiet[15][0])
    assert np.allclose(first, 0.0)  # nothing moved it before
    change = np.subtract(shoved[15][1], quiet[15][1])
    assert 0.05 < abs(change[0]) <= 1.0  # the pelvis, by a drawn amount (the feet on the ground brake theirs)
    env = Exo2DEnv(config=calm)
    env.reset(seed=0)
    before = [body.velocity for body in env.biped._bodies]
    env.biped.push(0.7)  # every segment alike, its upward speed kept
    assert [tuple(body.velocity) for body in env.biped._bodies] == [(vx + 0.7, vy) for vx, vy in before]
    assert speeds(pushed, 0) == shoved and speeds(pushed, 1) != shoved  # the seed draws the pushes
    assert pushed.for_evaluation().push_mps == 0.0
    with pytest.raises(ValueError, match="EnvConfig.push_interval_s.*low <= high"):
        EnvConfig(push_interval_s=(2.0, 1.0))


@pytest.mark.parametrize("value, message", [
    ([["run", 0.5]], "unknown activity 'run'"),
    ([["walk", 0.0]], r"\['walk'\] must be a speed in \(0, 10\] m/s, got 0.0"),
    ([["walk", 0.5], ["walk", 0.6]], "names an activity twice"),
    ([["walk"]], r"each entry is \(activity, m/s\)"),
    (0.5, "must be \\(activity, m/s\\) pairs, got 0.5"),
])
def test_a_pace_names_what_is_wrong_with_it(value, message):
    from exo2d.env import EnvConfig

    with pytest.raises(ValueError, match=r"EnvConfig.max_speed_mps.*" + message):
        EnvConfig(max_speed_mps=value)


@pytest.mark.parametrize("ankle_ranges, message", [
    ((("stairs_down", (-50, 30)), ("stairs_down", (-40, 25))), "ankle_ranges names an activity twice"),
    ((("sideways", (-50, 30)),), "unknown activity 'sideways'"),
    ((("stairs_down", (10, 30)),), r"ankle_ranges\['stairs_down'\]: the stops must be .* got \(10.0, 30.0\)"),
    ((("stairs_down", 30),), r"each entry is \(activity, \(low, high\) degrees\), got \('stairs_down', 30\)"),
])
def test_ankle_stops_per_activity_are_checked_by_name(ankle_ranges, message):
    from exo2d.activity import ActivityConfig

    with pytest.raises(Exo2DError, match=message):
        ActivityConfig(activity="walk", ankle_ranges=ankle_ranges)


def test_a_narrower_ankle_stop_waits_for_the_ankle_instead_of_kicking_it():
    """Real Pymunk: a stop never closes past where the joint is; it takes hold as the ankle comes back."""
    space = pymunk.Space()
    biped = Biped(space, BodyConfig(), np.zeros(6), lambda x: 0.0)
    wide = (math.radians(-50), math.radians(30))
    assert biped.set_ankle_stops(*wide) == pytest.approx(wide)
    assert biped.ankle_stops() == (pytest.approx(wide), pytest.approx(wide))
    shank, foot = biped.shanks[0], biped.feet[0]
    foot.angle = shank.angle + math.radians(25)  # the left ankle dorsiflexed past 20 degrees
    held = biped.set_ankle_stops(math.radians(-50), math.radians(20))
    assert held[1] == pytest.approx(math.radians(25))  # held where the ankle is, not pushed back
    assert biped.ankle_stops()[1][1] == pytest.approx(math.radians(20))  # the other ankle's closes at once
    foot.angle = shank.angle + math.radians(10)
    assert biped.set_ankle_stops(math.radians(-50), math.radians(20))[1] == pytest.approx(math.radians(20))


def test_the_label_selects_its_ankle_stops_in_the_env():
    """Real physics: told stairs down, the ankles get that mode's stops; told walk again, the body's come back as the
    ankles allow; an env without ``ankle_ranges`` keeps the body's."""
    from exo2d.activity import ActivityConfig

    activity = ActivityConfig(activity="walk", ankle_ranges=(("stairs_down", (-50.0, 30.0)),))
    env = Exo2DEnv(activity=activity)
    env.reset(seed=0, options={"label": "stairs_down"})
    wide, body = (math.radians(-50), math.radians(30)), (math.radians(-50), math.radians(20))
    assert env.biped.ankle_stops() == (pytest.approx(wide), pytest.approx(wide))
    env.set_label("walk")
    for _ in range(30):  # standing still with zero torque: the ankles stay well inside 20 degrees
        env.step(np.zeros(6))
    assert env.biped.ankle_stops() == (pytest.approx(body), pytest.approx(body))
    env.set_label("stairs_down")
    assert env.biped.ankle_stops() == (pytest.approx(wide), pytest.approx(wide))  # at once, before the next step
    plain = Exo2DEnv(activity=ActivityConfig(activity="walk"))
    plain.reset(seed=0, options={"label": "stairs_down"})
    assert plain.biped.ankle_stops() == (pytest.approx(body), pytest.approx(body))


@pytest.mark.parametrize("ranges, reach", [((("stairs_down", (-50.0, 30.0)),), (24.0, 30.5)), ((), (15.0, 20.5))])
def test_the_ankles_servos_drive_within_the_labels_ankle_stops(ranges, reach):
    """Real physics: told stairs down, an ankle driven to the top of its range dorsiflexes past the body's 20 degrees
    when that mode's stops are 30 degrees (the servo's target spans the mode's range, not only the stops); the
    body's own range holds it at 20 without them."""
    from exo2d.activity import ActivityConfig

    env = Exo2DEnv(activity=ActivityConfig(activity="walk", ankle_ranges=ranges), action_mode="position",
                   fall_height=-5.0, fall_tilt_deg=179.0)
    env.reset(seed=0, options={"label": "stairs_down"})
    action = np.zeros(6)
    action[[2, 5]] = 1.0  # the top of each ankle's range
    top = -90.0
    for _ in range(30):  # 1 s
        env.step(action)
        top = max(top, float(np.degrees(env.biped.joint_angles()[[2, 5]]).max()))
    assert reach[0] < top < reach[1]
