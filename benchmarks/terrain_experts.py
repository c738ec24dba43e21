"""Train one seed's terrain experts, the whole chain of docs/reference/training.md, in one command that resumes.

    python benchmarks/terrain_experts.py [--seed 0] [--out runs/experts] [--chains slope,up,down,landing]
        [--through STAGE] [--list]

The stairs issue's experts each stand on a chain of 900k-step stages, every stage ``exo2d train --preset
har-walk --init-from PREVIOUS`` with its own ``--set`` settings. The training reference described them stage by
stage; this script is that description as code, so that one command rebuilds them:

- ``slope``: the slope expert (it is also the students' walk): 900k steps from the bundled ``walk`` on slopes
  of -10 to +10 degrees;
- ``up``: the stairs-up expert, the tread mode, pace and clock's rate: 1.8M steps from ``walk`` on the adaptive
  2-16 cm curriculum, 900k on 4-16 cm, then three stages walked in by the slope expert on 10-18 cm (the 0.2 s
  blend; the third with half the starts at rest), then the compare's start (run-ups of 0.5-1.0 s, the stairs
  laid 0.7 m ahead, half the starts at rest), then three stages with the stairs laid 0.4 m ahead, where the
  compare's label finds them (18 checkpoints each, to choose among);
- ``down``: the stairs-down expert, one tread a step: 1.8M from ``walk`` on 2-16 cm (speed capped at 0.6 m/s),
  900k on 4-16, 900k on 12-18, two stages of 900k with the cap at 0.4 m/s, then short run-ups (0.3-1.2 s,
  half at rest), the compare's start, and one stage with the stairs 0.4 m ahead;
- ``descent`` (not in the default ``--chains``): nine variants of the descent, each 900k steps from down-8's
  651k checkpoint with 18 checkpoints: ``down-9`` (the control, down-8's settings again), a fall at 30 degrees of
  tilt, the clock's rate up to +-75 %, a residual of 0.4 rad, a memory of up to 32 steps, a terrain scan (not
  blind), the support base only where a sole has ground under it, each episode's tread drawn from 26-40 cm, and a
  cost for sole over a stair's edge (``GaitConfig.foothold_weight``; the training reference's "Going down: where
  the feet land");
- ``at-pace`` (not in the default): ``up-10``, 900k steps from ``up-9`` walked in for 2-6 s, so that the climber
  meets the stairs at the walk's own pace (about 2 m/s), as after a change of activity; ``up-11``, 900k from
  ``up-9`` walked in for 0.5-1.1 s in four episodes of five, handed over at every moment of the step, and
  ``up-12``, 1.8M more of the same;
- ``landing``: the walk on the landing after a climb: the slope expert, 900k steps twice with the stairs-up
  expert climbing 2-5 s before it takes over told "walk" (half the starts at rest);
- ``slope30``, ``up30``, ``down30`` (not in the default): the experts on the body whose ankle dorsiflexes to 30
  degrees, not 20 (the training reference's "A wider ankle"; ``--chains slope30,down30`` beside ``--chains
  up30``): ``slope30-1`` and ``-2``, 450k steps each from ``slope`` (``slope30-1`` walks the stairs experts in),
  and ``slope30-3``, 900k more; ``up30`` and ``up30-2``, 900k each from ``up-9``; ``down30-1``, 1.8M from
  ``walk``, and ``down30-2``, 900k, in the stairs-down mode sized to the ankle, then ``down30-3``, 900k walked in,
  from the checkpoint of ``down30-2`` that fell least in 30 descents from rest (seeds 2000 on: ``stairs.py
  --checkpoints``, chosen once and kept in ``down30-2/fewest_falls.json``); two variants, not kept:
  ``down30-cadence``, ``down30-1`` and ``-2`` with the mode's clock at 0.6 of the walk's, and ``up30-scratch``,
  the ``up`` chain itself learnt on that body from ``walk`` (walked in by ``slope30-1``), where ``up30``
  fine-tunes the 20 degree ankle's ``up-9``.

Each stage trains into ``OUT/seedS/STAGE``. A stage already trained to its steps is skipped, one cut short
(Ctrl-C, SIGTERM, a lost session) resumes, so the command can be run again until it prints its last stage.
``--list`` prints every stage as the ``exo2d train`` command it is, and trains nothing. Each stage prints its
wall time, and each chain its total at the end. One training uses one core: run two chains in two processes
(``--chains up`` beside ``--chains slope,down``); ``up`` and ``down`` wait for nothing but the slope expert,
``landing`` needs ``up`` done.
Measure an expert with ``benchmarks/stairs.py``, distil them with ``benchmarks/distill_terrains.py``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Dict, List, NamedTuple, Optional

from exo2d.activity import ActivityConfig
from exo2d.shaping import STAIRS_UP_TREAD_GAIT

UP_PACE_MPS = 0.55
"""Stairs up earns no more reward above this: one 30 cm tread a step at about 1.8 steps a second."""
DOWN_CAPS_MPS = (0.6, 0.4)
"""The stairs-down cap of the first three down stages, and of the rest (0.4 took 15 cm falls from 40 % to 17 %)."""
STAIRS_DOWN_GAIT = (("hip_swing_deg", 10.0),)
"""The stairs-down mode: the walk's reference with a one-tread step."""
COMMON = ("terrain.step_run_m=0.3", "memory_steps=[1,2,4,8,16]", "body.max_ankle_torque=60",
          "clock_rate_action=0.5")
