"""HAR-aware walking: terrains, the activity one-hot, the HAR reward's measures, IMU in the loop, the PD baseline,
compare."""

import dataclasses
import json
import math

import numpy as np
import pymunk
import pytest

from exo2d.activity import ACTIVITIES, TERRAIN_OF, ActivityConfig, activity_of_label
from exo2d.baseline import PDConfig, PDWalker, pd_env_options
from exo2d.env import EnvConfig, Exo2DEnv, mirrored_name, observation_names
from exo2d.errors import Exo2DError
from helpers import exo2d_cli
from exo2d.har_reward import (HARRewardConfig, grounded_span, har_reward_terms, metabolic_proxy, stability_margin_cm,
                              support_base, zero_moment_point)
from exo2d.policies import load_policy
from exo2d.presets import env_config_from_dict, env_config_to_dict, get_preset
from exo2d.reward import RewardConfig
from exo2d.terrain import Terrain


# -- terrain geometry ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind, x, height", [
    ("flat", 3.0, 0.0),
    ("stairs_up", 0.99, 0.0),      # the level lead-in
    ("stairs_up", 1.0, 0.05),      # the first riser is at feature_start_m
    ("stairs_up", 1.79, 0.10),     # second tread
    ("stairs_down", 1.5, -0.10),
    ("slope", 2.0, math.tan(math.radians(5.0))),
])
def test_terrain_heights(kind, x, height):
    course = Terrain(kind=kind).course()
    assert course.height_at(x) == pytest.approx(height, abs=1e-9)


def test_stairs_level_off_after_their_length():
    t = Terrain(kind="stairs_up", feature_length_m=2.0)
    course = t.course()
    assert course.height_at(50.0) == pytest.approx(t.step_rise_m * 5)


def test_a_switch_keeps_the_ground_continuous_and_the_shapes_follow_the_profile():
    space = pymunk.Space()
    course = Terrain(kind="stairs_up").course()
    course.add_to(space)
    before = course.height_at(3.05)
    course.switch("stairs_down", 3.05)
    assert course.height_at(3.05) == pytest.approx(before - 0.05)  # the first stair down starts right there
    assert course.height_at(3.05 - 1e-6) == pytest.approx(before)
    # every static segment lies on the drawn profile
    profile = course.profile(-1.0, 30.0)
    for shape in space.shapes:
        for x, y in (shape.a, shape.b):
            if -1.0 < x < 30.0:
                assert np.min(np.hypot(profile[:, 0] - x, profile[:, 1] - y)) < 1e-9


def test_a_box_dropped_on_a_stair_rests_on_its_tread():
    space = pymunk.Space()
    space.gravity = (0, -9.81)
    course = Terrain(kind="stairs_up").course()
    course.add_to(space)
    body = pymunk.Body(1.0, pymunk.moment_for_box(1.0, (0.1, 0.1)))
    body.position = (1.6, 0.5)  # above the second tread (0.10 m high)
    shape = pymunk.Poly.create_box(body, (0.1, 0.1))
    shape.friction = 1.0
    space.add(body, shape)
    for _ in range(600):
        space.step(1 / 240)
    # Pymunk lets shapes overlap by a few mm (Space.collision_slop is 0.1 in its units; exo2d keeps the default)
    assert body.position.y == pytest.approx(0.10 + 0.05, abs=6e-3)


def test_bad_terrain_values_are_refused():
    with pytest.raises(ValueError, match="kind"):
        Terrain(kind="ice")
    with pytest.raises(ValueError, match="step_run_m"):
        Terrain(step_run_m=0.0)


# -- the activity in the env --------------------------------------------------------------------


def activity_env(**overrides):
    return Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk"), **overrides))


def test_the_one_hot_shows_the_label_and_nothing_else_changes():
    env = activity_env()
    names = env.observation_names
    assert names[-5:] == tuple(f"activity_{a}" for a in ACTIVITIES)
    assert env.observation_space.shape == (len(names),) == (39,)
    obs, info = env.reset(seed=0)
    assert info["activity"] == "walk" and obs[-5:].tolist() == [1, 0, 0, 0, 0]
    env.set_label("stairs_up")
    told = env.observation()
    assert told[-5:].tolist() == [0, 1, 0, 0, 0]
    assert np.array_equal(told[:-5], obs[:-5])
    assert env.activity == "walk" and env.course.kind == "flat"  # the label is not the truth


def test_without_activities_the_observation_is_the_case_reports():
    assert observation_names(EnvConfig()) == observation_names(EnvConfig(activity=ActivityConfig(activity=None)))
    assert len(observation_names(EnvConfig())) == 34


def test_reset_picks_the_terrain_of_the_activity():
    env = activity_env()
    for activity, kind in (("stairs_up", "stairs_up"), ("stand", "flat"), ("slope", "slope"), ("sitting_down", "flat")):
        obs, info = env.reset(seed=0, options={"activity": activity})
        assert env.course.kind == kind
        assert obs[-5 + ACTIVITIES.index(activity_of_label(activity))] == 1.0


def test_set_activity_lays_the_new_ground_ahead_of_the_front_foot():
    env = activity_env()
    env.reset(seed=0)
    front = float(np.max(np.asarray(env.biped.state().joints)[:, 2, 0]))
    env.set_activity("stairs_up")
    start = env.course.sections[-1].x0
    assert start == pytest.approx(front + env.config.activity.terrain_lead_m)
    assert env.course.height_at(start - 0.01) == 0.0 and env.course.height_at(start + 0.01) == pytest.approx(0.05)
    assert env.activity == "stairs_up" and env.observation()[-4] == 1.0


def test_a_change_to_walking_on_the_stairs_lays_the_landing_under_the_front_foot():
    env = activity_env()
    env.reset(seed=0)
    ankle = float(np.max(np.asarray(env.biped.state().joints)[:, 2, 0]))
    env.course.switch("stairs_up", ankle - 0.75)  # the geometry of a walker partway up the stairs (no step taken)
    env.set_activity("stairs_up")  # already on them: nothing new laid
    tread = env.course.height_at(ankle)
    assert tread > 0 and env.course.height_at(ankle + 0.3) > tread
    env.set_activity("walk")
    landing = env.course.sections[-1]
    assert landing.kind == "flat" and landing.x0 == pytest.approx(ankle)  # level_lead_m: 0
    assert landing.y0 == pytest.approx(tread) and env.course.height_at(ankle + 1.0) == pytest.approx(tread)
    env.set_activity("stairs_down")
    assert env.course.sections[-1].x0 == pytest.approx(ankle + env.config.activity.terrain_lead_m)  # stairs: 0.3 m


def test_random_activities_change_every_period():
    env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="random", period_s=1.0), max_episode_seconds=3.5,
                                    fall_height=-5.0, fall_tilt_deg=179.0))  # nothing ends it early
    env.reset(seed=3)
    seen = [env.activity]
    for _ in range(int(3.5 * 30)):
        _, _, terminated, truncated, info = env.step(np.zeros(6))
        if info["activity"] != seen[-1]:
            seen.append(info["activity"])
            assert info["time"] == pytest.approx(len(seen) - 1, abs=1e-9)
        if terminated or truncated:
            break
    assert len(seen) >= 3 and all(a != b for a, b in zip(seen, seen[1:]))


