"""The benchmark scripts that hold the training docs' recipes: their stages are valid, and they resume."""

import dataclasses
import importlib.util
import re
import shlex
import sys
from pathlib import Path

import numpy as np
import pytest

from exo2d.presets import get_preset, with_settings

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCHMARKS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


experts = _script("terrain_experts")
sys.path.insert(0, str(BENCHMARKS))  # stairs_tread imports terrain_experts as its sibling, as run from there
try:
    tread = _script("stairs_tread")
finally:
    sys.path.remove(str(BENCHMARKS))
STAGES = [s for chain in experts.CHAINS.values() for s in chain]


@pytest.mark.parametrize("stage", STAGES, ids=[s.name for s in STAGES])
def test_every_expert_stage_builds_its_env(stage, tmp_path):
    preset = with_settings(get_preset("har-walk"), experts.stage_settings(stage, tmp_path))
    env = preset.env_config()
    variant = {"down-9-memory32": "memory_steps", "down-9-clock75": "clock_rate_action"}.get(stage.name)
    assert env.memory_steps == ((1, 2, 4, 8, 16, 24, 32) if variant == "memory_steps" else (1, 2, 4, 8, 16))
    assert env.clock_rate_action == (0.75 if variant == "clock_rate_action" else 0.5)
    assert env.body.max_ankle_torque == 60 and env.terrain.step_run_m == 0.3
    if "{slope}" in "".join(stage.settings):  # walked in by the slope expert's folder, with the short blend
        assert env.activity.run_up_policy == str(tmp_path / "slope") and env.activity.mode_blend_s == 0.2
    if stage.name.startswith("landing"):
        assert env.activity.run_up_legs[0][:2] == ("stairs_up", str(tmp_path / experts.CLIMBER))


def test_the_chains_start_from_walk_or_an_earlier_stage():
    seen = {"walk"}
    for chain in ("slope", "up", "down", "landing"):
        for stage in experts.CHAINS[chain]:
            assert stage.init in seen, f"{stage.name} starts from {stage.init}, not trained before it"
            seen.add(stage.name)
    assert experts.CLIMBER in seen
    assert [s.init for s in experts.CHAINS["at-pace"]] == ["up-9", "up-9", "up-11"]
    at_pace = with_settings(get_preset("har-walk"), experts.stage_settings(experts.CHAINS["at-pace"][0],
                                                                           Path("r"))).env_config()
    assert at_pace.activity.run_up_s == (2.0, 6.0) and at_pace.activity.terrain_lead_m == 0.4
    for stage in experts.CHAINS["descent"]:  # a checkpoint of down-8, the kept down-8-651k
        assert stage.init == "down-8/checkpoints/steps_000651264" and experts.needs(stage) == {"down-8", "slope"}
    down = {s.name: with_settings(get_preset("har-walk"), experts.stage_settings(s, Path("r"))).env_config()
            for s in experts.CHAINS["down"]}
    assert down["down-3"].activity.emphasis_of("stairs_down").speed_cap_mps == 0.6
    assert down["down-4"].activity.emphasis_of("stairs_down").speed_cap_mps == 0.4
    assert down["down-7"].activity.terrain_lead_m == 0.7 and down["down-7"].activity.run_up_s == (0.5, 1.0)
    descent = {s.name: with_settings(get_preset("har-walk"), experts.stage_settings(s, Path("r"))).env_config()
               for s in experts.CHAINS["descent"]}
    assert descent["down-9"] == down["down-8"]  # the control
    assert descent["down-9-tilt30"] == dataclasses.replace(down["down-8"], fall_tilt_deg=30.0)
    assert descent["down-9-residual40"] == dataclasses.replace(down["down-8"], residual_range_rad=0.4)
    assert len(descent["down-9-scan"].terrain_scan_m) == 21 and descent["down-9-scan"].terrain_scan_m[-1] == 0.8
    assert descent["down-9-ground"].har_reward.ground_support and not down["down-8"].har_reward.ground_support
    assert descent["down-9-treads"] == dataclasses.replace(
        down["down-8"], terrain=dataclasses.replace(down["down-8"].terrain, step_run_range_m=(0.26, 0.4)))
    assert descent["down-9-foothold"] == dataclasses.replace(
        down["down-8"], gait=dataclasses.replace(down["down-8"].gait, foothold_weight=50.0))