"""Every stage: 30 cm treads, the frame-stack memory, the 60 N m ankle, the clock's rate as a seventh action."""


class Stage(NamedTuple):
    name: str
    """Its folder under OUT/seedS."""
    init: str
    """The stage it starts from, or a bundled policy."""
    steps: int
    settings: tuple
    """Its ``--set`` strings beyond COMMON ({slope} and {climber} stand for those stages' folders)."""
    checkpoints: Optional[int] = None
    """Checkpoints it saves (``exo2d train --checkpoints``); None: the preset's 6."""
    choose: Optional[str] = None
    """A comparison row: the stage starts from the checkpoint of ``init`` (or ``init`` itself) that fell least on
    it from rest (``fewest_falls``); None: from ``init``'s final policy."""


def _emphasis(caps: Dict[str, float]) -> str:
    rows = [[name, {**dataclasses.asdict(e), **({"speed_cap_mps": caps[name]} if name in caps else {})}]
            for name, e in ActivityConfig().emphasis]
    return f"activity.emphasis={json.dumps(rows)}"


def _gaits(**modes) -> str:
    return f"activity.gaits={json.dumps([[name, [list(f) for f in fields]] for name, fields in modes.items()])}"


def adaptive(low: float, high: float) -> tuple:
    """The adaptive stair curriculum from low to high (m), 1 cm up after a full episode, down after an early end."""
    return (f"terrain.step_rise_range_m=[{low},{high}]", "terrain.step_rise_increment_m=0.01")


UP = (  # [1:], the tread mode and the pace, also go with the climber before the landing
    'activity.choices=["stairs_up"]', _gaits(stairs_up=STAIRS_UP_TREAD_GAIT), _emphasis({"stairs_up": UP_PACE_MPS}))
WALKED_IN = ("activity.run_up_policy={slope}", "activity.mode_blend_s=0.2")
COMPARE_START = ("activity.run_up_s=[0.5,1.0]", "activity.terrain_lead_m=0.7", "activity.run_up_share=0.5")
NEAR_START = ("activity.run_up_s=[0.5,1.0]", "activity.terrain_lead_m=0.4", "activity.run_up_share=0.5")
"""The compare's start as it is: when its streamed label comes (0.63 s), the first stair is 0.32-0.47 m ahead of
the front ankle (``benchmarks/stairs.py --handover``), not the 0.7 m of COMPARE_START."""
AT_PACE_START = ("activity.run_up_s=[2.0,6.0]", "activity.terrain_lead_m=0.4", "activity.run_up_share=0.5")
"""Walked in for 2-6 s, at the walk's own pace (about 2 m/s), not the 1 m/s that 0.5-1 s of run-up reaches: how a
walker meets the stairs after a change of activity (the compare's adaptation test and course)."""
EVERY_PHASE_START = ("activity.run_up_s=[0.5,1.1]", "activity.terrain_lead_m=0.4", "activity.run_up_share=0.8")
"""Walked in for 0.5-1.1 s, more than a step of the walk's clock (0.56 s), in four episodes of five: a handover at
every moment of the step, where ``up-9`` holds only at some (``stairs.py --run-up-s 0.5:1.1``)."""
CHOOSING_CHECKPOINTS = 18
"""Checkpoints of the NEAR_START stages, one every 50k steps, to choose among on other seeds (``stairs.py
--checkpoints --seed 2000``)."""


