"""PPO blind on the stairs: the ``rl`` controller trained as the experts were, from the blind student.

    python benchmarks/blind_ppo.py --seed S [--experts benchmarks/experts] [--out runs/blind] [--steps 900000]
        [--stage NAME] [--from FOLDER] [--lead FOLDER] [--rows stairs_up,stairs_down] [--std 0.02]
        [--critic-warmup 100000] [--lr 5e-5] [--list]

The stairs issue's part 2 asks for ``rl`` (the same training as ``har-rl``, without the label) beside it. The
blind students (``seedS/rl-student``, ``exo2d distill --no-label``) imitate told experts: they cannot learn what
a walker does at a drop it is not told of, because every expert they copy was told. This script is the other
"same training": PPO, on the blind student's own env (no one-hot, no gait modes, actions of 1.5 rad around the
walk's reference, the experts' memory, ankle motor and clock), on the experts' stairs (12-18 cm, 30 cm treads),
up and down drawn per episode, half the starts walked in for 0.5-1.0 s with the stairs laid 0.4 m ahead, as the
experts' last stages (walked in by the start itself, or ``--lead``: a told walker cannot read a blind env's
observation); the descent's speed cap (0.4 m/s) is the down experts'.
Siekmann et al. (RSS 2021) learnt blind stairs this way: PPO, a memory, proprioception only, stairs randomised.

PPO starts from the student as it is: its exploration noise small (``--std``), its observation statistics held
(``PPOConfig.hold_obs_statistics``: updated on the stairs, they changed the student before PPO moved it) and, for
the first ``--critic-warmup`` steps, only its value network learning (``PPOConfig.critic_warmup_steps``: the
student's critic never learnt its returns, and PPO moved by it undid the student within 100k steps).

``--from EXPERTS/seedS/student`` does the same for the told student, on its own env (the one-hot and the modes).

Each run trains ``OUT/seedS/STAGE`` from ``--from`` (default: the seed's ``rl-student``) and resumes when run
again. Measure it as the compare does with ``benchmarks/stairs.py OUT/seedS/STAGE --rows stairs_up,stairs_down
--episodes 30 --seed 2000`` (the choosing seeds), and with ``exo2d compare --rl OUT/seedS/STAGE``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shlex
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional

ROWS = ("stairs_up", "stairs_down")
"""The activities a stage trains on, drawn per episode."""
DOWN_CAP_MPS = 0.4
"""The down experts' speed cap on stairs down (m/s)."""


def stage_settings(lead: Path, rows: List[str]) -> List[str]:
    """The ``--set`` settings of a stage, on top of the start's own env; ``lead`` walks the run-ups in. The heights
    are drawn, not the adaptive curriculum's: that starts at 12 cm, where seed 0's blind student trips at the first
    riser in 9 of 10 episodes, so no env's stairs would ever rise."""
    return [f"activity.choices={json.dumps(rows)}", "activity.period_s=0",
            f"activity.run_up_policy={lead}", "activity.run_up_s=[0.5,1.0]",
            "activity.run_up_share=0.5", "activity.terrain_lead_m=0.4",
            "terrain.step_rise_range_m=[0.12,0.18]", "terrain.step_rise_increment_m=null",
            "terrain.slope_range_deg=null"]


def start_preset(start: Path, settings: List[str]) -> Any:
    """The ``har-walk`` preset on ``start``'s recorded env (a student's), its descent capped, and ``settings``."""
    from exo2d.presets import Change, get_preset, with_settings

    env: Dict[str, Any] = json.loads((start / "preset.json").read_text())["env"]
    emphasis = [[name, dict(values, **({"speed_cap_mps": DOWN_CAP_MPS} if name == "stairs_down" else {}))]
                for name, values in env["activity"]["emphasis"]]
    env["activity"] = dict(env["activity"], emphasis=emphasis)
    base = get_preset("har-walk")
    preset = dataclasses.replace(base, env=env, changes=base.changes + (Change(
        what=f"the env recorded by the student {start} (its observation, modes and actions); stairs down capped at "
             f"{DOWN_CAP_MPS} m/s", why="PPO on the stairs from a distilled student (benchmarks/blind_ppo.py)"),))
    return with_settings(preset, settings)


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--experts", default="benchmarks/experts", help="the kept experts (EXPERTS/seedS/...)")
    parser.add_argument("--out", default="runs/blind", help="the stage goes to OUT/seedS/STAGE")
    parser.add_argument("--stage", default="blind-1")
    parser.add_argument("--from", dest="start", help="start from this folder (default: EXPERTS/seedS/rl-student; "
                                                     "EXPERTS/seedS/student is the told student, on its own env)")
    parser.add_argument("--lead", help="the walker of the run-ups (default: the start itself)")
    parser.add_argument("--steps", type=int, default=900_000)
    parser.add_argument("--rows", default=",".join(ROWS), help=f"of {', '.join(ROWS)}, drawn per episode")
    parser.add_argument("--std", type=float, default=0.02,
                        help="every action's exploration std at the start (of the 1.5 rad range: 0.02 is 0.03 rad; "
                             "at 0.05 every training episode fell and PPO learnt to fall sooner)")
    parser.add_argument("--critic-warmup", type=int, default=100_000,
                        help="env steps in which only the value network learns (the student's critic never learnt "
                             "its returns; without it PPO undid the student within 100k steps)")
    parser.add_argument("--lr", type=float, default=5e-5,
                        help="Adam's step (the experts' 3e-4 undid the student in 100k steps, though no weight of "
                             "its action layer moved by more than 0.007)")
    parser.add_argument("--checkpoints", type=int, default=9)
    parser.add_argument("--list", action="store_true", help="print the settings and train nothing")
    args = parser.parse_args(argv)
    rows = [r.strip() for r in args.rows.split(",") if r.strip()]
    if not rows or any(r not in ROWS for r in rows):
        parser.error(f"--rows: expected some of {', '.join(ROWS)}, got {args.rows!r}")
    seed_folder = Path(args.experts) / f"seed{args.seed}"
    start = Path(args.start) if args.start else seed_folder / "rl-student"
    if not (start / "preset.json").is_file():
        parser.error(f"--from: {start} is not a training folder (no preset.json)")
    settings = stage_settings(Path(args.lead) if args.lead else start, rows)
    print("settings: " + " ".join(f"--set {shlex.quote(s)}" for s in settings), flush=True)
    if args.list:
        return 0

    from exo2d.presets import with_ppo_settings
    from exo2d.train import train

    preset = with_ppo_settings(start_preset(start, settings), [f"warm_start_std={args.std}",
                                                                  f"critic_warmup_steps={args.critic_warmup}",
                                                                  "hold_obs_statistics=true",
                                                                  f"learning_rate={args.lr}"])
    out = Path(args.out) / f"seed{args.seed}" / args.stage
    resume = (out / "policy.zip").is_file()
    started = time.perf_counter()
    result = train(preset, out, steps=args.steps, seed=None if resume else args.seed, progress_bar=False,
                   resume=resume, init_from=str(start), checkpoints=args.checkpoints)
    print(f"{out}: {result.steps:,} steps in {(time.perf_counter() - started) / 60:.1f} min"
          f"{' (interrupted: run again to resume)' if result.interrupted else ''}", flush=True)
    return 130 if result.interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
