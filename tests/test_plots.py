"""Gait-lab figures: the normal band, gait cycles from real rollouts, the PNGs, and `exo2d plot`."""


import numpy as np
import pytest

from exo2d import plots
from helpers import exo2d_cli
from exo2d.errors import Exo2DError
from exo2d.policies import load_policy
from exo2d.rollout import roll_out, run_episode

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def walk_episode():
    policy = load_policy("walk")
    return run_episode(policy.make_env(), policy, seed=0, seconds=6.0)


def test_the_normal_band_is_a_whole_gait_cycle_of_three_joints():
    band = plots.normal_band()
    assert set(band) == {"hip", "knee", "ankle"}
    for percent, low, high in band.values():
        assert percent.tolist() == list(range(0, 101, 2)) and np.all(low < high)
    percent, low, high = band["knee"]
    swing = (percent >= 60) & (percent <= 80)
    assert 55 < high[swing].max() < 75 and high[percent <= 10].max() < 25  # knee flexed about 60 in swing
    _, low, high = band["ankle"]
    assert low.min() < -15  # push-off: plantarflexion at the end of stance


def test_clinical_angles_make_knee_flexion_positive():
    angles = np.radians([10.0, -30.0, 5.0, -5.0, -60.0, -10.0])
    assert plots.clinical_angles(angles) == pytest.approx([10.0, 30.0, 5.0, -5.0, 60.0, -10.0])


@pytest.mark.slow
def test_the_bundled_walkers_gait_cycles_look_like_walking(walk_episode):
    for leg in (0, 1):
        cycles = plots.gait_cycles(walk_episode.infos, leg)
        assert cycles.shape[0] >= 3 and cycles.shape[1:] == (plots.CYCLE_POINTS, 3)
        mean = cycles.mean(axis=0)
        assert mean[:, 1].max() > 40  # the knee flexes in swing
        assert mean[:, 0].max() - mean[:, 0].min() > 25  # the hip swings through
        assert abs(mean[0, 1] - mean[-1, 1]) < 10  # a cycle ends where it began


@pytest.mark.slow
def test_the_figures_are_written_as_pngs(tmp_path, walk_episode):
    gait = plots.gait_figure(walk_episode.infos, tmp_path / "gait.png", title="walk")
    rewards = plots.reward_figure(walk_episode.infos, tmp_path / "rewards.png")
    for path in (gait, rewards):
        data = path.read_bytes()
        assert data.startswith(PNG) and len(data) > 20_000
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically


def test_an_episode_without_a_gait_cycle_is_refused_by_name(tmp_path):
    standing = roll_out("zero", seconds=1.0)
    with pytest.raises(Exo2DError, match="no complete gait cycle"):
        plots.gait_figure(standing.infos, tmp_path / "gait.png")
    assert not (tmp_path / "gait.png").exists()


@pytest.mark.slow
def test_exo2d_plot_writes_the_figure_or_says_why_not(tmp_path):
    out = tmp_path / "gait.png"
    run = exo2d_cli("plot", "gait", "walk", "--out", str(out), "--seconds", "4")
    assert run.returncode == 0, run.stderr
    assert out.read_bytes().startswith(PNG) and "wrote" in run.stdout
    bad = exo2d_cli("plot", "gait", "zero", "--out", str(tmp_path / "z.png"), "--seconds", "1")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "no complete gait cycle" in bad.stderr
    assert not (tmp_path / "z.png").exists()