def _down(cap: float, gait: tuple = STAIRS_DOWN_GAIT) -> tuple:
    return ('activity.choices=["stairs_down"]', _gaits(stairs_down=gait), _emphasis({"stairs_down": cap}))


DOWN_8 = _down(DOWN_CAPS_MPS[1]) + adaptive(0.12, 0.18) + WALKED_IN + NEAR_START
"""The settings of down-8, and of the descent's variants before their own change."""
DESCENT_FROM = "down-8/checkpoints/steps_000651264"
"""Where the descent's variants start: down-8's checkpoint with the fewest falls on seeds 2000 (``down-8-651k``)."""

BODY_30 = ("body.ankle_range_deg=[-50,30]",)
"""The body of the ``*30`` chains: the ankle dorsiflexes to 30 degrees (20 in ``BodyConfig``), so that a trailing
leg standing on its tread can lower the body most of a 15 cm stair (``shaping.flat_foot_stance``)."""
STAIRS_DOWN_30_GAIT = STAIRS_DOWN_GAIT + (("descent_knee_deg", 60.0), ("descent_ankle_deg", 28.0))
"""The stairs-down mode on that body: the one-tread step, and a trailing knee bent 60 degrees with the ankle's 28
over the foot (12 cm lower, the hip over the flat foot). With the clock at 0.6 of the walk's as well (``cadence``,
the ``down30-cadence`` variant), seed 2 fell in 10 % where it fell in 37 %, but seeds 0 and 1 in 83 % and 23 %
where they fell in 3 % and 7 %."""
STAIRS_DOWN_30_SLOW_GAIT = STAIRS_DOWN_30_GAIT + (("cadence", 0.6),)
"""The ``down30-cadence`` variant's mode: the clock at 0.6 of the walk's cadence, about 1.1 steps a second."""
SLOPE = ('activity.choices=["slope"]', "terrain.slope_range_deg=[-10,10]")
WALKED_IN_30 = ("activity.run_up_policy={slope30}", "activity.mode_blend_s=0.2")
"""Walked in by ``slope30-1``, the slope expert on the same body (a run-up walker must have the env's body)."""
CHOOSING_SEED, CHOOSING_EPISODES = 2000, 30
"""Where a stage with ``Stage.choose`` finds its start: the episodes and first seed of the measurement."""

UP_STAGES: List[Stage] = [
    Stage("up-1", "walk", 1_800_000, UP + adaptive(0.02, 0.16)),
    Stage("up-2", "up-1", 900_000, UP + adaptive(0.04, 0.16)),
    Stage("up-3", "up-2", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN),
    Stage("up-4", "up-3", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN),
    Stage("up-5", "up-4", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN + ("activity.run_up_share=0.5",)),
    Stage("up-6", "up-5", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN + COMPARE_START),
    *[Stage(f"up-{i}", f"up-{i - 1}", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN + NEAR_START,
            CHOOSING_CHECKPOINTS) for i in (7, 8, 9)],
]
"""The stairs-up chain."""


def _on_body_30(stage: Stage, old: str, new: str) -> Stage:
    """``stage`` on the 30 degree ankle, renamed from ``old`` to ``new``, walked in by ``slope30-1``."""
    settings = tuple("activity.run_up_policy={slope30}" if s == WALKED_IN[0] else s for s in stage.settings)
    return Stage(stage.name.replace(old, new), stage.init.replace(old, new), stage.steps, settings + BODY_30,
                 stage.checkpoints)


