"""The ``exo2d`` command, run as a user runs it (its ``main``: arguments in, exit status and output out)."""

import json
import subprocess
import sys

import numpy as np

import pytest
from PIL import Image

import exo2d
from exo2d.cli import main
from helpers import exo2d_cli


run = exo2d_cli  # the command in this process (tests/helpers.py); tests of the process itself spawn one


def test_version():
    result = run("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"exo2d {exo2d.__version__}"


def test_help_and_import_pull_in_no_heavy_library():
    code = (
        "import sys, contextlib, io, exo2d, exo2d.cli\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        exo2d.cli.main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "heavy = ['torch', 'stable_baselines3', 'sklearn', 'matplotlib']\n"
        "print(json.dumps([m for m in heavy if m in sys.modules]))\n"
    )
    result = subprocess.run([sys.executable, "-c", "import json\n" + code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == []


def test_a_bad_har_walk_csv_is_reported_before_any_model_is_loaded(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,acc_x\n0,1\n")
    code = (
        "import sys, json, exo2d.cli\n"
        f"rc = exo2d.cli.main(['har-walk', {str(bad)!r}])\n"
        "print(json.dumps([rc, [m for m in ('torch', 'stable_baselines3', 'sklearn') if m in sys.modules]]))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.splitlines()[-1]) == [2, []]
    assert "bad.csv: missing column(s) acc_y" in result.stderr


def test_render_writes_a_gif(tmp_path):
    out = tmp_path / "zero.gif"
    result = run("render", "zero", "--seconds", "0.5", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert str(out) in result.stdout and "did not fall" in result.stdout
    with Image.open(out) as gif:
        assert gif.n_frames == 16


def test_unknown_policy_is_a_one_line_error(tmp_path):
    result = run("render", "dance", "--out", str(tmp_path / "x.gif"))
    assert result.returncode == 2
    assert result.stderr.strip() == ("exo2d: error: unknown policy 'dance': expected a training folder, "
                                     "a bundled policy (walk, case-report, har-walk, terrains, stairs, stairs-blind), random or zero")
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x.gif").exists()


def test_bad_seconds_is_refused(capsys):
    try:
        main(["render", "zero", "--seconds", "-2"])
    except SystemExit as exc:
        assert exc.code == 2
    assert "expected a number > 0" in capsys.readouterr().err


def test_unwritable_output_is_a_one_line_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = run("render", "zero", "--seconds", "0.2", "--out", str(blocker / "x.gif"))
    assert result.returncode == 2
    assert result.stderr.startswith("exo2d: error:") and len(result.stderr.strip().splitlines()) == 1


def test_a_programming_error_keeps_its_traceback(monkeypatch, tmp_path):
    """The CLI turns only our own error type (and OSError) into one line: a bug, here a ValueError raised in a
    student's reward edit, must not be hidden behind "exo2d: error:" and exit 2."""
    from exo2d import env as env_module

    def broken_reward(self, scored, hip_prev_x):
        raise ValueError("math domain error")

    monkeypatch.setattr(env_module.Exo2DEnv, "_get_rew", broken_reward)
    with pytest.raises(ValueError, match="math domain error"):
        main(["render", "zero", "--seconds", "0.2", "--out", str(tmp_path / "x.gif")])


def test_a_negative_seed_is_refused_in_one_line(capsys):
    for command in (["render", "zero", "--seed", "-1"], ["demo", "--seed", "-1"], ["evaluate", "walk", "--seed", "-1"],
                    ["har-walk", "--seed", "-1"]):
        with pytest.raises(SystemExit) as exit_info:
            main(command)
        assert exit_info.value.code == 2
        assert "expected a whole number >= 0 (a seed), got '-1'" in capsys.readouterr().err


@pytest.mark.slow
def test_a_policy_without_or_with_broken_observation_statistics_is_refused(tmp_path):
    """Without normalize.json a policy walks wrong (0.77 m and 100 % falls instead of 2.56 m): refuse it."""
    import shutil

    from exo2d.policies import bundled_dir

    folder = tmp_path / "copied"
    shutil.copytree(bundled_dir("walk"), folder)
    (folder / "normalize.json").unlink()
    result = run("evaluate", str(folder), "--episodes", "1", "--seconds", "0.5")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "no normalize.json beside policy.zip" in result.stderr
    (folder / "normalize.json").write_text('{"format": "exo2d-observation-statistics", "obs": {"mean": [0, "x"]}}')
    result = run("render", str(folder), "--seconds", "0.5", "--out", str(tmp_path / "x.gif"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "normalize.json: observation statistics with a missing or bad field" in result.stderr
    assert not (tmp_path / "x.gif").exists()


def test_a_ctrl_c_that_python_dropped_still_stops_an_episode_loop():
    """While the CLI runs a command, Ctrl-C also sets a flag the episode loops check every step."""
    import signal as signals

    from exo2d import interrupt
    from exo2d.env import Exo2DEnv
    from exo2d.rollout import run_episode

    calls = []

    def policy(obs):
        calls.append(1)
        if len(calls) == 3:  # Ctrl-C arrives, and the KeyboardInterrupt is lost (as in a finaliser)
            try:
                signals.raise_signal(signals.SIGINT)
            except KeyboardInterrupt:
                pass
        return np.zeros(6)

    with interrupt.handled():
        with pytest.raises(KeyboardInterrupt):
            run_episode(Exo2DEnv(), policy, seed=0, seconds=5.0)
    assert len(calls) == 3  # stopped at the next step, not after 150
    run_episode(Exo2DEnv(), lambda obs: np.zeros(6), seed=0, seconds=0.2)  # outside: the flag is gone


@pytest.mark.parametrize("command", [
    ["render", "zero", "--seconds", "0.5", "--out", "{file}/walk.gif"],
    ["render", "zero", "--seconds", "0.5", "--out", "{folder}"],
    ["demo", "--seconds", "0.5", "--out", "{file}/demo.gif"],
    ["har-walk", "--seconds", "1", "--gif", "{file}/har.gif"],
    ["compare", "--episodes", "1", "--seconds", "1", "--out", "{folder}"],
    ["har", "make-data", "{file}", "--subjects", "1"],
    ["har", "train", "{data}", "--out", "{file}/model.skops"],
    ["har", "train", "{data}", "--out", "{folder}/model.skops", "--report", "{file}"],
], ids=["render-in-a-file", "render-to-a-folder", "demo", "har-walk", "compare", "make-data", "har-train",
        "har-report"])
def test_an_output_path_that_cannot_be_written_is_refused_before_the_work(tmp_path, command):
    file, folder = tmp_path / "a-file", tmp_path / "a-folder"
    file.write_text("keep me")
    folder.mkdir()
    data = tmp_path / "data"
    data.mkdir()
    (data / "x.csv").write_text("keep me too")  # never read: the output is checked first
    args = [a.format(file=file, folder=folder, data=data) for a in command]
    result = run(*args)
    assert result.returncode == 2 and result.stderr.count("\n") == 1, result.stderr
    assert ("is a file" in result.stderr or "is a folder" in result.stderr) and "Traceback" not in result.stderr
    assert file.read_text() == "keep me" and list(folder.iterdir()) == []


@pytest.mark.slow  # four CLI runs, two of them 20 s rollouts
def test_the_fast_path_copies_the_bundled_result_of_a_training(tmp_path, monkeypatch):
    out = tmp_path / "runs" / "case-report"
    monkeypatch.setenv("EXO2D_FAST", "1")
    result = run("train", "--preset", "case-report", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "EXO2D_FAST=1: copied the bundled 'case-report' policy" in result.stdout
    ours = json.loads(run("evaluate", str(out), "--episodes", "1", "--json").stdout)
    bundled = json.loads(run("evaluate", "case-report", "--episodes", "1", "--json").stdout)
    assert ours == bundled
    again = run("train", "--preset", "case-report", "--out", str(out))
    assert again.returncode == 2 and "already holds a trained policy" in again.stderr  # never over a run


@pytest.mark.slow  # a real training of 2048 steps, and a GIF per checkpoint
def test_train_saves_as_many_checkpoints_as_asked(tmp_path):
    out = tmp_path / "run"
    result = run("train", "--preset", "walk", "--steps", "2048", "--n-envs", "2", "--checkpoints", "4",
                 "--no-progress", "--out", str(out))
    assert result.returncode == 0, result.stderr
    saved = sorted(p.name for p in (out / "checkpoints").glob("steps_*"))
    assert saved == ["steps_000001024", "steps_000002048"], "at most one a rollout (2 envs x 512 steps)"
    result = run("train", "--preset", "walk", "--steps", "4096", "--n-envs", "1", "--checkpoints", "2",
                 "--no-progress", "--out", str(tmp_path / "two"))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in (tmp_path / "two" / "checkpoints").glob("steps_*")) == ["steps_000002048",
                                                                                         "steps_000004096"]


def test_set_changes_one_env_setting_and_records_it():
    from exo2d.presets import get_preset, with_settings

    preset = with_settings(get_preset("walk"), ["reward.c_forward=20", "min_speed_mps=null", "gait.swing_ankle_deg=0"])
    config = preset.env_config()
    assert (config.reward.c_forward, config.min_speed_mps, config.gait.swing_ankle_deg) == (20, None, 0)
    assert config.gait.clock_hz == 0.9 and config.reward.forward_signed  # the preset's other settings stay
    assert [c.what for c in preset.changes[-3:]] == ["reward.c_forward = 20", "min_speed_mps = None",
                                                     "gait.swing_ankle_deg = 0"]


def test_ppo_changes_one_ppo_setting_and_records_it():
    from exo2d.presets import get_preset, with_ppo_settings

    preset = with_ppo_settings(get_preset("har-walk"), ["gamma=0.99", "net_arch=[128, 128]"])
    assert (preset.ppo.gamma, preset.ppo.net_arch) == (0.99, (128, 128))
    assert preset.ppo.learning_rate == get_preset("har-walk").ppo.learning_rate  # the others stay
    assert [c.what for c in preset.changes[-2:]] == ["ppo.gamma = 0.99", "ppo.net_arch = [128, 128]"]


@pytest.mark.parametrize("option, setting, message", [
    ("--set", "reward.c_fwd=3", "RewardConfig has no field 'c_fwd'"),
    ("--set", "speed=3", "EnvConfig has no field 'speed'"),
    ("--set", "reward.c_forward=abc", "RewardConfig.c_forward must be a finite number, got 'abc'"),
    ("--set", "gait.clock_hz=-1", "GaitConfig.clock_hz must be"),
    ("--set", "c_forward", "a setting is FIELD=VALUE"),
    ("--ppo", "gama=0.99", "--ppo gama: PPOConfig has no field 'gama'"),
    ("--ppo", "gamma=2", "gamma must be"),
    ("--ppo", "gamma", "a setting is FIELD=VALUE"),
])
def test_a_bad_setting_is_one_line_before_any_work(tmp_path, option, setting, message):
    result = run("train", "--preset", "walk", option, setting, "--out", str(tmp_path / "run"))
    assert result.returncode == 2 and message in result.stderr and result.stderr.count("\n") == 1
    assert result.stdout == "" and not (tmp_path / "run").exists()


def test_render_on_a_comparison_row_draws_a_trained_policy_there(tmp_path):
    out = tmp_path / "up.gif"
    result = run("render", "har-walk", "--on", "stairs_up", "--stair-rise", "0.12", "--seconds", "0.5",
                 "--out", str(out))
    assert result.returncode == 0, result.stderr
    with Image.open(out) as gif:
        assert gif.n_frames == 16
    result = run("render", "zero", "--on", "stairs_up", "--out", str(tmp_path / "x.gif"))
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().splitlines() == [
        "exo2d: error: --on needs a trained policy (a training folder or one of walk, case-report, har-walk, "
        "terrains, stairs, stairs-blind), got 'zero'"]
    assert not (tmp_path / "x.gif").exists()


@pytest.mark.slow  # a real (tiny) distillation
def test_distill_writes_a_student_and_refuses_bad_input_in_one_line(tmp_path):
    experts = ["--walk", "har-walk", "--stairs-up", "har-walk", "--stairs-down", "har-walk"]
    out = tmp_path / "student"
    result = run("distill", *experts, "--slope", "terrains", "--out", str(out), "--steps", "100")
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "observation entries" in result.stderr
    result = run("distill", *experts, "--slope", "har-walk", "--out", str(out), "--rise-range", "0.1")
    assert result.returncode == 2 and "--rise-range" in result.stderr and "Traceback" not in result.stderr
    for option, bad in (("--walk-first", "1"), ("--label-delay", "0.3,x")):
        result = run("distill", *experts, "--slope", "har-walk", "--out", str(out), option, bad)
        assert result.returncode == 2 and option in result.stderr and "Traceback" not in result.stderr
    result = run("distill", *experts, "--slope", "har-walk", "--out", str(out), "--label-delay", "0.3,0.8")
    assert result.returncode == 2 and "change_label_delay_s" in result.stderr  # no changes to tell late
    assert not out.exists()
    result = run("distill", *experts, "--slope", "har-walk", "--out", str(out), "--iterations", "2", "--steps", "150",
                 "--epochs", "1")
    assert result.returncode == 0, result.stderr
    assert "iteration 2/2" in result.stdout and (out / "policy.zip").is_file()
    assert json.loads((out / "preset.json").read_text())["distillation"]["config"]["steps_per_iteration"] == 150
    again = run("distill", *experts, "--slope", "har-walk", "--out", str(out), "--steps", "100")
    assert again.returncode == 2 and "already holds a policy" in again.stderr
    result = run("evaluate", str(out), "--seconds", "1")
    assert result.returncode == 0, result.stderr
    blind = tmp_path / "rl"
    result = run("distill", *experts, "--slope", "har-walk", "--out", str(blind), "--residual-range", "1.0")
    assert result.returncode == 2 and result.stderr.count("\n") == 1 and "told=False" in result.stderr
    result = run("distill", *experts, "--slope", "har-walk", "--out", str(blind), "--iterations", "1", "--steps",
                 "150", "--epochs", "1", "--no-label", "--residual-range", "1.0")
    assert result.returncode == 0, result.stderr
    info = json.loads((blind / "preset.json").read_text())
    assert info["env"]["residual_range_rad"] == 1.0 and info["env"]["activity"]["in_observation"] is False
    assert not [name for name in info["observation_names"] if name.startswith("activity_")]
    result = run("compare", "--rl", str(blind), "--episodes", "1", "--seconds", "1", "--json")
    assert result.returncode == 0, result.stderr


def test_compare_refuses_a_hop_it_cannot_stream_in_one_line():
    result = run("compare", "--hop", "20", "--episodes", "1")
    assert result.returncode != 0 and result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert "the hop (--hop) must be" in result.stderr and "got 20.0" in result.stderr, result.stderr
