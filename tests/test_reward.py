"""Every reward term against values worked out by hand (case report, section 3.2)."""

import math

import numpy as np
import pytest

from exo2d.reward import (
    GROUND_POS,
    RewardConfig,
    hip_inclination_deg,
    r_foot,
    r_forward,
    r_hip,
    r_inclination,
    r_knee,
    r_posture,
    reward_terms,
)

LEVEL_HIPS = ((-0.1, 0.0), (0.1, 0.0))


def test_paper_constants_are_the_defaults():
    c = RewardConfig()
    assert (c.hip_target, c.knee_target, c.foot_target) == (0.0, -0.4, GROUND_POS) == (0.0, -0.4, -0.8)
    assert (c.c_hip, c.c_knee, c.c_foot, c.c_forward) == (2.0, 1.5, 1.0, 20.0)
    assert c.foot_term_uses_hip is False


def test_standing_straight_earns_six_and_a_half():
    terms = reward_terms((0.1, 0.0), (0.1, -0.4), (0.05, -0.8), 0.1, *LEVEL_HIPS)
    assert terms.as_dict() == pytest.approx(
        {"hip": 2.0, "knee": 1.5, "foot": 1.0, "forward": 0.0, "posture": 0.0, "inclination": 2.0}
    )
    assert terms.total == pytest.approx(6.5)


def test_crouched_and_moving_forward():
    # hip 0.3 m low, knee 0.2 m low, foot 5 cm below target, hip moved 5 cm forward.
    terms = reward_terms((0.0, -0.3), (0.05, -0.6), (0.0, -0.85), -0.05, *LEVEL_HIPS)
    assert terms.hip == pytest.approx(2 * 0.7)
    assert terms.knee == pytest.approx(1.5 * 0.8)
    assert terms.foot == pytest.approx(1 - 0.05 / 0.2)
    assert terms.forward == pytest.approx(20 * 0.05)
    assert terms.posture == 0.0
    assert terms.total == pytest.approx(1.4 + 1.2 + 0.75 + 1.0 + 2.0)


def test_terms_clip_at_zero_far_from_their_targets():
    assert r_hip(-1.5) == 0.0
    assert r_hip(1.0) == 0.0
    assert r_knee(0.8) == 0.0
    assert r_foot(-0.5, 0.0) == 0.0
    assert r_foot(-0.8 + 0.2, 0.0) == pytest.approx(0.0)


def test_foot_term_uses_the_foot_by_default_and_the_printed_hip_form_on_request():
    assert r_foot(-0.8, h_y=-0.3) == pytest.approx(1.0)
    printed = RewardConfig(foot_term_uses_hip=True)
    assert r_foot(-0.8, h_y=-0.1, config=printed) == pytest.approx(1 - 0.1 / 0.2)
    assert r_foot(-0.8, h_y=-0.3, config=printed) == 0.0


def test_forward_pays_only_for_forward_motion_of_the_same_hip():
    assert r_forward(0.13, 0.10) == pytest.approx(0.6)
    assert r_forward(0.10, 0.13) == 0.0  # backwards costs nothing (the paper's flaw)
    assert r_forward(0.10, 0.10) == 0.0
    # Comparing the two different hips (0.2 m apart) would pay +4 for standing still:
    terms = reward_terms((0.1, 0.0), (0.1, -0.4), (0.05, -0.8), 0.1, *LEVEL_HIPS)
    assert terms.forward == 0.0


def test_a_speed_cap_pays_no_more_above_it():
    per_second = RewardConfig(c_forward=8.0, forward_per_second=True, forward_signed=True)
    dt = 1 / 30
    assert r_forward(0.02, 0.0, per_second, dt, cap_mps=0.3) == pytest.approx(8.0 * 0.3)  # 0.6 m/s, paid as 0.3
    assert r_forward(0.005, 0.0, per_second, dt, cap_mps=0.3) == pytest.approx(8.0 * 0.15)  # below it, as before
    assert r_forward(0.0, 0.01, per_second, dt, cap_mps=0.3) == pytest.approx(-8.0 * 0.3)  # backwards still costs
    assert r_forward(0.13, 0.10, cap_mps=0.02, dt=1.0) == pytest.approx(20.0 * 0.02)  # the paper's per-step form
    capped = reward_terms((0.1, 0.0), (0.1, -0.4), (0.05, -0.8), 0.08, *LEVEL_HIPS, per_second, dt, 0.3)
    assert capped.forward == pytest.approx(8.0 * 0.3)