def test_with_a_change_label_delay_each_change_is_told_late():
    delay = (0.3, 0.6)
    activity = ActivityConfig(activity="random", period_s=1.0, change_label_delay_s=delay)
    env = Exo2DEnv(config=EnvConfig(activity=activity, max_episode_seconds=3.5, fall_height=-5.0, fall_tilt_deg=179.0))
    env.reset(seed=3)
    walk = list(env.observation_names).index("activity_walk")
    changed, told = [(env.activity, 0.0)], [(env.label, 0.0)]  # (activity, from when), in order
    for _ in range(int(3.5 * 30)):
        obs, _, terminated, truncated, info = env.step(np.zeros(6))
        for seen, now in ((changed, info["activity"]), (told, info["activity_label"])):
            if now != seen[-1][0]:
                seen.append((now, info["time"]))
        assert (obs[walk] == 1.0) == (info["activity_label"] == "walk")  # the observation shows the label
        if terminated or truncated:
            break
    assert [a for a, _ in told] == [a for a, _ in changed][:len(told)]  # every change told, in turn
    late = [t_told - t_change for (_, t_change), (_, t_told) in zip(changed[1:], told[1:])]
    assert len(late) >= 2 and all(delay[0] - 0.04 <= d <= delay[1] + 0.04 for d in late), late
    assert len({round(d, 2) for d in late}) > 1  # drawn per change
    with pytest.raises(ValueError, match="change_label_delay_s"):
        ActivityConfig(activity="random", change_label_delay_s=(0.6, 0.3))
    with pytest.raises(Exo2DError, match="change_label_delay_s.*period_s > 0"):
        ActivityConfig(activity="random", period_s=0.0, change_label_delay_s=(0.3, 0.6))


def test_with_walk_first_each_episode_walks_then_changes_once():
    activity = ActivityConfig(activity="random", choices=("stairs_up", "slope"), period_s=0.0, walk_first_s=(1.0, 2.0),
                              change_label_delay_s=(0.3, 0.5))
    env = Exo2DEnv(config=EnvConfig(activity=activity, max_episode_seconds=4.0, fall_height=-5.0, fall_tilt_deg=179.0))
    drawn, changes = set(), []
    for seed in range(4):
        env.reset(seed=seed)
        assert (env.activity, env.label, env.course.kind) == ("walk", "walk", "flat")
        seen = [("walk", "walk", 0.0)]
        for _ in range(int(4.0 * 30)):
            _, _, terminated, truncated, info = env.step(np.zeros(6))
            if (info["activity"], info["activity_label"]) != seen[-1][:2]:
                seen.append((info["activity"], info["activity_label"], info["time"]))
            if terminated or truncated:
                break
        (_, _, _), (new, told, changed), (_, said, at) = seen  # walk; the change, told late; then told
        assert told == "walk" and said == new and new in ("stairs_up", "slope")
        assert 1.0 - 1e-9 <= changed <= 2.0 + 0.04 and 0.3 - 0.04 <= at - changed <= 0.5 + 0.04
        assert [section.kind for section in env.course.sections] == ["flat", TERRAIN_OF[new]]  # laid at the change
        drawn.add(new)
        changes.append(changed)
    assert len(set(changes)) > 1  # the walk's length drawn per episode
    shared = Exo2DEnv(config=EnvConfig(activity=dataclasses.replace(activity, walk_first_share=0.5)))
    starts = []
    for seed in range(12):
        shared.reset(seed=seed)
        starts.append(shared.activity)
    assert 0 < starts.count("walk") < len(starts) and set(starts) <= {"walk", "stairs_up", "slope"}
    assert shared.reset(seed=3)[0].tolist() == Exo2DEnv(config=shared.config).reset(seed=3)[0].tolist()
    with pytest.raises(Exo2DError, match="walk_first_s.*must not hold walk"):
        ActivityConfig(activity="random", walk_first_s=(1.0, 2.0))
    with pytest.raises(Exo2DError, match="walk_first_s.*activity='random'"):
        ActivityConfig(activity="stairs_up", walk_first_s=(1.0, 2.0))


def test_the_speed_emphasis_scales_the_forward_term_and_stand_stops_the_speed_line():
    base = dict(min_speed_mps=0.5, min_speed_grace_s=0.0, alternate_legs=False, action_mode="position",
                reward=RewardConfig(forward_signed=True))
    infos = {}
    for activity in ("walk", "stairs_up", "stand"):  # the stairs begin 1 m ahead: the first step is on level ground
        env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity=activity), **base))
        env.reset(seed=0)
        infos[activity] = env.step(np.zeros(6))[4]
    forward = {a: i["reward_terms"]["forward"] for a, i in infos.items()}
    assert forward["walk"] != 0.0
    assert forward["stairs_up"] == pytest.approx(0.6 * forward["walk"])   # Emphasis(speed=0.6)
    assert forward["stand"] == 0.0
    assert infos["walk"]["too_slow"] and not infos["stand"]["too_slow"]    # no speed line in the stand task


def _speed_terms_at_1_mps(walk_emphasis=None):
    """The reward terms of a step at 1 m/s in the walk activity, with ``walk_emphasis`` (None: the default)."""
    from exo2d.activity import _default_emphasis

    emphasis = tuple((name, walk_emphasis if name == "walk" and walk_emphasis is not None else e)
                     for name, e in _default_emphasis())
    env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk", emphasis=emphasis),
                                    reward_model="both", alternate_legs=False, action_mode="position",
                                    reward=RewardConfig(forward_per_second=True, forward_signed=True)))
    env.reset(seed=0)
    for body in env.biped._bodies:
        body.velocity = (1.0, 0.0)  # well above the caps below
    return env.step(np.zeros(6))[4]["reward_terms"]


def test_a_speed_cap_of_an_activity_caps_both_speed_terms():
    from exo2d.activity import Emphasis

    free, capped = _speed_terms_at_1_mps(), _speed_terms_at_1_mps(Emphasis(1.0, 0.5, 0.05))
    assert free["forward"] > 20 * 0.05 and free["v_forward"] > 0.5
    assert capped["forward"] == pytest.approx(20.0 * 0.05)  # C_fwd * cap
    assert capped["v_forward"] == pytest.approx(0.05)       # w1 * cap


def test_an_over_cap_cost_of_an_activity_costs_in_both_speed_terms():
    from exo2d.activity import Emphasis

    costly = _speed_terms_at_1_mps(Emphasis(1.0, 0.5, 0.05, 1.0))
    assert costly["forward"] < 0.0 and costly["v_forward"] < 0.0  # well above the cap costs
    with pytest.raises(ValueError, match="over_cap_cost.*speed_cap_mps"):
        Emphasis(over_cap_cost=1.0)


def test_an_activity_policy_config_survives_json():
    config = get_preset("har-walk").env_config()
    again = env_config_from_dict(json.loads(json.dumps(env_config_to_dict(config))))
    assert again == config


def test_bad_activity_values_are_refused():
    with pytest.raises(ValueError, match="activity"):
        ActivityConfig(activity="running")
    with pytest.raises(ValueError, match="reward_model"):
        EnvConfig(reward_model="mine")
    env = Exo2DEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="activity"):
        env.set_activity("walk")


STAIR_MODE = (("stairs_up", (("swing_hip_deg", 20.0), ("landing_knee_deg", 45.0))),)


def test_the_label_selects_the_reference_gait_of_its_mode():
    from exo2d.shaping import GaitConfig, reference_pose

    gait = GaitConfig(clock_hz=0.9)
    env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk", gaits=STAIR_MODE), gait=gait,
                                    action_mode="residual", alternate_legs=False, switch_rule="clock"))
    env.reset(seed=0)
    walking = reference_pose(0.0, gait)
    assert reference_pose(0.0, env._reference) == walking
    env.set_label("stairs_up")  # told stairs: the stair mode, on level ground still
    stairs = reference_pose(0.0, env._reference)
    assert stairs[0] > walking[0] + 0.3 and stairs[1] < walking[1] - 0.6  # hip flexed more, knee bent at landing
    assert env.course.kind == "flat"
    env.set_activity("stairs_down")  # a mode-less activity: back to the walking reference
    assert reference_pose(0.0, env._reference) == walking
    env.reset(seed=0, options={"activity": "stairs_up"})
    assert reference_pose(0.0, env._reference) == stairs