CHAINS: Dict[str, List[Stage]] = {
    "slope": [Stage("slope", "walk", 900_000, SLOPE)],
    "up": UP_STAGES,
    "down": [
        Stage("down-1", "walk", 1_800_000, _down(DOWN_CAPS_MPS[0]) + adaptive(0.02, 0.16)),
        Stage("down-2", "down-1", 900_000, _down(DOWN_CAPS_MPS[0]) + adaptive(0.04, 0.16)),
        Stage("down-3", "down-2", 900_000, _down(DOWN_CAPS_MPS[0]) + adaptive(0.12, 0.18)),
        Stage("down-4", "down-3", 900_000, _down(DOWN_CAPS_MPS[1]) + adaptive(0.12, 0.18)),
        Stage("down-5", "down-4", 900_000, _down(DOWN_CAPS_MPS[1]) + adaptive(0.12, 0.18)),
        Stage("down-6", "down-5", 900_000, _down(DOWN_CAPS_MPS[1]) + adaptive(0.12, 0.18) + WALKED_IN
              + ("activity.run_up_s=[0.3,1.2]", "activity.run_up_share=0.5")),
        Stage("down-7", "down-6", 900_000, _down(DOWN_CAPS_MPS[1]) + adaptive(0.12, 0.18) + WALKED_IN
              + COMPARE_START),
        Stage("down-8", "down-7", 900_000, DOWN_8, CHOOSING_CHECKPOINTS),
    ],
    "descent": [  # the variants of the descent, each 900k from down-8's 651k checkpoint (the kept down-8-651k)
        Stage(name, DESCENT_FROM, 900_000, DOWN_8 + extra, CHOOSING_CHECKPOINTS) for name, extra in (
            ("down-9", ()),  # the control: the same settings again
            ("down-9-tilt30", ("fall_tilt_deg=30",)),
            ("down-9-clock75", ("clock_rate_action=0.75",)),
            ("down-9-residual40", ("residual_range_rad=0.4",)),
            ("down-9-memory32", ("memory_steps=[1,2,4,8,16,24,32]",)),
            ("down-9-scan", (f"terrain_scan_m={json.dumps([round(0.05 * k - 0.2, 2) for k in range(21)])}",)),
            ("down-9-ground", ("har_reward.ground_support=true",)),
            ("down-9-treads", ("terrain.step_run_range_m=[0.26,0.4]",)),  # each episode's tread drawn
            ("down-9-foothold", ("gait.foothold_weight=50",)),  # a cost for sole over a stair's edge
        )
    ],
    "at-pace": [  # not in the default: the climber met at the walk's pace, as after a change of activity
        Stage("up-10", "up-9", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN + AT_PACE_START, CHOOSING_CHECKPOINTS),
        Stage("up-11", "up-9", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN + EVERY_PHASE_START, CHOOSING_CHECKPOINTS),
        Stage("up-12", "up-11", 1_800_000, UP + adaptive(0.10, 0.18) + WALKED_IN + EVERY_PHASE_START,
              CHOOSING_CHECKPOINTS),
    ],
    "landing": [
        Stage(f"landing-{i}", init, 900_000,
              ('activity.choices=["walk"]', "terrain.step_rise_range_m=[0.12,0.18]") + UP[1:] + WALKED_IN
              + ('activity.run_up_legs=[["stairs_up", "{climber}", [2.0, 5.0]]]', "activity.run_up_share=0.5"))
        for i, init in ((1, "slope"), (2, "landing-1"))
    ],
    "slope30": [Stage("slope30-1", "slope", 450_000, SLOPE + BODY_30),
                Stage("slope30-2", "slope30-1", 450_000, SLOPE + BODY_30),
                Stage("slope30-3", "slope30-2", 900_000, SLOPE + BODY_30)],
    "up30": [Stage("up30", "up-9", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN_30 + NEAR_START + BODY_30,
                   CHOOSING_CHECKPOINTS),
             Stage("up30-2", "up30", 900_000, UP + adaptive(0.10, 0.18) + WALKED_IN_30 + NEAR_START + BODY_30,
                   CHOOSING_CHECKPOINTS)],
    "down30": [
        Stage("down30-1", "walk", 1_800_000, _down(DOWN_CAPS_MPS[0], STAIRS_DOWN_30_GAIT) + adaptive(0.02, 0.16)
              + BODY_30),
        Stage("down30-2", "down30-1", 900_000, _down(DOWN_CAPS_MPS[0], STAIRS_DOWN_30_GAIT) + adaptive(0.04, 0.16)
              + BODY_30, 9),
        Stage("down30-3", "down30-2", 900_000, _down(DOWN_CAPS_MPS[1], STAIRS_DOWN_30_GAIT) + adaptive(0.12, 0.18)
              + WALKED_IN_30 + NEAR_START + BODY_30, CHOOSING_CHECKPOINTS, choose="stairs_down"),
    ],
    "up30-scratch": [_on_body_30(stage, "up-", "up30-scratch-") for stage in UP_STAGES],  # not in the default
    "down30-cadence": [  # not in the default: down30-1 and -2 with the mode's clock at 0.6 of the walk's
        Stage(f"down30-cadence-{i}", init, steps, _down(DOWN_CAPS_MPS[0], STAIRS_DOWN_30_SLOW_GAIT) + rise + BODY_30,
              checkpoints)
        for i, init, steps, rise, checkpoints in ((1, "walk", 1_800_000, adaptive(0.02, 0.16), None),
                                                   (2, "down30-cadence-1", 900_000, adaptive(0.04, 0.16), 9))
    ],
}
CLIMBER = "up-5"
"""The stairs-up expert that climbs before the landing (walked in, half the starts at rest)."""


