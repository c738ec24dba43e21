"""The gait clock and the imitation term (beyond the case report), by hand and in the env."""

import dataclasses
import math

import numpy as np
import pytest

from exo2d.env import Exo2DEnv, observation_names
from exo2d.shaping import GaitConfig, r_imitation, reference_leg, reference_pose, swing_leg


def test_reference_gait_has_the_textbook_shape():
    hip = [math.degrees(reference_leg(p)[0]) for p in np.linspace(0, 1, 101)]
    knee = [math.degrees(reference_leg(p)[1]) for p in np.linspace(0, 1, 101)]
    assert max(hip) == pytest.approx(25.0, abs=1.0) and min(hip) == pytest.approx(-10.0, abs=1.0)
    assert min(knee) < -55.0 and max(knee) <= 0.0  # knee flexes ~60 degrees in swing, never hyperextends
    assert np.argmin(knee) > 60  # peak flexion in swing (after 60 % of the stride)
    left, right = reference_pose(0.3)[:3], reference_pose(0.8)[:3]
    np.testing.assert_allclose(reference_pose(0.3)[3:], right)  # the right leg is half a stride on
    np.testing.assert_allclose(reference_pose(0.3)[:3], left)


def test_imitation_term_by_hand():
    config = GaitConfig(clock_hz=1.0, imitation_weight=4.0, imitation_sharpness=2.0)
    reference = np.zeros(6)
    assert r_imitation(np.zeros(6), reference, config) == pytest.approx(4.0)
    angles = np.array([0.1, 0, 0, 0, -0.2, 0])
    assert r_imitation(angles, reference, config) == pytest.approx(4.0 * math.exp(-2.0 * (0.01 + 0.04)))


def test_swing_leg_alternates_twice_a_stride():
    legs = [swing_leg(p) for p in np.linspace(0, 1, 100, endpoint=False)]
    changes = sum(a != b for a, b in zip(legs, legs[1:] + legs[:1]))
    assert changes == 2 and legs.count(0) == 50


def test_clock_in_the_observation_and_imitation_in_the_reward():
    config = dict(gait=GaitConfig(clock_hz=0.9, imitation_weight=5.0), switch_rule="clock", alternate_legs=False)
    env = Exo2DEnv(**config)
    obs, _ = env.reset(seed=0)
    assert env.observation_names[-2:] == ("clock_sin", "clock_cos") == observation_names(env.config)[-2:]
    assert obs.shape == (36,) and obs[-2:] == pytest.approx([0.0, 1.0])
    obs, reward, *_, info = env.step(np.zeros(6))
    angle = 2 * math.pi * 0.9 / 30
    assert obs[-2:] == pytest.approx([math.sin(angle), math.cos(angle)], abs=1e-6)
    assert "imitation" in info["reward_terms"] and sum(info["reward_terms"].values()) == pytest.approx(reward)
    assert 0 < info["reward_terms"]["imitation"] <= 5.0


def test_invalid_gait_settings_are_refused():
    with pytest.raises(ValueError, match="needs clock_hz"):
        GaitConfig(imitation_weight=1.0)
    with pytest.raises(ValueError, match="clock"):
        Exo2DEnv(switch_rule="clock")


def test_slip_term_by_hand_and_in_the_env():
    from exo2d.shaping import r_slip

    config = GaitConfig(slip_weight=2.0)
    assert r_slip([0.3, 0.6], [1.0, 0.0], config) == pytest.approx(-2.0 * 0.3)
    assert r_slip([0.3, 0.6], [0.0, 0.0], config) == 0.0
    env = Exo2DEnv(gait=config)
    env.reset(seed=0)
    env.step(np.zeros(6))
    *_, info = env.step(np.zeros(6))
    still = info["reward_terms"]["slip"]
    for body in env.biped._bodies:
        body.velocity = (1.0, 0.0)  # slide the whole body, feet on the ground
    *_, info = env.step(np.zeros(6))
    assert info["reward_terms"]["slip"] < still - 0.1