def test_a_new_mode_blends_in_over_its_blend_time():
    from exo2d.shaping import GaitConfig, reference_pose

    gait = GaitConfig(clock_hz=0.9)
    env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk", gaits=STAIR_MODE, mode_blend_s=1.0),
                                    gait=gait, action_mode="residual", alternate_legs=False, switch_rule="clock"))
    env.reset(seed=0, options={"activity": "stairs_up"})  # from standing: the mode comes in from the walking one
    stairs = env._reference
    t = 0.3
    walking_pose, stairs_pose = reference_pose(t * 0.9, gait), reference_pose(t * 0.9, stairs)
    blended = env._reference_pose(t)
    assert blended == pytest.approx(tuple(w + 0.3 * (s - w) for w, s in zip(walking_pose, stairs_pose)))
    assert env._reference_pose(1.0) == reference_pose(0.9, stairs)


def test_the_mode_changes_what_the_servos_are_sent():
    from exo2d.shaping import GaitConfig

    def first_step_angles(label):
        env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk", gaits=STAIR_MODE),
                                        gait=GaitConfig(clock_hz=0.9), action_mode="residual", alternate_legs=False,
                                        switch_rule="clock"))
        env.reset(seed=0)
        env.set_label(label)
        for _ in range(3):
            env.step(np.zeros(6))
        return np.asarray(env.biped.state().joint_angles)

    assert not np.allclose(first_step_angles("walk"), first_step_angles("stairs_up"), atol=1e-3)


def test_gait_modes_are_checked_by_name_and_survive_json():
    with pytest.raises(ValueError, match="unknown activity 'escalator'"):
        ActivityConfig(activity="walk", gaits=(("escalator", ()),))
    with pytest.raises(ValueError, match="no field 'hip_swing'"):
        ActivityConfig(activity="walk", gaits=(("stairs_up", (("hip_swing", 1.0),)),))
    with pytest.raises(ValueError, match="no field 'clock_hz'"):
        ActivityConfig(activity="walk", gaits=(("stairs_up", (("clock_hz", 2.0),)),))
    with pytest.raises(ValueError, match="twice"):
        ActivityConfig(activity="walk", gaits=STAIR_MODE + STAIR_MODE)
    with pytest.raises(ValueError, match="each entry"):
        ActivityConfig(activity="walk", gaits=(("stairs_up", 3),))
    config = EnvConfig(activity=ActivityConfig(activity="walk", gaits=STAIR_MODE))
    assert env_config_from_dict(json.loads(json.dumps(env_config_to_dict(config)))) == config


# -- the HAR paper's reward ---------------------------------------------------------------------


def test_zmp_of_a_body_at_rest_is_under_its_centre_of_mass():
    positions = np.array([[0.1, 1.0], [0.3, 0.5]])
    masses = np.array([1.0, 3.0])
    zmp = zero_moment_point(positions, np.zeros((2, 2)), masses, np.ones(2), np.zeros(2), ground_y=0.0)
    assert zmp == pytest.approx((0.1 * 1 + 0.3 * 3) / 4)


def test_zmp_moves_back_when_the_body_accelerates_forward():
    # a point mass 1 m up accelerating at a: x_zmp = x - a * h / g
    zmp = zero_moment_point(np.array([[0.0, 1.0]]), np.array([[0.981, 0.0]]), np.ones(1), np.zeros(1), np.zeros(1), 0.0)
    assert zmp == pytest.approx(-0.1)


def test_stability_margin_by_hand():
    base = support_base([(-0.05, 0.17)])
    assert base == (-0.05, 0.17)
    assert stability_margin_cm(0.0, base, clip_cm=10) == pytest.approx(5.0)
    assert stability_margin_cm(0.20, base, clip_cm=10) == pytest.approx(-3.0)
    assert stability_margin_cm(0.06, base, clip_cm=5) == 5.0
    assert stability_margin_cm(math.nan, base) == -3.0
    assert stability_margin_cm(0.0, support_base([])) == -3.0


def test_a_sole_is_held_only_where_there_is_ground_under_it():
    flat, step = (lambda x: 0.0), (lambda x: 0.0 if x < 0.10 else -0.15)  # a stair's edge at x = 0.10
    assert grounded_span((-0.05, 0.0), (0.17, 0.0), flat) == pytest.approx((-0.05, 0.17))
    rear, front = grounded_span((-0.05, 0.0), (0.17, 0.0), step)  # the toe juts out 7 cm past the edge
    assert rear == pytest.approx(-0.05) and 0.08 <= front <= 0.10
    # a foot on its toes: the heel 5 cm up holds nothing
    rear, front = grounded_span((-0.05, 0.05), (0.17, 0.0), flat)
    assert 0.05 <= rear < 0.17 and front == pytest.approx(0.17)
    # touching at one corner only, between two samples: that point of the sole
    assert grounded_span((0.0, 0.03), (0.22, 0.05), flat) == pytest.approx((0.0, 0.0))


def test_ground_support_puts_a_zmp_over_a_stair_edge_outside_the_base():
    env = Exo2DEnv(config=EnvConfig(reward_model="har", activity=ActivityConfig(activity="walk")))
    env.reset(seed=0)
    edge = max(env.step(np.zeros(6))[4]["ankles"][:, 0]) + 0.05  # the front toe 12 cm past it
    measured = {}
    for ground_support in (False, True):
        env = Exo2DEnv(config=EnvConfig(reward_model="har", har_reward=HARRewardConfig(ground_support=ground_support),
                                        terrain=Terrain(kind="stairs_down", step_rise_m=0.15, feature_start_m=edge)))
        env.reset(seed=0)
        for _ in range(3):
            _, _, _, _, info = env.step(np.zeros(6))
        measured[ground_support] = info
    sole, ground = measured[False], measured[True]
    assert sole["zmp_x"] == pytest.approx(ground["zmp_x"])  # the same motion: only the measure differs
    assert sole["support_base"][1] > edge + 0.1 and ground["support_base"][1] <= edge
    assert sole["support_base"][0] == pytest.approx(ground["support_base"][0])
    assert edge < ground["zmp_x"] < sole["support_base"][1]  # over the drop: stable by the sole, not by the ground
    assert sole["stability_cm"] > 0 > ground["stability_cm"]


def test_a_sole_over_a_drop_is_measured_and_costs_its_length():
    from exo2d.har_reward import sole_over_drop_m
    from exo2d.shaping import GaitConfig, r_foothold

    flat, step = (lambda x: 0.0), (lambda x: 0.0 if x < 0.10 else -0.15)  # a stair's edge at x = 0.10
    slope = lambda x: -x * math.tan(math.radians(10.0))  # noqa: E731
    assert sole_over_drop_m((-0.05, 0.0), (0.17, 0.0), flat) == 0.0
    assert sole_over_drop_m((-0.05, 0.0), (0.17, 0.0), slope) == 0.0  # a slope is no drop
    over = sole_over_drop_m((-0.05, 0.0), (0.17, 0.0), step)  # the toe 7 cm out past the edge
    assert 0.05 <= over <= 0.09
    assert sole_over_drop_m((-0.05, 0.05), (0.17, 0.0), flat) == 0.0  # a heel lifted at push-off is not over a drop
    assert sole_over_drop_m((0.12, 0.3), (0.34, 0.3), step) == 0.0  # in the air: stands on nothing
    config = GaitConfig(foothold_weight=50.0)
    assert r_foothold([over, 0.1], [1.0, 0.0], config) == pytest.approx(-50.0 * over)  # only the feet down count
    # in the env: the front toe 12 cm out past a stair's edge costs, on level ground nothing does
    env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk")))
    env.reset(seed=0)
    edge = max(env.step(np.zeros(6))[4]["ankles"][:, 0]) + 0.05
    costs = {}
    for kind in ("flat", "stairs_down"):
        env = Exo2DEnv(config=EnvConfig(gait=config, terrain=Terrain(kind=kind, step_rise_m=0.15,
                                                                      feature_start_m=edge)))
        env.reset(seed=0)
        for _ in range(3):
            _, reward, _, _, info = env.step(np.zeros(6))
        costs[kind] = info["reward_terms"]["foothold"]
        assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert costs["flat"] == 0.0
    assert -50.0 * 0.14 <= costs["stairs_down"] <= -50.0 * 0.08


