"""The gait-lab measures on scripted gaits whose answers are known by construction."""

import numpy as np
import pytest

from exo2d.gait import gait_stats, summarize, symmetry_index

DT = 1 / 30
STANCE_S = 0.6  # of a 1 s stride: 20 % double support


def scripted(landings, seconds=10.0, speed=1.2, clearance=0.05):
    """Per-step infos of feet that land at (time, x) and stay STANCE_S, then swing in a straight line to the next."""
    infos = []
    for t in np.arange(1, int(seconds / DT) + 1) * DT:
        contacts, ankles, soles = [], [], []
        for foot in range(2):
            events = landings[foot]
            i = max(k for k, (when, _) in enumerate(events) if when <= t + 1e-9)
            when, x = events[i]
            if t - when < STANCE_S - 1e-9:
                contacts.append(1.0), ankles.append([x, 0.06]), soles.append(0.0)
            else:
                after, x_next = events[i + 1]
                share = (t - when - STANCE_S) / (after - when - STANCE_S)
                contacts.append(0.0), ankles.append([x + share * (x_next - x), 0.1]), soles.append(clearance)
        infos.append({"foot_contacts": np.array(contacts), "ankles": np.array(ankles), "sole_heights": np.array(soles),
                      "foot_slip_speed": np.zeros(2), "distance": speed * t, "time": t, "reward_terms": {"hip": 1.0}})
    return infos


def measures(landings, **kwargs):
    infos = scripted(landings, **kwargs)
    return summarize([gait_stats(infos, [0.0] * len(infos), False)])


def test_a_mirror_symmetric_walk_reads_about_zero_percent():
    # each foot lands 0.6 m ahead of the other, the right half a stride after the left
    left = [(k, 1.2 * k + 0.3) for k in range(-1, 13)]
    right = [(k + 0.5, 1.2 * (k + 0.5) + 0.3) for k in range(-1, 13)]
    m = measures([left, right])
    assert m["step_length_left_m"] == pytest.approx(0.6, abs=1e-9)
    assert m["step_length_right_m"] == pytest.approx(0.6, abs=1e-9)
    assert m["step_length_symmetry_pct"] == pytest.approx(0.0, abs=1e-6)
    assert m["step_time_left_s"] == pytest.approx(0.5, abs=DT)
    assert m["step_time_symmetry_pct"] < 1.0
    assert m["step_through"] and m["step_through_fraction"] == 1.0
    assert m["double_support_fraction"] == pytest.approx(0.2, abs=0.02)
    assert m["flight_fraction"] == 0.0
    assert m["speed_cv_pct"] == pytest.approx(0.0, abs=1e-6) and m["min_speed_ratio"] == pytest.approx(1.0)
    assert m["step_frequency_hz"] == pytest.approx(2.0, abs=0.15)


def test_a_step_to_gait_reads_about_two_hundred_percent():
    # the right foot steps 0.6 m ahead; the left is only brought up beside it
    right = [(k + 0.5, 0.6 * (k + 1)) for k in range(-1, 13)]
    left = [(k, 0.6 * k) for k in range(-1, 13)]
    m = measures([left, right])
    assert m["step_length_right_m"] == pytest.approx(0.6, abs=1e-9)
    assert m["step_length_left_m"] == pytest.approx(0.0, abs=1e-9)
    assert m["step_length_symmetry_pct"] == pytest.approx(200.0)
    assert not m["step_through"] and m["step_through_fraction"] == 0.0


def test_an_uneven_rhythm_shows_in_the_step_time_symmetry():
    # the right foot lands 0.3 s after the left, the left 0.7 s after the right: SI = 200 * 0.4 / 1.0 = 80 %
    left = [(k, 1.2 * k + 0.3) for k in range(-1, 13)]
    right = [(k + 0.3, 1.2 * (k + 0.5) + 0.3) for k in range(-1, 13)]
    m = measures([left, right])
    assert m["step_time_left_s"] == pytest.approx(0.7, abs=DT) and m["step_time_right_s"] == pytest.approx(0.3, abs=DT)
    assert m["step_time_symmetry_pct"] == pytest.approx(80.0, abs=7.0)


def test_flight_and_stop_and_go_are_seen():
    left = [(k, 1.2 * k + 0.3) for k in range(-1, 13)]
    right = [(k + 0.5, 1.2 * (k + 0.5) + 0.3) for k in range(-1, 13)]
    infos = scripted([left, right])
    for info in infos[::10]:  # a tenth of the time both feet in the air
        info["foot_contacts"] = np.zeros(2)
    for info in infos:  # the pelvis stops for 0.3 s of every second
        t = info["time"]
        info["distance"] = 1.2 / 0.7 * (np.floor(t) * 0.7 + min(t % 1.0, 0.7))
    m = summarize([gait_stats(infos, [0.0] * len(infos), False)])
    assert m["flight_fraction"] == pytest.approx(0.1, abs=0.01)
    assert m["min_speed_ratio"] < 0.1 and m["speed_cv_pct"] > 30


def test_symmetry_index():
    assert symmetry_index(0.6, 0.6) == 0.0
    assert symmetry_index(0.0, 0.6) == 200.0
    assert symmetry_index(None, 0.6) == 200.0  # a leg that never steps
    assert symmetry_index(None, None) is None
    assert symmetry_index(0.5, 0.7) == pytest.approx(200 * 0.2 / 1.2)


def test_gait_counts_only_real_steps():
    def info(t, left, right, left_y, right_y=0.06):
        return {"foot_contacts": np.array([left, right], float),
                "sole_heights": np.array([left_y - 0.06, right_y - 0.06]),
                "foot_slip_speed": np.array([0.3 * left, 0.0]),
                "distance": 0.01 * t, "time": t / 30, "reward_terms": {"hip": 1.0}}
    lifted = [info(t, 0.0 if 5 <= t < 15 else 1.0, 1.0, 0.06 + (0.05 if 5 <= t < 15 else 0.0)) for t in range(30)]
    tapping = [info(t, 0.0 if t % 2 else 1.0, 1.0, 0.065 if t % 2 else 0.06) for t in range(30)]
    stats = gait_stats(lifted, [1.0] * 30, False)
    assert stats.steps == 1
    assert stats.slip_m == pytest.approx(0.3 * 20 / 30)  # 20 steps on the ground sliding at 0.3 m/s
    assert gait_stats(tapping, [1.0] * 30, False).steps == 0  # toe taps with 5 mm clearance are not steps