def test_the_stair_ascent_pattern_steps_one_tread_up_and_blends_with_walking():
    """The fitted curve passes within 2 degrees of its key poses; its landing foot is a 15 cm, 30 cm stair away."""
    from exo2d.body import BodyConfig
    from exo2d.shaping import STAIR_ASCENT, reference_clearance, reference_step, stair_ascent_leg

    for p, hip, knee, ankle in STAIR_ASCENT:
        got = [math.degrees(a) for a in stair_ascent_leg(p)]
        assert got == pytest.approx([hip, -knee, ankle], abs=2.0)
    stairs, walking = GaitConfig(clock_hz=0.9, stair_pattern=1.0), GaitConfig(clock_hz=0.9)
    body = BodyConfig()

    step = reference_step(stairs, body).length_m
    assert step == pytest.approx(0.30, abs=0.02)  # one 30 cm tread
    lift = reference_clearance(0.0, stairs, body) - reference_clearance(0.0, walking, body)
    assert 0.12 < lift < 0.20  # the landing foot a 15 cm stair higher than walking lands it
    half = GaitConfig(clock_hz=0.9, stair_pattern=0.5)
    for p in np.linspace(0, 1, 7):
        mid = [(a + b) / 2 for a, b in zip(reference_leg(p, walking), reference_leg(p, stairs))]
        assert reference_leg(p, half) == pytest.approx(mid)
    with pytest.raises(Exception, match="stair_pattern"):
        GaitConfig(clock_hz=0.9, stair_pattern=1.5)


def test_stance_dorsiflexion_carries_the_hips_over_a_bent_landing_leg():
    """With the foot flat, the extra dorsiflexion leans the shank over it: the hip comes forward over the ankle."""
    from exo2d.body import BodyConfig

    body = BodyConfig()
    mode = dict(clock_hz=0.9, swing_hip_deg=20.0, landing_knee_deg=45.0, swing_knee_deg=75.0)
    plain, leaning = GaitConfig(**mode), GaitConfig(**mode, stance_ankle_deg=15.0)

    def hip_over_ankle(p, gait):  # the foot flat on its tread: the shank leans forward by the dorsiflexion
        _, knee, ankle = reference_leg(p, gait)
        return body.shank_length * math.sin(ankle) - body.thigh_length * math.sin(-knee - ankle)

    assert hip_over_ankle(0.1, leaning) - hip_over_ankle(0.1, plain) > 0.15
    for p in np.linspace(0, 1, 21):
        assert reference_leg(p, leaning)[:2] == reference_leg(p, plain)[:2]  # hip and knee untouched
        extra = math.degrees(reference_leg(p, leaning)[2] - reference_leg(p, plain)[2])
        assert 0.0 <= extra <= 15.0 + 1e-9 and (extra > 14.0) == (abs(p - 0.1) < 0.03)
    assert reference_leg(0.3, GaitConfig(stance_ankle_deg=0.0)) == reference_leg(0.3, GaitConfig())


def test_half_stride_offsets_move_the_reference_of_each_leg_role():
    """first_half_* for the leg carrying the body (its stride's first half), second_half_* for the other."""
    offsets = dict(first_half_hip_deg=-10.0, first_half_knee_deg=5.0, first_half_ankle_deg=8.0,
                   second_half_hip_deg=4.0, second_half_knee_deg=-6.0, second_half_ankle_deg=3.0)
    plain, moved = GaitConfig(clock_hz=0.9), GaitConfig(clock_hz=0.9, **offsets)
    for p in np.linspace(0, 0.99, 23):
        change = np.degrees(np.subtract(reference_leg(p, moved), reference_leg(p, plain)))
        expected = (-10.0, -5.0, 8.0) if p % 1.0 < 0.5 else (4.0, 6.0, 3.0)  # flexion makes the knee's angle negative
        assert change == pytest.approx(expected)
    both = np.degrees(np.subtract(reference_pose(0.2, moved), reference_pose(0.2, plain)))
    assert both == pytest.approx((-10.0, -5.0, 8.0, 4.0, 6.0, 3.0))  # the right leg is half a stride on