def test_har_reward_terms_are_eq_10():
    terms = har_reward_terms(1.2, 5.1, 4.5, HARRewardConfig())
    assert sum(terms.values()) == pytest.approx(1.0 * 1.2 - 0.5 * 5.1 + 0.8 * 4.5)
    assert metabolic_proxy(70.0, 35.0, 0.5) == pytest.approx(4.0)


def test_the_env_measures_and_the_har_reward_sum_up():
    env = Exo2DEnv(config=EnvConfig(reward_model="har", activity=ActivityConfig(activity="walk")))
    env.reset(seed=0)
    for _ in range(5):
        _, reward, _, _, info = env.step(np.zeros(6))
    assert set(info["reward_terms"]) == {"v_forward", "metabolic", "stability"}
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    assert info["metabolic_w_per_kg"] >= 0.0 and info["joint_work_j"] >= 0.0
    # standing on both feet: the ZMP is inside the support base
    assert info["support_base"][0] < info["zmp_x"] < info["support_base"][1]
    assert info["stability_cm"] > 0


def test_pushing_costs_work():
    env = Exo2DEnv(measure_effort=True, alternate_legs=False)
    env.reset(seed=0)
    _, _, _, _, still = env.step(np.zeros(6))
    _, _, _, _, pushing = env.step(np.full(6, 0.8))
    assert still["joint_work_j"] == 0.0 and pushing["joint_work_j"] > 1.0


# -- IMU in the loop ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def har_model():
    from exo2d.har import HARModel
    from exo2d.policies import bundled_har_model

    return HARModel.load(bundled_har_model())


def test_a_label_appears_exactly_when_its_window_completes(har_model):
    from exo2d.har_loop import HARInTheLoop
    from exo2d.imu import schedule_recording

    recording = schedule_recording((("walking", 4.0), ("stairs_up", 6.0)), subject=8, seed=2)
    env = HARInTheLoop(Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk"), max_episode_seconds=10.0,
                                                 fall_height=-5.0, fall_tilt_deg=179.0)),  # nothing ends it early
                       recording, har_model, labels="har", initial_label="stand")
    obs, info = env.reset(seed=0)
    assert info["told_activity"] == "stand" and obs[-1] == 1.0
    n, step = har_model.windows.window, har_model.windows.step
    times = recording.times - recording.times[0]
    told, k = "stand", 0
    while True:
        obs, _, terminated, truncated, info = env.step(np.zeros(6))
        t = info["time"]
        for event in info["har_events"]:
            complete = times[k * step + n - 1]
            assert complete <= t + 1e-9 < complete + 1.0 / 30.0  # classified the first step it was complete
            told = activity_of_label(event.predicted)
            k += 1
        assert info["told_activity"] == told  # the label changes only when a window completes
        assert obs[-5 + ACTIVITIES.index(told)] == 1.0
        if terminated or truncated:
            break
    first_complete = times[n - 1]
    assert env.events[0].time_s == pytest.approx(math.ceil(first_complete * 30 - 1e-9) / 30)
    assert [e.window_start_s for e in env.events] == pytest.approx([times[k * step] for k in range(len(env.events))])
    # the terrain followed the ground truth at 4 s
    assert env.unwrapped.activity == "stairs_up" and env.unwrapped.course.kind == "stairs_up"


@pytest.mark.slow  # three episodes of 9 s
def test_a_label_the_policy_has_no_mode_for_leaves_it_told_what_it_was():
    """A sit-to-stand label for a policy trained on walk, stairs and slopes (its ActivityConfig.choices): the mode
    switch keeps the last mode; the events keep the HAR model's label. With a mode for it, it is told."""
    from exo2d.har import HARModel
    from exo2d.har_loop import HARInTheLoop
    from exo2d.har_stream import StreamConfig
    from exo2d.imu import schedule_recording
    from exo2d.policies import bundled_har_model

    recording = schedule_recording((("walking", 3.0), ("sitting_down", 3.0), ("stairs_up", 3.0)), subject=8, seed=2)
    still = dict(max_episode_seconds=9.0, fall_height=-5.0, fall_tilt_deg=179.0)  # nothing ends it early

    def told(labels, modes=None, har_model=None, stream=None):
        env = HARInTheLoop(Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk"), **still)), recording,
                           har_model, labels=labels, modes=modes, stream=stream)
        env.reset(seed=0)
        seen = []
        while True:
            _, _, terminated, truncated, info = env.step(np.zeros(6))
            seen.append((info["time"], info["true_activity"], info["told_activity"]))
            if terminated or truncated:
                return seen, env.events

    seen, _ = told("truth")  # the env's choices: walk, stairs up and down, slope
    assert {t for _, true, t in seen if true == "stand"} == {"walk"}
    assert seen[-1][2] == "stairs_up" and "stand" not in {t for _, _, t in seen}
    seen, _ = told("truth", modes=ActivityConfig.choices + ("stand",))
    assert {t for _, true, t in seen if true == "stand"} == {"stand"}
    streamed, events = told("har", har_model=HARModel.load(bundled_har_model("svm-stream")),
                            stream=StreamConfig(hop_s=0.2, votes=3))
    assert any(activity_of_label(e.predicted) == "stand" for e in events)  # the HAR model says so ...
    assert "stand" not in {t for _, _, t in streamed}                      # ... and the policy is not told it
    assert streamed[-1][2] == "stairs_up"
    with pytest.raises(Exo2DError, match="modes must name one or more of"):
        HARInTheLoop(Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk"))), recording, None,
                     labels="truth", modes=("sitting",))


def test_a_streamed_label_comes_every_hop_and_is_the_streaming_classifiers(har_model):
    from exo2d.har_loop import HARInTheLoop
    from exo2d.har_stream import StreamConfig, stream
    from exo2d.imu import schedule_recording

    recording = schedule_recording((("walking", 4.0), ("stairs_up", 6.0)), subject=8, seed=2)
    config = StreamConfig(hop_s=0.2, votes=3)
    env = HARInTheLoop(Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="walk"), max_episode_seconds=10.0,
                                                 fall_height=-5.0, fall_tilt_deg=179.0)),
                       recording, har_model, labels="har", initial_label="stand", stream=config)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(6))
        for event in info["har_events"]:
            assert info["told_activity"] == activity_of_label(env.events[-1].predicted)
        done = terminated or truncated
    expected = stream(har_model, recording, config)
    assert [e.predicted for e in env.events] == [label.label for label in expected]
    assert np.diff([e.window_start_s for e in env.events]) == pytest.approx(0.2)  # a window every hop
    assert env.events[0].time_s - recording.times[har_model.windows.window - 1] < 1.0 / 30.0 + 1e-9


def test_the_wrapper_refuses_an_env_without_activities(har_model):
    from exo2d.errors import Exo2DError
    from exo2d.har_loop import HARInTheLoop
    from exo2d.imu import schedule_recording

    with pytest.raises(Exo2DError, match="activity"):
        HARInTheLoop(Exo2DEnv(), schedule_recording((("walking", 3.0),)), har_model)


# -- the PD baseline ----------------------------------------------------------------------------


@pytest.mark.slow
def test_the_pd_baseline_walks_10_s_on_flat_ground():
    config = env_config_from_dict({**pd_env_options(), "activity": ActivityConfig(activity="walk",
                                                                                  in_observation=False),
                                   "max_episode_seconds": 10.0})
    env = Exo2DEnv(config=config)
    walker = PDWalker(env.observation_names, config.control_hz)
    obs, info = env.reset(seed=0)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(walker(obs))
        done = terminated or truncated
    assert truncated and not info["fell"] and info["time"] == pytest.approx(10.0)
    assert info["distance"] > 2.0