def test_an_over_cap_cost_makes_the_cap_the_best_speed():
    per_second = RewardConfig(c_forward=8.0, forward_per_second=True, forward_signed=True)
    dt = 1 / 30
    # 0.6 m/s against a 0.3 m/s cap: 0.3 earned, 0.3 over at a cost of 1 (the term peaks at the cap) or 0.5.
    assert r_forward(0.02, 0.0, per_second, dt, cap_mps=0.3, over_cap_cost=1.0) == pytest.approx(0.0)
    assert r_forward(0.02, 0.0, per_second, dt, cap_mps=0.3, over_cap_cost=0.5) == pytest.approx(8.0 * 0.15)
    assert r_forward(0.005, 0.0, per_second, dt, cap_mps=0.3, over_cap_cost=1.0) == pytest.approx(8.0 * 0.15)
    speeds = np.linspace(0.0, 1.0, 101)
    paid = [r_forward(v * dt, 0.0, per_second, dt, cap_mps=0.3, over_cap_cost=1.0) for v in speeds]
    assert speeds[int(np.argmax(paid))] == pytest.approx(0.3)
    terms = reward_terms((0.1, 0.0), (0.1, -0.4), (0.05, -0.8), 0.08, *LEVEL_HIPS, per_second, dt, 0.3, 2.0)
    assert terms.forward == pytest.approx(8.0 * (0.3 - 2.0 * 0.3))


@pytest.mark.parametrize(
    "hip, knee, foot, expected",
    [
        ((0.0, 0.0), (0.0, -0.4), (-0.05, -0.8), 0.0),  # a normal stance leg
        ((0.0, 0.0), (-0.1, 0.1), (-0.2, -0.5), -2.0),  # knee above hip only
        ((0.0, 0.0), (0.0, -0.4), (-0.1, -0.3), -2.0),  # foot above knee only
        ((0.0, 0.0), (0.1, -0.4), (0.2, -0.8), -10.0),  # foot ahead of knee, knee ahead of hip
        ((0.0, 0.0), (-0.1, -0.4), (0.0, -0.8), -110.0),  # foot ahead of knee, knee behind hip: -100 and -10
        ((0.0, 0.0), (0.1, 0.1), (0.0, 0.2), -4.0),  # knee above hip and foot above knee
        ((0.0, 0.0), (-0.1, 0.1), (0.0, 0.2), -114.0),  # everything at once
    ],
)
def test_posture_penalties_alone_and_together(hip, knee, foot, expected):
    assert r_posture(hip, knee, foot) == expected


def test_inclination_at_zero_thirty_and_forty_five_degrees():
    assert r_inclination(*LEVEL_HIPS) == pytest.approx(2.0)
    tilted30 = ((-0.1, 0.0), (0.1, 0.2 * math.tan(math.radians(30))))
    assert hip_inclination_deg(*tilted30) == pytest.approx(30.0)
    assert r_inclination(*tilted30) == pytest.approx(2 * (1 - 30 / 45))
    tilted45 = ((-0.1, 0.0), (0.1, 0.2))
    assert hip_inclination_deg(*tilted45) == pytest.approx(45.0)
    assert r_inclination(*tilted45) == pytest.approx(0.0)
    backwards45 = ((-0.1, 0.0), (0.1, -0.2))
    assert r_inclination(*backwards45) == pytest.approx(0.0)
    assert r_inclination((-0.1, 0.0), (0.1, 0.4)) == 0.0  # past 45 degrees it stays at 0


def test_inclination_is_minus_one_when_the_hips_x_coincide():
    assert r_inclination((0.0, 0.0), (0.0, 0.2)) == -1.0
    with pytest.raises(ZeroDivisionError):
        hip_inclination_deg((0.0, 0.0), (0.0, 0.2))


def test_total_is_the_sum_of_the_six_terms():
    terms = reward_terms((0.0, -0.2), (-0.1, -0.5), (0.05, -0.7), 0.02, (-0.1, -0.05), (0.1, 0.05))
    assert terms.total == pytest.approx(sum(terms.as_dict().values()))
    assert set(terms.as_dict()) == {"hip", "knee", "foot", "forward", "posture", "inclination"}


def test_custom_constants_change_the_terms():
    config = RewardConfig(c_forward=100.0, foot_ahead_of_knee_penalty=0.0)
    assert r_forward(0.11, 0.10, config) == pytest.approx(1.0)
    assert r_posture((0.0, 0.0), (0.1, -0.4), (0.2, -0.8), config) == 0.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"c_hip": float("nan")}, "c_hip"),
        ({"foot_tolerance": 0.0}, "foot_tolerance"),
        ({"c_forward": "20"}, "c_forward"),
        ({"foot_term_uses_hip": 1}, "foot_term_uses_hip"),
    ],
)
def test_invalid_constants_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RewardConfig(**kwargs)


def test_the_height_targets_follow_other_legs():
    from exo2d.reward import RewardConfig, r_foot, r_knee

    config = RewardConfig().for_legs(0.35, 0.38)
    assert config.knee_target == -0.35 and config.foot_target == pytest.approx(-0.73)
    assert r_knee(-0.35, config) == config.c_knee and r_foot(-0.73, 0.0, config) == config.c_foot
    assert RewardConfig().for_legs(0.4, 0.4) == RewardConfig()