def test_a_shorter_hip_swing_shortens_the_reference_step_and_nothing_else():
    phases = np.linspace(0, 1, 201)
    short = GaitConfig(clock_hz=0.9, hip_swing_deg=10.0)
    hip = [math.degrees(reference_leg(p, short)[0]) for p in phases]
    assert max(hip) == pytest.approx(17.5, abs=0.6) and min(hip) == pytest.approx(-2.5, abs=0.6)  # 7.5 +/- 10
    for p in phases:  # the knee and ankle keep their shape
        assert reference_leg(p, short)[1:] == pytest.approx(reference_leg(p, GaitConfig(clock_hz=0.9))[1:])

    from exo2d.body import BodyConfig
    from exo2d.shaping import reference_step

    def feet_apart(gait: GaitConfig) -> float:  # the ankles' distance at heel strike (phase 0), legs of 0.4 m
        return reference_step(gait, BodyConfig()).length_m

    assert feet_apart(GaitConfig(clock_hz=0.9)) == pytest.approx(0.47, abs=0.01)  # the walk's step
    assert feet_apart(short) == pytest.approx(0.27, abs=0.01)  # about one 30 cm tread


def test_a_waiting_clock_slows_while_the_body_stands_still():
    """With clock_wait_mps, a walker that does not move forward sees its clock run at CLOCK_MIN_RATE."""
    from exo2d.shaping import CLOCK_MIN_RATE

    names = observation_names(Exo2DEnv(gait=GaitConfig(clock_hz=0.9)).config)
    sin_i, cos_i = names.index("clock_sin"), names.index("clock_cos")
    phases = {}
    for wait in (0.0, 0.5):
        env = Exo2DEnv(gait=GaitConfig(clock_hz=0.9, clock_wait_mps=wait))  # zero torques: it stands on its springs
        env.reset(seed=0)
        for _ in range(30):  # 1 s
            obs, *_ = env.step(np.zeros(6, dtype=np.float32))
        phases[wait] = (math.atan2(obs[sin_i], obs[cos_i]) / (2 * math.pi)) % 1.0
        assert abs(env.biped.pelvis.velocity.x) < 0.1
    assert phases[0.0] == pytest.approx(0.9, abs=1e-5)  # time * clock_hz
    assert phases[0.5] == pytest.approx(CLOCK_MIN_RATE * 0.9, abs=0.03)  # it waited
    with pytest.raises(Exception, match="clock_wait_mps"):
        GaitConfig(clock_hz=0.9, clock_wait_mps=-0.1)


def test_a_clock_rate_action_holds_back_or_hurries_the_gait_clock():
    """EnvConfig.clock_rate_action: a seventh action; the clock runs at 1 + rate * action of clock_hz."""
    from exo2d.presets import WALK

    config = WALK.env_config(clock_rate_action=0.5, mirror_phase=False)  # unmirrored: the clock seen as it is
    names = observation_names(config)
    sin_i, cos_i = names.index("clock_sin"), names.index("clock_cos")
    phases = {}
    for rate in (-1.0, 0.0, 0.6):
        env = Exo2DEnv(config=config)
        assert env.action_space.shape == (7,)
        env.reset(seed=0)
        for _ in range(15):  # 0.5 s of physics, the same whatever the clock's rate
            obs, *_ = env.step(np.array([0, 0, 0, 0, 0, 0, rate], dtype=np.float32))
        phases[rate] = (math.atan2(obs[sin_i], obs[cos_i]) / (2 * math.pi)) % 1.0
    assert phases[0.0] == pytest.approx(0.45, abs=1e-5)  # 0.5 s at 0.9 Hz
    assert phases[-1.0] == pytest.approx(0.5 * 0.45, abs=1e-5) and phases[0.6] == pytest.approx(1.3 * 0.45, abs=1e-5)
    with pytest.raises(ValueError, match=r"shape \(7,\).*clock_rate"):
        env.step(np.zeros(6, dtype=np.float32))
    with pytest.raises(ValueError, match="clock_rate_action"):
        WALK.env_config(clock_rate_action=0.9)  # the clock would nearly stop, or run backwards
    with pytest.raises(ValueError, match="clock_rate_action needs gait"):
        Exo2DEnv(clock_rate_action=0.5)  # the case report's env has no clock


