"""The bundled policies load with the installed Stable-Baselines3 and do what the docs say."""

import json

import pytest
from PIL import Image

from exo2d import gait
from helpers import exo2d_cli
from exo2d.policies import BUNDLED, STUDENTS, bundled_dir, load_policy

pytestmark = pytest.mark.slow  # 5 episodes of 20 s per bundled policy


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_policy_is_small_and_loads(name):
    folder = bundled_dir(name)
    assert sum(p.stat().st_size for p in folder.iterdir()) < 1_000_000
    policy = load_policy(name)
    record = json.loads((folder / "evaluation.json").read_text())
    if name in STUDENTS:  # a distillation: its command names the experts it learnt from
        assert record["command"].startswith("exo2d distill ") and "distillation" in policy.info
        assert policy.env_config.activity.one_hot == (name == "stairs")
    else:
        assert record["command"].startswith(f"exo2d train --preset {policy.info['preset']}")
    assert policy.steps == record["steps"]


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_policy_reproduces_its_recorded_evaluation(name):
    """Rerunning the recorded command gives the recorded figures.

    Bit-for-bit only on the machine that recorded them: another CPU's SIMD
    maths (numpy's sin/cos, torch's matmuls) differs in the last bits, and a
    walking biped is chaotic, so single episodes drift apart after a few
    seconds. The mean over the recorded five episodes holds within 10 %.
    """
    policy = load_policy(name)
    record = json.loads((bundled_dir(name) / "evaluation.json").read_text())
    recorded = record["result"]
    assert record["evaluate"] == f"exo2d evaluate {name} --episodes {recorded['episodes']} --seed 0 --json"
    result = gait.evaluate(policy, policy.make_env(), episodes=recorded["episodes"], seed=0)
    assert result["mean_distance_m"] == pytest.approx(recorded["mean_distance_m"], rel=0.10, abs=0.3)
    assert result["step_frequency_hz"] == pytest.approx(recorded["step_frequency_hz"], rel=0.15)
    assert abs(result["fall_rate"] - recorded["fall_rate"]) <= 0.4


def test_bundled_policy_evaluation_is_deterministic():
    policy = load_policy("terrains")  # random activities: the most branching of the four
    first = gait.evaluate(policy, policy.make_env(), episodes=2, seed=3)
    again = gait.evaluate(policy, policy.make_env(), episodes=2, seed=3)
    assert first["distances_m"] == again["distances_m"] and first["mean_return"] == again["mean_return"]


def test_case_report_policy_balances_the_whole_episode():
    policy = load_policy("case-report")
    result = gait.evaluate(policy, policy.make_env(), episodes=3, seed=10)
    assert result["fall_rate"] == 0.0 and result["mean_episode_s"] == pytest.approx(20.0)


def test_demo_writes_a_gif_of_the_bundled_walker(tmp_path):
    out = tmp_path / "demo.gif"
    result = exo2d_cli("demo", "--out", str(out), "--seconds", "2")
    assert result.returncode == 0, result.stderr
    with Image.open(out) as gif:
        assert gif.n_frames == 61


def test_the_bundled_stairs_policies_climb_and_only_the_told_one_goes_down():
    """Real physics and the shipped streaming SVM, on exo2d compare's 15 cm stairs (its rows' first 5 episodes):
    told or not, the stairs students climb; not told, stairs-blind falls early in every descent, and told, stairs
    goes down without falling (tutorial 5's table)."""
    import numpy as np

    from exo2d.compare import CompareConfig, _episode_metrics, _har_model_or_bundled, _run, load_controllers, \
        row_recording

    config = CompareConfig(episodes=5)
    model = _har_model_or_bundled(None, config)
    _, blind, told = load_controllers()
    assert (blind.name, blind.labelled, told.name, told.labelled) == ("rl", False, "har-rl", True)
    runs = {}
    for controller in (blind, told):
        for activity in ("stairs_up", "stairs_down"):
            runs[controller.name, activity] = [
                _episode_metrics(_run(controller, activity, config.seconds, config.seed + k, config,
                                      row_recording(activity, k, config, model) if controller.labelled else None,
                                      model, "har" if controller.labelled else "none")[0])
                for k in range(config.episodes)]
    for name in ("rl", "har-rl"):  # up ten 15 cm stairs or more in 10 s (a tread is 30 cm)
        assert sum(e["fell"] for e in runs[name, "stairs_up"]) <= 1
        assert min(e["distance_m"] for e in runs[name, "stairs_up"]) > 3.0
    assert all(e["fell"] and e["distance_m"] < 2.5 for e in runs["rl", "stairs_down"])
    # told, it goes down at its own slower pace (about 0.35 m/s, the ankle opened by its mode) and stays up
    assert sum(e["fell"] for e in runs["har-rl", "stairs_down"]) <= 1
    down = {name: np.mean([e["distance_m"] for e in runs[name, "stairs_down"]]) for name in ("rl", "har-rl")}
    assert down["har-rl"] > down["rl"] + 1.0 and min(e["distance_m"] for e in runs["har-rl", "stairs_down"]) > 2.5