def test_the_pd_baseline_needs_a_gait_clock():
    with pytest.raises(ValueError, match="gait clock"):
        PDWalker(observation_names(EnvConfig()))
    with pytest.raises(ValueError, match="finite"):
        PDConfig(clock_hz=math.nan)


# -- the commands -------------------------------------------------------------------------------


run = exo2d_cli  # the command in this process (tests/helpers.py)


@pytest.mark.slow
def test_compare_runs_end_to_end_and_its_json_has_every_row():
    result = run("compare", "--episodes", "1", "--seconds", "1.5", "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert {(r["controller"], r["activity"]) for r in data["rows"]} == {
        (c, a) for c in ("pd", "rl", "har-rl") for a in ("walk", "stairs_up", "stairs_down", "slope", "slope_down")}
    config = data["config"]
    assert (config["stair_rise_m"], config["stair_run_m"], config["slope_deg"]) == (0.15, 0.30, 10.0)
    assert config["hop_s"] == 0.2 and data["models"] == {"rl": "stairs-blind", "har-rl": "stairs", "har": "svm-stream"}
    for row in data["rows"]:
        assert set(row) >= {"controller", "activity", "speed_mps", "metabolic_j_per_kg", "stability_cm", "fall_rate",
                            "adaptation_s",
                            "step_length_symmetry_pct", "step_time_symmetry_pct", "double_support_fraction",
                            "flight_fraction", "step_through"}
        assert row["metabolic_j_per_kg"] > 0 and 0.0 <= row["fall_rate"] <= 1.0
        assert row["fall_rate_ci"][0] <= row["fall_rate"] <= row["fall_rate_ci"][1]
    assert [c["controller"] for c in data["course"]] == ["pd", "rl", "har-rl"]
    assert [tuple(pair) for pair in config["course"]] == [("walking", 5.0), ("stairs_up", 8.0), ("walking", 3.0),
                                                          ("stairs_down", 8.0), ("walking", 4.0)]
    for entry in data["course"]:
        assert sum(entry["falls_by_section"]) == entry["fell"] == entry["episodes"] - entry["finished"]
        assert len(entry["falls_by_section"]) == 5 and entry["distance_m"] > 0


@pytest.mark.slow
def test_the_course_counts_each_fall_in_the_section_it_came_in():
    """Real physics: the PD walker walks 3 s of level ground, then falls on 15 cm stairs, in every episode. Told the
    paper's label (``hop_s=None``: one per window step): the streamed 0.64 s label can say stairs for a moment on
    level ground, and the PD walker obeys it (7 % of the compare's walks fall so)."""
    from dataclasses import asdict

    from exo2d.compare import CompareConfig, load_controllers, markdown_tables, run_course

    pd = load_controllers()[0]
    config = CompareConfig(episodes=2, hop_s=None, course=(("walking", 3.0), ("stairs_up", 8.0)))
    entry = run_course(pd, config)
    assert entry["controller"] == "pd" and entry["episodes"] == 2
    assert entry["falls_by_section"] == [0, 2] and entry["fell"] == 2 and entry["finished"] == 0
    assert entry["distance_m"] > 1.0  # it walked the level part before the stairs
    text = markdown_tables({"rows": [], "adaptation": [], "course": [entry], "config": asdict(config)})
    assert "Transition course (walking 3 s, stairs_up 8 s; one episode each):" in text
    assert "| pd | 2/2 | 0 / 2 |" in text


def test_compare_can_stream_the_har_label_every_hop():
    """Real physics and the shipped SVMs: by default the 0.64 s svm-stream model streamed every 0.2 s; with no hop,
    as the paper, the 2.56 s svm model's label every window step (1.28 s)."""
    from dataclasses import asdict

    from exo2d.compare import CompareConfig, _har_model_or_bundled, _run, default_har_model, load_controllers, \
        markdown_tables
    from exo2d.imu import schedule_recording

    assert CompareConfig().hop_s == 0.2 and default_har_model() == "svm-stream"
    assert default_har_model(CompareConfig(hop_s=None)) == "svm"
    pd = load_controllers()[0]
    gaps = {}
    for hop, window in ((None, 128), (0.2, 32)):
        config = CompareConfig(hop_s=hop)  # streamed: the majority of the last 3 labels
        model = _har_model_or_bundled(None, config)
        assert model.windows.window == window
        recording = schedule_recording((("walking", 8.0),), subject=7, seed=1000)
        infos, events = _run(pd, "walk", 5.0, 1000, config, recording, model, labels="har")
        times = np.array([event.time_s for event in events])
        assert times[0] >= model.windows.seconds - 0.05  # never before the first window is complete
        gaps[hop] = np.diff(times)
        assert {i["told_activity"] for i in infos[-10:]} == {"walk"}
    assert gaps[None] == pytest.approx(1.28, abs=0.04) and gaps[0.2] == pytest.approx(0.2, abs=0.04)
    assert CompareConfig(hop_s=0.2, votes=3).stream.votes == 3 and CompareConfig(hop_s=None).stream is None
    text = markdown_tables({"rows": [], "adaptation": [], "config": asdict(CompareConfig(hop_s=0.2))})
    assert "The HAR label streamed: the latest window classified every 0.2 s, the majority of the last 3" in text
    models = {"rl": "stairs-blind", "har-rl": "runs/mine", "har": "svm-stream"}
    text = markdown_tables({"rows": [], "adaptation": [], "config": asdict(CompareConfig()), "models": models})
    assert text.endswith(" Policies: rl `stairs-blind`, har-rl `runs/mine`; HAR model `svm-stream`.")
    with pytest.raises(Exo2DError, match=r"the hop \(--hop\) must be"):
        CompareConfig(hop_s=-1.0)


@pytest.mark.parametrize("course, message", [
    ((), r"CompareConfig.course must list at least 1 \(HAR label, seconds\) pair"),
    ((("flying", 3.0),), r"CompareConfig.course\[0\] must be \(HAR label, seconds\) with a label of walking, "),
    ((("walking", 3.0), ("stairs_up", 0.0)), r"CompareConfig.course\[1\] must be .* 0 < seconds <= 3600, got"),
])
def test_a_bad_course_is_refused_by_name(course, message):
    from exo2d.compare import CompareConfig

    with pytest.raises(Exo2DError, match=message):
        CompareConfig(course=course)
    with pytest.raises(Exo2DError, match="adaptation_schedule must list at least 2"):
        CompareConfig(adaptation_schedule=(("walking", 8.0),))


def test_the_compares_terrain_lead_lays_the_new_ground_that_far_ahead_of_the_front_foot():
    from exo2d.compare import CompareConfig, _evaluation_config, policy_controller

    controller = policy_controller("har-rl", load_policy("har-walk"))
    for lead in (0.3, 1.5):
        env = Exo2DEnv(config=_evaluation_config(controller.env_values, "walk", True, 5.0,
                                                 CompareConfig(terrain_lead_m=lead)))
        env.reset(seed=0)
        for _ in range(10):
            env.step(np.zeros(env.action_space.shape))
        front = max(leg[2][0] for leg in env._state.joints)
        env.set_activity("stairs_up")
        section = env.course.sections[-1]
        assert section.kind == "stairs_up" and section.x0 == pytest.approx(front + lead)
    assert CompareConfig().terrain_lead_m == ActivityConfig().terrain_lead_m  # the env's own by default
    result = run("compare", "--terrain-lead", "-1")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "the terrain lead (--terrain-lead) must be" in result.stderr and "got -1.0" in result.stderr


def test_compare_takes_the_terrain_in_the_users_words_and_refuses_a_bad_one_before_any_work():
    result = run("compare", "--stair-rise", "0.5")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == ("exo2d: error: the stair rise (--stair-rise) must be a finite number > 0 m and "
                                     "<= 0.3 m, got 0.5")