def test_a_modes_cadence_scales_the_clock_and_the_rate_the_policy_asks_for():
    """GaitConfig.cadence: a mode's clock runs at that share of clock_hz, the policy's rate on top of it."""
    from exo2d.activity import ActivityConfig
    from exo2d.presets import WALK

    config = WALK.env_config(clock_rate_action=0.5, mirror_phase=False, activity=ActivityConfig(
        activity="stairs_down", gaits=(("stairs_down", (("cadence", 0.6),)),), mode_blend_s=0.0))
    names = observation_names(config)
    sin_i, cos_i = names.index("clock_sin"), names.index("clock_cos")
    phases = {}
    for rate in (-1.0, 0.0, 0.6):
        env = Exo2DEnv(config=config)
        env.reset(seed=0)
        for _ in range(15):  # 0.5 s
            obs, *_ = env.step(np.array([0, 0, 0, 0, 0, 0, rate], dtype=np.float32))
        phases[rate] = (math.atan2(obs[sin_i], obs[cos_i]) / (2 * math.pi)) % 1.0
    assert phases[0.0] == pytest.approx(0.6 * 0.45, abs=1e-5)  # 0.5 s at 0.6 of 0.9 Hz
    assert phases[-1.0] == pytest.approx(0.6 * 0.5 * 0.45, abs=1e-5)
    assert phases[0.6] == pytest.approx(0.6 * 1.3 * 0.45, abs=1e-5)
    env.set_activity("walk")  # the walk's mode: its own cadence again
    before = env._phase()
    env.step(np.zeros(7, dtype=np.float32))
    assert env._phase() - before == pytest.approx(0.9 / 30, abs=1e-9)
    with pytest.raises(ValueError, match="GaitConfig.cadence"):
        GaitConfig(clock_hz=0.9, cadence=0.1)


def test_a_start_ramp_grows_the_reference_from_standing():
    """start_ramp_s: at an episode's start the servos track a reference that grows from standing, so with zero
    residuals the joints first move a fraction of what they move without the ramp, then the same gait."""
    from exo2d.presets import WALK

    def joint_travel(ramp_s, steps):
        config = WALK.env_config()
        env = Exo2DEnv(config=dataclasses.replace(config, gait=dataclasses.replace(config.gait,
                                                                                    start_ramp_s=ramp_s)))
        env.reset(seed=0)
        start = np.array(env.step(np.zeros(6, dtype=np.float32))[4]["joint_angles"])
        for _ in range(steps):
            info = env.step(np.zeros(6, dtype=np.float32))[4]
        return float(np.abs(np.array(info["joint_angles"]) - start).max())

    assert joint_travel(5.0, 5) < 0.2 * joint_travel(0.0, 5)
    with pytest.raises(ValueError, match="start_ramp_s"):
        GaitConfig(start_ramp_s=-1.0)


def test_reference_step_sizes_the_stairs_modes_against_the_walk():
    """The one-tread mode for 15 cm stairs lands a 30 cm step about 9 cm higher than the walk; the low one does not."""
    import dataclasses

    from exo2d.activity import ActivityConfig
    from exo2d.body import BodyConfig
    from exo2d.presets import get_preset
    from exo2d.shaping import STAIRS_UP_GAIT, STAIRS_UP_TREAD_GAIT, reference_step

    body = BodyConfig()
    base = GaitConfig(**get_preset("har-walk").env["gait"])  # the walk's final reference, as har-walk has it
    walk = reference_step(base, body)
    tread = reference_step(dataclasses.replace(base, **dict(STAIRS_UP_TREAD_GAIT)), body)
    low = reference_step(dataclasses.replace(base, **dict(STAIRS_UP_GAIT), hip_swing_deg=10.0), body)
    assert walk.length_m == pytest.approx(0.51, abs=0.02)  # the walk's step
    assert tread.length_m == pytest.approx(0.30, abs=0.02) and low.length_m == pytest.approx(0.27, abs=0.02)
    assert 0.07 < tread.landing_height_m - walk.landing_height_m < 0.11
    assert tread.passing_clearance_m - walk.passing_clearance_m > 0.09  # clears a higher nosing as it passes
    assert low.landing_height_m - walk.landing_height_m < 0.03
    assert low.passing_clearance_m - walk.passing_clearance_m < 0.02
    for fields in (STAIRS_UP_GAIT, STAIRS_UP_TREAD_GAIT):  # both are modes ActivityConfig.gaits accepts
        ActivityConfig(activity="stairs_up", gaits=(("stairs_up", fields),))