def test_list_prints_each_stage_as_the_train_command_it_is(capsys, tmp_path):
    assert experts.main(["--list", "--chains", "up", "--seed", "2", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(experts.CHAINS["up"])
    words = shlex.split(lines[1])
    assert words[:4] == ["exo2d", "train", "--preset", "har-walk"]
    assert words[words.index("--init-from") + 1] == str(tmp_path / "seed2" / "up-1")
    assert words[words.index("--seed") + 1] == "2" and words[words.index("--steps") + 1] == "900000"
    assert "terrain.step_rise_range_m=[0.04,0.16]" in words and "--checkpoints" not in words  # the preset's 6
    near = shlex.split(lines[[s.name for s in experts.CHAINS["up"]].index("up-7")])
    assert near[near.index("--checkpoints") + 1] == "18" and "activity.terrain_lead_m=0.4" in near


def test_the_near_start_stages_lay_the_stairs_where_the_compare_label_finds_them(tmp_path):
    near = {s.name: s for chain in ("up", "down") for s in experts.CHAINS[chain] if s.checkpoints}
    assert sorted(near) == ["down-8", "up-7", "up-8", "up-9"]
    for stage in near.values():
        env = with_settings(get_preset("har-walk"), experts.stage_settings(stage, tmp_path)).env_config()
        assert env.activity.terrain_lead_m == 0.4 and env.activity.run_up_s == (0.5, 1.0)
        assert env.activity.run_up_share == 0.5 and stage.checkpoints == 18


def test_unknown_chain_or_stage_is_refused_by_name(capsys, tmp_path):
    with pytest.raises(SystemExit):
        experts.main(["--chains", "up,sideways", "--out", str(tmp_path)])
    assert "sideways" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        experts.main(["--chains", "up", "--through", "down-2", "--out", str(tmp_path)])
    assert "down-2" in capsys.readouterr().err


def test_a_stage_waits_for_the_one_it_starts_from(capsys, tmp_path):
    assert experts.main(["--chains", "landing", "--out", str(tmp_path)]) == 1
    assert "needs" in capsys.readouterr().err and not (tmp_path / "seed0" / "landing-1").exists()


@pytest.mark.slow
def test_a_stage_trained_is_skipped_and_one_cut_short_resumes(monkeypatch, capsys, tmp_path):
    rollout = 8 * 512
    chain = [experts.Stage("slope", "walk", rollout, experts.CHAINS["slope"][0].settings),
             experts.Stage("up-1", "slope", 2 * rollout, experts.CHAINS["up"][0].settings)]
    monkeypatch.setattr(experts, "CHAINS", {"slope": chain[:1], "up": chain[1:]})
    assert experts.main(["--chains", "slope", "--out", str(tmp_path)]) == 0
    assert experts.steps_done(tmp_path / "seed0" / "slope") == rollout
    assert experts.main(["--chains", "slope,up", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "slope: trained already (4,096 steps), skipped" in out
    assert experts.steps_done(tmp_path / "seed0" / "up-1") == 2 * rollout
    monkeypatch.setattr(experts, "CHAINS", {"slope": chain[:1], "up": [chain[1]._replace(steps=3 * rollout)]})
    assert experts.main(["--chains", "up", "--out", str(tmp_path)]) == 0  # asked for more: it resumes
    assert experts.steps_done(tmp_path / "seed0" / "up-1") == 3 * rollout


def _env_of(stage, root):
    return with_settings(get_preset("har-walk"), experts.stage_settings(stage, root)).env_config()


def test_the_30_degree_chains_train_on_that_body_in_the_mode_sized_to_it(tmp_path):
    stages = {s.name: s for chain in ("slope30", "up30", "down30") for s in experts.CHAINS[chain]}
    assert [(s.name, s.init) for s in stages.values()] == [
        ("slope30-1", "slope"), ("slope30-2", "slope30-1"), ("slope30-3", "slope30-2"), ("up30", "up-9"),
        ("up30-2", "up30"), ("down30-1", "walk"), ("down30-2", "down30-1"), ("down30-3", "down30-2")]
    envs = {name: _env_of(stage, tmp_path) for name, stage in stages.items()}
    assert all(env.body.ankle_range_deg == (-50.0, 30.0) for env in envs.values())
    assert _env_of(experts.CHAINS["down"][0], tmp_path).body.ankle_range_deg == (-50.0, 20.0)  # the body as it is
    for name in ("down30-1", "down30-2", "down30-3"):
        mode = dict(envs[name].activity.gait_changes_of("stairs_down"))
        assert mode == {"hip_swing_deg": 10.0, "descent_knee_deg": 60.0, "descent_ankle_deg": 28.0}
    slow = [_env_of(s, tmp_path) for s in experts.CHAINS["down30-cadence"]]  # the variant: the same, a slower clock
    assert [dict(e.activity.gait_changes_of("stairs_down")) for e in slow] == [{**mode, "cadence": 0.6}] * 2
    assert slow[1] == dataclasses.replace(envs["down30-2"], activity=slow[1].activity)
    walked_in = [name for name, env in envs.items() if env.activity.run_up_policy is not None]
    assert walked_in == ["up30", "up30-2", "down30-3"]
    assert {envs[n].activity.run_up_policy for n in walked_in} == {str(tmp_path / "slope30-1")}
    assert experts.needs(stages["down30-3"]) == {"down30-2", "slope30-1"}
    assert envs["down30-3"].activity.emphasis_of("stairs_down").speed_cap_mps == 0.4
    assert envs["down30-3"].activity.terrain_lead_m == 0.4 and stages["down30-3"].choose == "stairs_down"
    assert envs["slope30-3"].activity.choices == ("slope",) and envs["up30-2"].activity.choices == ("stairs_up",)


def test_the_climb_learnt_on_the_wider_ankle_is_the_up_chain_on_that_body(tmp_path):
    scratch, up = experts.CHAINS["up30-scratch"], experts.CHAINS["up"]
    assert [s.name for s in scratch] == [f"up30-scratch-{i}" for i in range(1, 10)]
    assert [s.init for s in scratch] == ["walk"] + [f"up30-scratch-{i}" for i in range(1, 9)]
    for ours, theirs in zip(scratch, up):
        env, old = _env_of(ours, tmp_path), _env_of(theirs, tmp_path)
        assert env.body.ankle_range_deg == (-50.0, 30.0) and ours.steps == theirs.steps
        walker = str(tmp_path / "slope30-1") if old.activity.run_up_policy else None
        assert env.activity.run_up_policy == walker
        assert env == dataclasses.replace(old, body=env.body, activity=dataclasses.replace(
            old.activity, run_up_policy=walker))


def test_list_names_the_start_a_stage_chooses_and_then_the_choice(capsys, tmp_path):
    assert experts.main(["--list", "--chains", "down30", "--seed", "1", "--out", str(tmp_path)]) == 0
    last = shlex.split(capsys.readouterr().out.splitlines()[-1])
    chosen_from = tmp_path / "seed1" / "down30-2"
    assert last[last.index("--init-from") + 1] == f"{chosen_from}/checkpoints/FEWEST_FALLS_STAIRS_DOWN"
    chosen_from.mkdir(parents=True)
    (chosen_from / experts.CHOICE_FILE).write_text('{"row": "stairs_down", "episodes": 30, "seed": 2000, '
                                                    '"chosen": "C/checkpoints/steps_000450560"}')
    assert experts.main(["--list", "--chains", "down30", "--seed", "1", "--out", str(tmp_path)]) == 0
    last = shlex.split(capsys.readouterr().out.splitlines()[-1])
    assert last[last.index("--init-from") + 1] == "C/checkpoints/steps_000450560"


@pytest.mark.slow
def test_a_start_is_chosen_by_falls_once_and_kept(monkeypatch, tmp_path):
    from exo2d.train import train

    folder = tmp_path / "down"
    preset = with_settings(get_preset("har-walk"), experts.stage_settings(experts.CHAINS["down30"][0], tmp_path))
    train(preset, folder, steps=2 * 4096, seed=0, progress_bar=False, checkpoints=2)
    chosen = experts.fewest_falls(folder, "stairs_down", episodes=2)
    record = __import__("json").loads((folder / experts.CHOICE_FILE).read_text())
    assert record["row"] == "stairs_down" and record["episodes"] == 2 and record["seed"] == 2000
    assert list(record["falls"])[-1] == str(folder) and len(record["falls"]) >= 2  # the checkpoints, then it
    assert chosen == record["chosen"] and all(0 <= n <= 2 for n in record["falls"].values())
    falls = list(record["falls"].values())
    assert record["falls"][chosen] == min(falls) and list(record["falls"]).index(chosen) == falls.index(min(falls))
    import exo2d.compare

    def measured_again(*args, **kwargs):
        raise AssertionError("the kept choice was measured again")

    monkeypatch.setattr(exo2d.compare, "_run", measured_again)
    assert experts.fewest_falls(folder, "stairs_down", episodes=2) == chosen  # read back
    with pytest.raises(AssertionError, match="measured again"):  # another question is measured
        experts.fewest_falls(folder, "stairs_down", episodes=3)


def test_the_tread_chain_is_the_up_chains_first_two_stages(tmp_path):
    up = experts.CHAINS["up"]
    assert tread.settings(0.02) == experts.stage_settings(up[0], tmp_path)
    assert tread.settings(0.04) == experts.stage_settings(up[1], tmp_path)


KEPT = BENCHMARKS / "experts"
SEED0 = KEPT / "seed0"
KEPT_FOLDERS = sorted(str(p.parent.relative_to(KEPT)) for p in KEPT.glob("seed*/**/policy.zip"))
"""Every kept training folder, as ``seedS/stage``."""


@pytest.mark.parametrize("kept", KEPT_FOLDERS)
def test_each_kept_expert_loads_and_acts_on_its_own_terrain(kept):
    from exo2d.compare import row_config
    from exo2d.env import Exo2DEnv
    from exo2d.policies import load_policy

    seed, *_, folder = kept.split("/")  # seed0/down-5, or seed0/ankle30/down-2 (the wider ankle's stages)
    policy = load_policy(KEPT / kept)  # weights and statistics as plain data: nothing runs when loaded
    checkpoint = re.fullmatch(r"(\d+)k", folder.split("-")[-1])  # "down-8-651k": a checkpoint, its steps in its name
    if checkpoint:
        assert round(policy.steps / 1000) == int(checkpoint[1])
    else:
        assert policy.steps >= 450_000
    row = {"slope": "slope", "up": "stairs_up", "down": "stairs_down", "walked": "stairs_down",
           "student": "stairs_down", "rl": "stairs_down", "ankle": "stairs_down", "slow": "walk"}[folder.split("-")[0]]
    env = Exo2DEnv(config=row_config(policy, row))
    obs, _ = env.reset(seed=0)
    action = policy(obs)
    assert action.shape == env.action_space.shape and np.all(np.isfinite(action))
    env.step(action)
    if seed == "seed0":  # seeds 1 and 2 keep whole chains, which the README names as ranges
        name = kept.split("/", 1)[1]
        assert f"`{name}`" in (KEPT / "README.md").read_text(), "each kept folder is in the README's table"


@pytest.mark.slow
def test_handover_runs_the_lead_until_the_streamed_label_then_the_model(monkeypatch):
    from exo2d.compare import CompareConfig, policy_controller
    from exo2d.policies import bundled_har_model, load_policy

    stairs = _script("stairs")
    calls = []

    def counted(name):
        policy = load_policy("har-walk")
        return lambda obs: (calls.append(name), policy(obs))[1]

    monkeypatch.setattr("exo2d.run_up.adapted_lead", lambda lead, env_config: counted("lead"))
    model = policy_controller("model", load_policy("har-walk"))
    model.policy = counted("model")
    gentle = CompareConfig(stair_rise_m=0.01)  # har-walk keeps walking up them past the first label
    infos = stairs._handed_over(model, "stairs_up", "walk-lead", bundled_har_model(), 0.2, 1, gentle)[0]
    assert len(calls) == len(infos) and calls[0] == "lead" and "model" in calls
    switched = calls.index("model")
    assert calls[switched:] == ["model"] * (len(calls) - switched), "no going back to the lead once told stairs"
    window_s = 2.56  # the bundled model's windows: no label before the first one is complete
    assert infos[switched]["time"] >= window_s
    env_config = stairs._evaluation_config(model.env_values, "stairs_up", True, 10.0, gentle)
    at, ahead = stairs._at_handover(infos, env_config.terrain.feature_start_m)
    told = infos[switched - 1]  # the step whose observation, the first one told stairs, went to the model
    assert told["told_activity"] == "stairs_up" and at == told["time"]
    front = max(x for x, _ in told["ankles"])
    assert ahead is None if front >= 1.0 else ahead == pytest.approx(env_config.terrain.feature_start_m - front)
    assert infos[0]["distance"] < told["distance"], "the lead walked before the label came"


def test_checkpoints_come_in_order_of_steps_then_the_final_policy_once(tmp_path):
    import shutil

    stairs = _script("stairs")
    run = tmp_path / "run"
    shutil.copytree(SEED0 / "up-6", run)
    for steps, source in ((300, "up-5"), (100, "up-2"), (600, "up-6")):  # the last one is the final policy's copy
        shutil.copytree(SEED0 / source, run / "checkpoints" / f"steps_{steps:09d}")
    (run / "checkpoints" / "steps_000000900").mkdir()  # an interrupted save: no policy in it
    assert stairs._with_checkpoints(str(run)) == [str(run / "checkpoints" / "steps_000000100"),
                                                   str(run / "checkpoints" / "steps_000000300"), str(run)]
    assert stairs._with_checkpoints("har-walk") == ["har-walk"]


def test_stairs_names_the_candidate_with_the_fewest_falls(monkeypatch, capsys):
    stairs = _script("stairs")
    monkeypatch.setattr(sys, "argv", ["stairs.py", str(SEED0 / "up-6"), str(SEED0 / "up-2"), "--rows", "stairs_up",
                                      "--episodes", "1", "--seed", "2000", "--rise", "0.05"])
    stairs.main()
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines[:2]] == [str(SEED0 / "up-6"), str(SEED0 / "up-2")]
    assert lines[2].startswith("fewest falls (") and "in 1 episodes, seeds 2000 on)" in lines[2]
    named = lines[2].split(": ", 1)[1].split(", ")
    fell = {line.split()[0]: "falls 100%" in line for line in lines[:2]}
    assert named == [m for m in fell if fell[m] == min(fell.values())]


def test_landings_say_where_on_the_tread_the_feet_land_and_when_the_zmp_is_over_the_edge():
    stairs = _script("stairs")

    def step(left, right, down, zmp, base_front, stable):
        return {"ankles": np.array([[left, 0.0], [right, 0.0]]), "foot_contacts": down, "zmp_x": zmp,
                "support_base": (min(left, right) - 0.05, base_front), "stability_cm": stable}

    # stairs from x = 1.0, treads of 0.3: the left lands 0.05 into the second tread, the right 0.25 into it
    episode = [step(1.05, 0.80, (1.0, 1.0), 0.9, 1.2, 1.0),    # standing at the top: no landing on the flight
               step(1.35, 0.80, (0.0, 1.0), 0.9, 0.97, 1.0),   # the left swings
               step(1.35, 0.80, (1.0, 1.0), 1.0, 1.5, 2.0),    # it lands; the right still before the flight
               step(1.35, 1.55, (1.0, 0.0), 1.2, 1.5, 2.0),    # the right swings (both on the flight from here)
               step(1.35, 1.55, (1.0, 1.0), 1.62, 1.72, 1.5),  # it lands, its toe past the edge at 1.6
               step(1.35, 1.55, (0.0, 1.0), 1.58, 1.72, 1.0)]  # base past the edge, the ZMP not
    found = stairs._landings([episode], 1.0, 0.3, 0.17)
    np.testing.assert_allclose(found["into_m"], [0.05, 0.25])
    assert found["toe_past"] == 1
    assert (found["steps"], found["base_past"], found["zmp_past"]) == (3, 2, 1)
    line = stairs._describe_landings(found, 0.3)
    assert "back, middle and front third 50%, 0%, 50%" in line and "toe past the edge 50%" in line
    assert "of 3 steps with a foot down, the support base past the edge in 67%, the ZMP past it and counted " \
           "stable in 33%" in line
    assert "toe" not in stairs._describe_landings(found, 0.3, edges=False)


def test_adaptation_prints_each_lead_and_label_source(capsys):
    adaptation = _script("adaptation")
    assert adaptation.main(["har-walk", "--episodes", "1", "--walk-s", "2", "--after-s", "1",
                            "--leads", "0.3,1.5"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("har-walk: walking 2 s, then stairs up 1 s; 1 episodes from seed 1000")
    cells = lines[1:]
    assert [line.split(",")[0] for line in cells] == [
        "stairs 0.3 m ahead", "stairs 0.3 m ahead", "stairs 1.5 m ahead", "stairs 1.5 m ahead"]
    assert "told the true activity: falls " in cells[0] and "told stairs up 0.00 s" in cells[0]
    assert "told the HAR label: falls " in cells[1] and "/1;" in cells[1]
    with pytest.raises(SystemExit):
        adaptation.main(["har-walk", "--labels", "psychic"])
    # a schedule shorter than the HAR model's window (the paper's 2.56 s SVM, by its shipped name): one line
    assert adaptation.main(["har-walk", "--har", "svm", "--episodes", "1", "--walk-s", "1", "--after-s", "1"]) == 2
    assert "the HAR model's window needs 128" in capsys.readouterr().err


def test_stairs_draws_each_episodes_run_up_from_a_range():
    stairs = _script("stairs")
    assert stairs._seconds_range("0.5:1.1") == (0.5, 1.1) and stairs._seconds_range("3") == (3.0, 3.0)
    for bad in ("1.1:0.5", "0", "soon"):
        with pytest.raises(Exception, match="expected"):
            stairs._seconds_range(bad)


blind = _script("blind_ppo")


def test_the_blind_stage_is_ppo_on_the_blind_students_env_on_the_experts_stairs(tmp_path):
    from exo2d.env import observation_names
    from exo2d.run_up import load_lead

    start = SEED0 / "rl-student"
    preset = blind.start_preset(start, blind.stage_settings(start, list(blind.ROWS)))
    env = preset.env_config()
    assert not env.activity.in_observation and env.activity.gaits == ()  # blind: no one-hot, no gait modes
    assert not any(name.startswith("activity_") for name in observation_names(env))
    assert env.residual_range_rad == 1.5 and env.memory_steps == (1, 2, 4, 8, 16)
    assert env.activity.choices == blind.ROWS and env.activity.run_up_share == 0.5
    assert env.terrain.step_rise_range_m == (0.12, 0.18) and env.terrain.step_rise_increment_m is None
    assert dict(env.activity.emphasis)["stairs_down"].speed_cap_mps == blind.DOWN_CAP_MPS
    assert dict(env.activity.emphasis)["stairs_up"].speed_cap_mps is None
    load_lead(env)  # the walker of the run-ups acts in this env (a told one could not: it reads the one-hot)
    assert any(str(start) in change.what for change in preset.changes)  # recorded in its preset.json


def test_the_run_ups_are_walked_by_the_start_itself_unless_a_lead_is_named(capsys):
    start = SEED0 / "student"
    assert blind.main(["--from", str(start), "--list"]) == 0
    assert f"activity.run_up_policy={start}" in capsys.readouterr().out
    assert blind.main(["--from", str(start), "--lead", str(SEED0 / "slope"), "--list"]) == 0
    assert f"activity.run_up_policy={SEED0 / 'slope'}" in capsys.readouterr().out


def test_blind_refuses_rows_it_does_not_train_and_a_start_that_is_no_training_folder(capsys, tmp_path):
    with pytest.raises(SystemExit):
        blind.main(["--rows", "stairs_up,walk", "--list"])
    assert "--rows" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        blind.main(["--from", str(tmp_path), "--list"])
    assert "not a training folder" in capsys.readouterr().err


@pytest.mark.slow
def test_a_blind_stage_trains_from_the_blind_student_and_resumes(capsys, tmp_path):
    from exo2d.policies import load_policy

    args = ["--experts", str(KEPT), "--out", str(tmp_path), "--checkpoints", "1"]
    assert blind.main([*args, "--steps", "4096"]) == 0
    folder = tmp_path / "seed0" / "blind-1"
    policy = load_policy(folder)
    assert policy.steps == 4096 and not policy.env_config.activity.in_observation
    assert blind.main([*args, "--steps", "8192"]) == 0  # run again with more: it resumes
    assert load_policy(folder).steps == 8192


def test_adaptation_switches_two_experts_by_the_label(capsys):
    adaptation = _script("adaptation")
    from exo2d.policies import load_policy

    up, slope = (str(BENCHMARKS / "experts" / "seed0" / name) for name in ("up-9", "slope"))
    walk, climber = load_policy(slope), load_policy(up)
    switch = adaptation.LabelSwitch(slope, climber)
    env = climber.make_env()
    obs, _ = env.reset(seed=3)
    told_walk, told_up = obs.copy(), obs.copy()
    told_walk[36:41], told_up[36:41] = [1, 0, 0, 0, 0], [0, 1, 0, 0, 0]
    assert np.allclose(switch(told_up), climber(told_up)) and np.allclose(switch(told_walk), walk(told_walk))
    assert not np.allclose(switch(told_walk), climber(told_walk))  # the two experts do differ there
    assert adaptation.main([up, "--walk", slope,
                            "--episodes", "1", "--walk-s", "2", "--after-s", "1", "--leads", "0.3",
                            "--labels", "truth"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"{slope} switched to {up} by the label")
    assert out[1].startswith("stairs 0.3 m ahead, told the true activity: falls ")
    # a walk that cannot read the climber's observation: one line, no traceback
    assert adaptation.main([up, "--walk", "stairs-blind", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adaptation.py: ") and "stairs" in err and len(err.splitlines()) == 1