def test_har_walk_on_the_compared_ground_is_the_compares_course_env():
    from exo2d.compare import CompareConfig, _evaluation_config, policy_controller
    from exo2d.har_loop import har_walk_config

    policy = load_policy("har-walk")
    own = har_walk_config(policy, 28.0)
    assert own == policy.env_config.for_evaluation() and own.terrain.step_rise_m == 0.05  # its 5 cm stairs
    building = CompareConfig(stair_rise_m=0.15, stair_run_m=0.3, slope_deg=10.0)
    compared = har_walk_config(policy, 28.0, building)
    controller = policy_controller("har-rl", policy)
    assert compared == _evaluation_config(controller.env_values, "walk", True, 28.0, building)  # the course's env
    assert (compared.terrain.step_rise_m, compared.terrain.step_run_m, compared.terrain.slope_deg) == (0.15, 0.3, 10)
    assert compared.activity.gaits == policy.env_config.activity.gaits and compared.activity.in_observation
    assert compared.activity.terrain_lead_m == building.terrain_lead_m


def test_har_walk_takes_the_compared_ground_in_the_users_words_before_any_work():
    result = run("har-walk", "--stair-rise", "0.1")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == "exo2d: error: --stair-rise, --stair-run and --slope go with --compared"
    result = run("har-walk", "--compared", "--stair-run", "2")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip() == ("exo2d: error: the stair tread (--stair-run) must be a finite number > 0 m and "
                                     "<= 1 m, got 2.0")


@pytest.mark.slow
def test_har_walk_walks_the_compared_course(tmp_path):
    result = run("har-walk", "transition", "--compared", "--seconds", "2", "--seed", "1000")
    assert result.returncode == 0, result.stderr
    assert "through" in result.stdout and "har_transition.csv" in result.stdout


@pytest.mark.slow
def test_har_walk_draws_a_gif(tmp_path):
    from PIL import Image

    out = tmp_path / "har.gif"
    result = run("har-walk", "--seconds", "3", "--gif", str(out))
    assert result.returncode == 0, result.stderr
    assert "windows classified" in result.stdout
    with Image.open(out) as gif:
        assert gif.n_frames >= 40


@pytest.mark.slow
def test_har_walk_walks_the_shipped_transition_course():
    result = run("har-walk", "transition", "--seconds", "2")
    assert result.returncode == 0, result.stderr
    assert "through" in result.stdout and "har_transition.csv" in result.stdout


@pytest.mark.slow
def test_har_walk_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,activity,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z\n0.0,flying,0,0,9.8,0,0,0\n")
    result = run("har-walk", str(bad))
    assert result.returncode == 2 and "row 1" in result.stderr and "flying" in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    result = run("har-walk", "--policy", "walk")
    assert result.returncode == 2 and "without activities" in result.stderr


def test_adaptation_is_never_missing_for_a_controller_that_stayed_up():
    from dataclasses import asdict

    from exo2d.compare import CompareConfig, adaptation_entry, markdown_tables

    settled = adaptation_entry("har-rl", [0.5, 0.7], falls=1, delays=[0.9], episodes=3, latest_s=9.0)
    assert settled["adaptation_s"] == pytest.approx(0.6) and not settled["lower_bound"] and settled["settled"] == 2
    censored = adaptation_entry("rl", [0.5, float("nan")], falls=0, delays=[], episodes=2, latest_s=9.0)
    assert censored["adaptation_s"] == pytest.approx(4.75) and censored["lower_bound"] and censored["settled"] == 1
    assert math.isnan(censored["label_delay_s"])
    fell = adaptation_entry("pd", [], falls=2, delays=[], episodes=2, latest_s=9.0)
    assert math.isnan(fell["adaptation_s"]) and fell["fell"] == 2
    text = markdown_tables({"rows": [], "adaptation": [settled, censored, fell], "config": asdict(CompareConfig())})
    assert "| har-rl | 0.60 ± 0.10 | 2/3 | 1/3 | 0.90 |" in text
    assert "| rl | >= 4.75 ± 4.25 | 1/2 | 0/2 | - |" in text and "| pd | - | 0/2 | 2/2 | - |" in text


def test_the_compare_tables_show_the_step_symmetry():
    from dataclasses import asdict

    from exo2d.compare import CompareConfig, markdown_tables

    row = {"controller": "rl", "activity": "walk", "speed_mps": 1.2, "speed_mps_std": 0.1, "metabolic_j_per_kg": 2.0,
           "metabolic_j_per_kg_std": 0.2, "stability_cm": 1.5, "stability_cm_std": 0.3, "fall_rate": 0.0,
           "step_length_symmetry_pct": 3.4, "step_through": True}
    limp = {**row, "controller": "pd", "step_length_symmetry_pct": None, "step_through": False}
    adaptation = [{"controller": "rl", "adaptation_s": 1.0, "adaptation_std_s": 0.1, "settled": 3, "episodes": 3,
                   "fell": 0, "label_delay_s": float("nan")}]
    text = markdown_tables({"rows": [row, limp], "adaptation": adaptation, "config": asdict(CompareConfig())})
    assert "| step length SI (%) | step-through |" in text
    assert "| 0% | 3 | yes |" in text and "| 0% | - | no |" in text


def test_the_comparison_walks_stairs_and_slopes_at_human_scale():
    from exo2d.baseline import pd_env_options
    from exo2d.compare import CompareConfig, _evaluation_config

    config = CompareConfig(stair_rise_m=0.17, slope_deg=8.0)
    for activity, kind in (("stairs_up", "stairs_up"), ("stairs_down", "stairs_down"), ("slope", "slope"),
                           ("slope_down", "slope")):
        env = Exo2DEnv(config=_evaluation_config(pd_env_options(), activity, False, 5.0, config))
        env.reset(seed=0)
        start = env.config.terrain.feature_start_m
        assert env.course.kind == kind
        if kind.startswith("stairs"):  # 17 cm up or down at the first stair's edge, 30 cm treads
            sign = 1 if kind == "stairs_up" else -1
            assert env.course.height_at(start + 0.01) == pytest.approx(sign * 0.17)
            assert env.course.height_at(start + 0.31) == pytest.approx(sign * 0.34)
        else:  # 8 degrees up, or down
            sign = 1 if activity == "slope" else -1
            assert env.course.height_at(start + 1.0) == pytest.approx(sign * math.tan(math.radians(8.0)))


def test_the_pd_stair_mode_climbs_where_one_gait_stops_at_the_first_stair():
    import dataclasses

    from exo2d.compare import CompareConfig, _evaluation_config
    from exo2d.rollout import run_episode

    def height_reached(config, seed):
        env = Exo2DEnv(config=_evaluation_config(pd_env_options(config), "stairs_up", False, 6.0, CompareConfig()))
        run_episode(env, PDWalker(env.observation_names, env.config.control_hz, config), seed=seed)
        return env.course.height_at(env.distance)

    with_mode, one_gait = PDConfig(), dataclasses.replace(PDConfig(), modes=())
    up = [height_reached(with_mode, seed) for seed in range(3)]
    flat = [height_reached(one_gait, seed) for seed in range(3)]
    assert np.mean(up) >= 0.15 and max(flat) < 0.15, (up, flat)  # 15 cm stairs: at least one up, on average


def test_the_terrain_scan_senses_the_stairs_ahead_and_is_off_by_default():
    blind = EnvConfig(activity=ActivityConfig(activity="stairs_up"))
    assert not any(name.startswith("ground_ahead") for name in observation_names(blind))
    env = Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="stairs_up"), terrain_scan_m=(0.0, 0.5, 1.5)))
    assert env.observation_names[-3:] == ("ground_ahead_+0.00m", "ground_ahead_+0.50m", "ground_ahead_+1.50m")
    obs, _ = env.reset(seed=0)
    x = env.biped.state().pelvis_position[0]
    course = env.course
    assert obs[-3:] == pytest.approx([0.0, course.height_at(x + 0.5) - course.height_at(x),
                                      course.height_at(x + 1.5) - course.height_at(x)], abs=1e-6)
    assert obs[-1] > 0.04  # the first 5 cm stair is within 1.5 m of the start
    with pytest.raises(ValueError, match="terrain_scan_m"):
        EnvConfig(terrain_scan_m=(0.5, 9.0))