def test_the_stairs_down_mode_lowers_a_one_tread_step_by_about_a_stair():
    """The descent mode bends the trailing leg as the other foot lands: a 30 cm step landing about 15 cm lower."""
    import dataclasses

    from exo2d.activity import ActivityConfig
    from exo2d.body import BodyConfig
    from exo2d.presets import get_preset
    from exo2d.shaping import STAIRS_DOWN_TREAD_GAIT, reference_leg, reference_step

    body = BodyConfig()
    base = GaitConfig(**get_preset("har-walk").env["gait"])
    walk = reference_step(base, body)
    down_gait = dataclasses.replace(base, **dict(STAIRS_DOWN_TREAD_GAIT))
    down = reference_step(down_gait, body)
    assert down.length_m == pytest.approx(0.28, abs=0.02)
    assert 0.13 < walk.landing_height_m - down.landing_height_m < 0.19
    # the trailing leg at the other's landing (phase 0.5): knee bent about 80 degrees more, hip about 40
    hip, knee, _ = reference_leg(0.5, down_gait)
    walk_hip, walk_knee, _ = reference_leg(0.5, dataclasses.replace(down_gait, descent_knee_deg=0.0))
    assert math.degrees(walk_knee - knee) == pytest.approx(80 * 0.93, abs=2)
    assert math.degrees(hip - walk_hip) == pytest.approx(40 * 0.93, abs=1)
    assert reference_leg(0.0, down_gait) == pytest.approx(reference_leg(0.0, dataclasses.replace(
        down_gait, descent_knee_deg=0.0)), abs=1e-3)  # the landing leg itself is the walk's
    ActivityConfig(activity="stairs_down", gaits=(("stairs_down", STAIRS_DOWN_TREAD_GAIT),))
    # with its foot flat, the descent mode's trailing leg (phase 0.47) has its hip far behind the heel and the pelvis
    # past a fall's 45 degrees; dorsiflexed in the same bump and bent only as far as the ankle's 20 degrees allow,
    # the hip stays over the foot, 5 cm lower than standing
    from exo2d.shaping import flat_foot_stance
    squat = flat_foot_stance(0.47, down_gait, body)
    assert squat.hip_ahead_m < -body.heel_length - 0.3 and squat.pelvis_back_deg > 45
    level = flat_foot_stance(0.47, dataclasses.replace(down_gait, descent_knee_deg=33.0, descent_ankle_deg=18.0), body)
    assert abs(level.hip_ahead_m) < 0.01 and abs(level.pelvis_back_deg) < 10
    assert body.thigh_length + body.shank_length - level.hip_height_m == pytest.approx(0.05, abs=0.005)
    standing = flat_foot_stance(0.0, GaitConfig(hip_swing_deg=0.0, swing_knee_deg=0.0, swing_ankle_deg=0.0), body)
    assert standing.hip_height_m == pytest.approx(0.8, abs=0.02) and abs(standing.hip_ahead_m) < 0.05
    # landing_plantar_deg lands the foot toes down, and is gone by mid-stance
    toes_down = dataclasses.replace(down_gait, landing_plantar_deg=25.0)
    assert math.degrees(reference_leg(0.0, down_gait)[2] - reference_leg(0.0, toes_down)[2]) == pytest.approx(
        25.0, abs=1.0)
    assert reference_leg(0.35, toes_down) == pytest.approx(reference_leg(0.35, down_gait), abs=1e-3)
    assert reference_step(toes_down, body).landing_height_m < down.landing_height_m - 0.02  # the toe reaches down
    # descent_ankle_deg dorsiflexes the trailing ankle in the same bump, and moves nothing else
    leaning = dataclasses.replace(down_gait, descent_ankle_deg=20.0)
    assert math.degrees(reference_leg(0.47, leaning)[2] - reference_leg(0.47, down_gait)[2]) == pytest.approx(20.0)
    assert reference_leg(0.47, leaning)[:2] == reference_leg(0.47, down_gait)[:2]
    assert reference_leg(0.0, leaning) == pytest.approx(reference_leg(0.0, down_gait), abs=1e-3)