def folder_of(root: Path, name: str) -> str:
    """A stage's folder, or a bundled policy's name as it is."""
    return name if name == "walk" else str(root / name)


WALKERS = {"slope": "slope", "climber": CLIMBER, "slope30": "slope30-1"}
"""The stages a ``{name}`` in a stage's settings stands for."""


def stage_settings(stage: Stage, root: Path) -> List[str]:
    settings = list(COMMON)
    for setting in stage.settings:
        for name, walker in WALKERS.items():
            setting = setting.replace("{" + name + "}", folder_of(root, walker))
        settings.append(setting)
    return settings


CHOICE_FILE = "fewest_falls.json"
"""Where ``fewest_falls`` keeps its choice, in the folder it chose among."""


def fewest_falls(folder: Path, row: str, episodes: int = CHOOSING_EPISODES, seed: int = CHOOSING_SEED) -> str:
    """The checkpoint of ``folder`` (or ``folder`` itself) that fell least in ``episodes`` episodes of ``row``
    from rest, seeds ``seed`` on, as ``benchmarks/stairs.py FOLDER --checkpoints --rows ROW`` measures them (the
    first of a tie). The choice and every candidate's falls go to ``folder/fewest_falls.json``; a choice made
    there before for the same row, episodes and seed is read back, not measured again."""
    from exo2d.compare import CompareConfig, _episode_metrics, _run, policy_controller
    from exo2d.outputs import write_text
    from exo2d.policies import load_policy

    asked = {"row": row, "episodes": episodes, "seed": seed}
    chosen = kept_choice(folder, row, episodes, seed)
    if chosen is not None:
        return chosen
    sys.path.insert(0, str(Path(__file__).parent))
    try:
        from stairs import _with_checkpoints  # the candidates stairs.py --checkpoints measures
    finally:
        sys.path.pop(0)
    config = CompareConfig(seed=seed)
    falls: Dict[str, int] = {}
    for candidate in _with_checkpoints(str(folder)):
        controller = policy_controller(candidate, load_policy(candidate))
        falls[candidate] = sum(_episode_metrics(_run(controller, row, 10.0, seed + k, config)[0])["fell"]
                               for k in range(episodes))
        print(f"  {candidate}: {falls[candidate]} falls in {episodes} episodes of {row}", flush=True)
    chosen = min(falls, key=falls.get)  # the first of the fewest, in the order of steps
    write_text(folder / CHOICE_FILE, json.dumps({**asked, "chosen": chosen, "falls": falls}, indent=1) + "\n")
    return chosen


def kept_choice(folder: Path, row: str, episodes: int = CHOOSING_EPISODES, seed: int = CHOOSING_SEED
                ) -> Optional[str]:
    """The choice ``fewest_falls`` made in ``folder`` for this row, episodes and seed; None: none made."""
    kept = folder / CHOICE_FILE
    if not kept.is_file():
        return None
    record = json.loads(kept.read_text(encoding="utf-8"))
    same = all(record.get(k) == v for k, v in {"row": row, "episodes": episodes, "seed": seed}.items())
    return record["chosen"] if same else None


def start_of(stage: Stage, root: Path) -> str:
    """The folder ``stage`` starts from: its ``init``'s, or with ``choose`` the one ``fewest_falls`` chose there
    (measuring it the first time)."""
    start = folder_of(root, stage.init)
    return fewest_falls(Path(start), stage.choose) if stage.choose else start