def test_the_memory_holds_the_readings_of_k_steps_ago_mirrored_with_the_rest():
    from exo2d.env import MEMORY_ENTRIES, memory_name

    config = get_preset("walk").env_config(memory_steps=(1, 3))
    env = Exo2DEnv(config=config)
    names = env.observation_names
    assert names[-2 * len(MEMORY_ENTRIES):] == tuple(memory_name(n, k) for k in (1, 3) for n in MEMORY_ENTRIES)
    plain = Exo2DEnv(config=get_preset("walk").env_config())
    first, _ = env.reset(seed=3)
    assert first[:len(plain.observation_names)] == pytest.approx(plain.reset(seed=3)[0])  # the rest is unchanged
    now = [names.index(n) for n in MEMORY_ENTRIES]
    for k in (1, 3):  # just after a reset, the past is the reset's reading
        assert first[[names.index(memory_name(n, k)) for n in MEMORY_ENTRIES]] == pytest.approx(first[now])
    walker = load_policy("walk")  # it walks on the observation without the memory
    seen, mirrored = [first], []
    for _ in range(40):  # past the first half stride (0.56 s), where the observation is mirrored
        obs, _, terminated, _, _ = env.step(walker(seen[-1][:len(plain.observation_names)]))
        assert not terminated
        seen.append(obs)
        mirrored.append(env._mirrored)
    assert any(mirrored) and not all(mirrored)
    flip = [names.index(mirrored_name(n)) for n in names]  # the unmirrored observation from a mirrored one
    plain_seen = [o[flip] if m else o for o, m in zip(seen, [False] + mirrored)]
    for t in range(4, len(seen)):
        for k in (1, 3):
            remembered = [names.index(memory_name(n, k)) for n in MEMORY_ENTRIES]
            assert plain_seen[t][remembered] == pytest.approx(plain_seen[t - k][now], abs=1e-6), (t, k)
    with pytest.raises(ValueError, match="memory_steps"):
        EnvConfig(memory_steps=(0,))


def test_the_adaptive_stair_curriculum_raises_the_stairs_after_a_full_episode_and_lowers_them_after_a_fall():
    from exo2d.terrain import STAIRS_TO_STAY

    config = get_preset("har-walk").env_config(max_episode_seconds=2.0)
    config = dataclasses.replace(config, activity=dataclasses.replace(config.activity, choices=("stairs_up",)),
                                 terrain=dataclasses.replace(config.terrain, step_rise_range_m=(0.02, 0.05),
                                                             step_rise_increment_m=0.01))
    env = Exo2DEnv(config=config)
    walker = load_policy("har-walk")
    rises, outcomes = [], []
    obs, _ = env.reset(seed=0)
    for _ in range(12):
        rises.append(env.stair_rise_m)
        # this episode's stairs have the curriculum's height, up to x = 10 m
        treads = (10.0 - config.terrain.feature_start_m) / config.terrain.step_run_m
        assert env.course.height_at(10.0) == pytest.approx(rises[-1] * treads, abs=rises[-1])
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(walker(obs))
            done = terminated or truncated
        outcomes.append((truncated and not terminated, env._last_episode[1]))
        obs, _ = env.reset()
    assert rises[0] == 0.02  # the range's low end
    for rise, (lasted, climbed), following in zip(rises, outcomes, rises[1:]):
        expected = (min(rise + 0.01, 0.05) if lasted else
                    max(rise - 0.01, 0.02) if climbed < STAIRS_TO_STAY * rise else rise)
        assert following == pytest.approx(expected)
    assert any(lasted for lasted, _ in outcomes) and max(rises) > 0.02
    assert env.config.for_evaluation().terrain.step_rise_increment_m is None  # evaluation: the stated stairs
    with pytest.raises(Exo2DError, match="step_rise_range_m"):
        Terrain(kind="stairs_up", step_rise_increment_m=0.01)


def test_a_slope_range_draws_each_episodes_incline_up_or_down_and_evaluation_keeps_the_stated_one():
    config = get_preset("har-walk").env_config(max_episode_seconds=1.0)
    config = dataclasses.replace(config, activity=dataclasses.replace(config.activity, choices=("slope",)),
                                 terrain=dataclasses.replace(config.terrain, slope_range_deg=(-10.0, 10.0)))
    env = Exo2DEnv(config=config)
    inclines = []
    for seed in range(12):
        env.reset(seed=seed)
        incline = env.course.terrain.slope_deg
        assert -10.0 <= incline <= 10.0
        start = config.terrain.feature_start_m  # the ground really has that incline
        assert env.course.height_at(start + 2.0) - env.course.height_at(start) == pytest.approx(
            2.0 * math.tan(math.radians(incline)), abs=1e-6)
        inclines.append(incline)
    assert min(inclines) < -2.0 and max(inclines) > 2.0  # both ways
    env.reset(seed=3)
    assert env.course.terrain.slope_deg == inclines[3]  # same seed, same slope
    assert Exo2DEnv(config=config.for_evaluation()).config.terrain.slope_range_deg is None
    assert Terrain(kind="slope", slope_deg=7.0).course(np.random.default_rng(0)).terrain.slope_deg == 7.0
    with pytest.raises(Exo2DError, match="slope_range_deg"):
        Terrain(slope_range_deg=(10.0, -10.0))


def test_a_tread_range_draws_each_episodes_tread_and_evaluation_keeps_the_stated_one():
    config = get_preset("har-walk").env_config(max_episode_seconds=1.0)
    config = dataclasses.replace(config, activity=dataclasses.replace(config.activity, choices=("stairs_down",)),
                                 terrain=dataclasses.replace(config.terrain, step_run_range_m=(0.26, 0.40)))
    env = Exo2DEnv(config=config)
    treads = []
    for seed in range(12):
        env.reset(seed=seed)
        tread = env.course.terrain.step_run_m
        assert 0.26 <= tread <= 0.40
        start = config.terrain.feature_start_m  # the ground really has that tread: one riser every tread
        heights = [env.course.height_at(start + tread * (k + 0.5)) for k in range(4)]
        rise = env.course.terrain.step_rise_m
        assert rise > 0 and np.diff(heights) == pytest.approx([-rise] * 3, abs=1e-9)
        assert env.course.height_at(start + tread * 0.98) == pytest.approx(heights[0], abs=1e-9)
        treads.append(tread)
    assert max(treads) - min(treads) > 0.07
    env.reset(seed=3)
    assert env.course.terrain.step_run_m == treads[3]  # same seed, same tread
    assert Exo2DEnv(config=config.for_evaluation()).config.terrain.step_run_range_m is None
    # a range set draws nothing else differently: the same stairs heights as without it
    plain = dataclasses.replace(config.terrain, step_run_range_m=None, step_rise_range_m=(0.1, 0.18))
    ranged = dataclasses.replace(plain, step_run_range_m=(0.26, 0.40))
    assert (plain.course(np.random.default_rng(5)).terrain.step_rise_m
            == ranged.course(np.random.default_rng(5)).terrain.step_rise_m)
    with pytest.raises(Exo2DError, match="step_run_range_m"):
        Terrain(step_run_range_m=(0.4, 0.3))


def test_an_activity_schedule_sets_the_label_before_the_steps_observation():
    """set_activity_schedule: the env asks the schedule after each step; the returned observation shows its label."""
    env = Exo2DEnv(activity=ActivityConfig(activity="walk"))
    told = []

    def schedule(t):
        told.append(t)
        return ("stairs_up", "walk") if t > 0.1 else ("walk", "walk")

    env.set_activity_schedule(schedule)
    obs, info = env.reset(seed=0, options={"activity": "walk", "label": "stairs_up"})
    one_hot = slice(-len(ACTIVITIES), None)
    assert info["activity"] == "walk" and info["activity_label"] == "stairs_up"
    assert obs[one_hot].tolist() == [1.0 if a == "stairs_up" else 0.0 for a in ACTIVITIES]
    for _ in range(5):
        obs, _, _, _, info = env.step(np.zeros(6))
    assert told and told[-1] == pytest.approx(5 / 30)
    assert info["activity"] == "stairs_up" and info["activity_label"] == "walk" and env.course.kind == "stairs_up"
    assert obs[one_hot].tolist() == [1.0 if a == "walk" else 0.0 for a in ACTIVITIES]
    env.set_activity_schedule(None)
    env.step(np.zeros(6))
    assert len(told) == 5


def test_row_config_puts_a_trained_policy_on_a_comparison_row():
    """The env ``exo2d render --on`` draws: the row's ground, the policy's own settings, the label as trained."""
    from exo2d.compare import CompareConfig, row_config
    from exo2d.errors import Exo2DError
    from exo2d.policies import load_policy

    told = load_policy("har-walk")
    config = row_config(told, "stairs_up", 5.0, CompareConfig(stair_rise_m=0.12, stair_run_m=0.28))
    assert config.activity.activity == "stairs_up" and config.activity.in_observation
    assert (config.terrain.step_rise_m, config.terrain.step_run_m, config.terrain.step_rise_range_m) == (0.12, 0.28, None)
    assert config.max_episode_seconds == 5.0 and config.memory_steps == told.env_config.memory_steps
    env = Exo2DEnv(config=config)
    env.reset(seed=0)
    start = config.terrain.feature_start_m
    heights = {round(env.course.height_at(x), 3) for x in np.arange(0.0, start + 1.0, 0.01)}
    assert {0.0, 0.12, 0.24} <= heights  # the first stairs, 12 cm each
    assert not row_config(load_policy("terrains"), "walk").activity.in_observation
    assert row_config(told, "slope_down").terrain.slope_deg == -10.0
    quick = dataclasses.replace(told, env_config=dataclasses.replace(told.env_config, activity=dataclasses.replace(
        told.env_config.activity, gaits=STAIR_MODE, mode_blend_s=0.2)))
    modes = row_config(quick, "stairs_up").activity
    assert (modes.gaits, modes.mode_blend_s) == (STAIR_MODE, 0.2)  # its modes go with it, and their blend
    with pytest.raises(Exo2DError, match="unknown comparison row 'stairs'"):
        row_config(told, "stairs")


def test_a_policys_ankle_stops_go_with_it_onto_a_comparison_row():
    """A student distilled with ``--ankle-modes`` meets the compare's stairs with its label's ankle stops."""
    from exo2d.compare import row_config
    from exo2d.policies import load_policy

    told = load_policy("har-walk")
    wider = dataclasses.replace(told, env_config=dataclasses.replace(told.env_config, activity=dataclasses.replace(
        told.env_config.activity, ankle_ranges=(("stairs_down", (-50.0, 30.0)),))))
    down, walk = row_config(wider, "stairs_down"), row_config(wider, "walk")
    assert down.activity.ankle_ranges == walk.activity.ankle_ranges == (("stairs_down", (-50.0, 30.0)),)
    assert down.body.ankle_range_deg == told.env_config.body.ankle_range_deg  # the body's own, for other labels
    env = Exo2DEnv(config=down)
    env.reset(seed=0)
    env.set_label("stairs_down")
    env.step(np.zeros(6))
    assert all(high == pytest.approx(np.radians(30.0)) for _, high in env.biped.ankle_stops())
    assert row_config(told, "stairs_down").activity.ankle_ranges == ()


def test_an_episode_can_start_told_walk_until_the_first_har_window_is_in():
    config = EnvConfig(activity=ActivityConfig(activity="stairs_up", first_label_s=0.5), fall_height=-5.0,
                       fall_tilt_deg=179.0)
    env = Exo2DEnv(config=config)
    obs, _ = env.reset(seed=0)
    walk = list(env.observation_names).index("activity_walk")
    assert (env.activity, env.label, obs[walk]) == ("stairs_up", "walk", 1.0)
    told = []
    for _ in range(30):
        obs, _, _, _, _ = env.step(np.zeros(6))
        told.append((round(env.time, 3), env.label, obs[walk]))
    first = next(t for t, label, _ in told if label == "stairs_up")
    assert first == pytest.approx(0.5, abs=1.0 / config.control_hz)
    assert all(label == "stairs_up" and shown == 0.0 for t, label, shown in told if t >= first)
    env.reset(seed=1, options={"label": "slope"})  # told a label: it says for itself
    for _ in range(20):
        env.step(np.zeros(6))
    assert env.label == "slope"
    env.reset(seed=2)
    env.set_label("stairs_down")  # a label told before the first is in overtakes it
    for _ in range(20):
        env.step(np.zeros(6))
    assert env.label == "stairs_down"
    env.tell_label_at(env.time + 0.2, "slope")  # any label can be told late
    env.step(np.zeros(6))
    assert env.label == "stairs_down"
    for _ in range(6):
        obs, _, _, _, info = env.step(np.zeros(6))
    assert env.label == "slope" and info["activity_label"] == "slope"


@pytest.mark.parametrize("mirror", [False, True])
def test_the_mode_offset_is_what_a_controller_without_the_mode_adds_to_move_the_joints_alike(mirror):
    from exo2d.shaping import GaitConfig

    def env_of(gaits, reach):
        return Exo2DEnv(config=EnvConfig(activity=ActivityConfig(activity="stairs_up", gaits=gaits, mode_blend_s=0.5),
                                         gait=GaitConfig(clock_hz=0.9), action_mode="residual", alternate_legs=False,
                                         switch_rule="clock", mirror_phase=mirror, servo_feedforward=False,
                                         residual_range_rad=reach))

    moded, plain = env_of(STAIR_MODE, 0.25), env_of((), 1.5)  # the mode's offsets need the wider range
    moded.reset(seed=0)
    plain.reset(seed=0)
    assert plain.mode_offset() == (0.0,) * 6  # no mode, nothing to add
    rng = np.random.default_rng(0)
    offsets = []
    for _ in range(30):  # through the mode's blend (0.5 s) and both halves of the stride
        action = rng.uniform(-0.5, 0.5, 6)
        offset = np.asarray(moded.mode_offset())
        offsets.append(offset)
        ended = moded.step(action)[2]
        assert plain.step((action * 0.25 + offset) / 1.5)[2] == ended
        np.testing.assert_allclose(plain.biped.state().joint_angles, moded.biped.state().joint_angles, atol=1e-9)
        if ended:  # the same fall at the same step
            break
    assert np.abs(offsets[0]).max() < np.abs(offsets[-1]).max()  # blended in from the walking reference
    assert np.abs(np.asarray(offsets)).max() > 0.3


def test_a_fall_rate_comes_with_its_95_percent_interval():
    """The Wilson interval (SciPy): 3 falls in 30 leave the true rate anywhere in 3-26 %; none in 30 still 0-11 %."""
    from exo2d.compare import _falls, fall_interval

    low, high = fall_interval(3, 30)
    assert low == pytest.approx(0.0346, abs=1e-4) and high == pytest.approx(0.2562, abs=1e-4)
    assert fall_interval(0, 30)[0] == 0.0 and fall_interval(0, 30)[1] == pytest.approx(0.1135, abs=1e-4)
    assert fall_interval(30, 30)[1] == pytest.approx(1.0)
    assert _falls({"fall_rate": 0.1, "fall_rate_ci": [low, high]}) == "10% (3-26)"
    assert _falls({"fall_rate": 0.1}) == "10%"  # a row of an older --json, without the interval