def planned_start(stage: Stage, root: Path) -> str:
    """``start_of`` for ``--list``: the choice where it was made, else a placeholder that names it."""
    if not stage.choose:
        return folder_of(root, stage.init)
    chosen = kept_choice(root / stage.init, stage.choose)
    return chosen or f"{root / stage.init}/checkpoints/FEWEST_FALLS_{stage.choose.upper()}"


def command(stage: Stage, root: Path, seed: int, start: Optional[str] = None) -> str:
    words = ["exo2d", "train", "--preset", "har-walk", "--init-from", start or planned_start(stage, root), "--seed",
             str(seed), "--steps", str(stage.steps), "--out", folder_of(root, stage.name)]
    if stage.checkpoints is not None:
        words += ["--checkpoints", str(stage.checkpoints)]
    for setting in stage_settings(stage, root):
        words += ["--set", setting]
    return shlex.join(words)


def needs(stage: Stage) -> set:
    """The stages ``stage`` stands on: the one it starts from, and the walkers of its run-ups."""
    text = "".join(stage.settings)
    return ({stage.init.split("/")[0]} | {walker for name, walker in WALKERS.items() if "{" + name + "}" in text}
            ) - {"walk"}


def steps_done(folder: Path) -> Optional[int]:
    """How many steps the training in ``folder`` has saved, in its model or its last checkpoint (None: none)."""
    from exo2d.model_files import saved_steps
    from exo2d.train import MODEL_FILE, resume_point

    point = resume_point(folder)
    return None if point is None else saved_steps(point / MODEL_FILE)


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="runs/experts", help="stages go to OUT/seedS/STAGE")
    parser.add_argument("--chains", default="slope,up,down,landing",
                        help=f"of {', '.join(CHAINS)}, in order (descent, at-pace and the *30 chains: not in the "
                             "default)")
    parser.add_argument("--through", help="stop after this stage")
    parser.add_argument("--list", action="store_true", help="print the stages' commands and train nothing")
    args = parser.parse_args(argv)
    chains = [c.strip() for c in args.chains.split(",") if c.strip()]
    unknown = [c for c in chains if c not in CHAINS]
    if unknown or not chains:
        parser.error(f"--chains: unknown chain(s) {unknown}: expected some of {', '.join(CHAINS)}")
    stages = [(c, s) for c in chains for s in CHAINS[c]]
    if args.through is not None and args.through not in [s.name for _, s in stages]:
        parser.error(f"--through: no stage {args.through!r} in {', '.join(s.name for _, s in stages)}")
    root = Path(args.out) / f"seed{args.seed}"
    if args.list:
        for _, stage in stages:
            print(command(stage, root, args.seed))
        return 0

    from exo2d.presets import get_preset, with_settings
    from exo2d.train import train

    by_name = {s.name: s for chain in CHAINS.values() for s in chain}
    walls: Dict[str, float] = {}
    for chain, stage in stages:
        out = root / stage.name
        done = steps_done(out)
        if done is not None and done >= stage.steps:
            print(f"{stage.name}: trained already ({done:,} steps), skipped", flush=True)
        else:
            for needed in sorted(needs(stage)):
                have = steps_done(root / needed)
                if have is None or have < by_name[needed].steps:
                    print(f"terrain_experts: {stage.name} needs {root / needed} trained first (run its chain)",
                          file=sys.stderr)
                    return 1
            preset = with_settings(get_preset("har-walk"), stage_settings(stage, root))
            started = time.perf_counter()
            if stage.choose:
                print(f"{stage.name}: choosing its start among {root / stage.init}'s checkpoints", flush=True)
            start = start_of(stage, root)
            print(f"{stage.name}: {command(stage, root, args.seed, start)}", flush=True)
            result = train(preset, out, steps=stage.steps, seed=None if done is not None else args.seed,
                           progress_bar=False, resume=done is not None, init_from=start,
                           checkpoints=stage.checkpoints)
            wall = time.perf_counter() - started
            walls[chain] = walls.get(chain, 0.0) + wall
            print(f"{stage.name}: {result.steps:,} steps in {wall / 60:.1f} min"
                  f"{' (interrupted: run again to resume)' if result.interrupted else ''}", flush=True)
            if result.interrupted:
                return 130
        if stage.name == args.through:
            break
    for chain, wall in walls.items():  # the stairs issue asks for 20 minutes on 2 cores per terrain policy
        print(f"chain {chain}: {wall / 60:.1f} min for the stages trained now (one core)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
