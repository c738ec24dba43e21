"""How far trained policies get on stairs and slopes, told the true activity from the start.

    python benchmarks/stairs.py MODEL [MODEL ...] [--rise 0.15] [--run 0.30] [--episodes 5]
                                [--rows stairs_up,stairs_down] [--run-up LEAD [--run-up-s 3]
                                [--leg ACTIVITY POLICY SECONDS ...] [--label-delay S]]
                                [--handover LEAD --har HAR_MODEL [--hop 0.2]] [--seed 1000]
                                [--checkpoints]

Each MODEL (a training folder or a bundled policy) walks ``--episodes`` episodes of 10 s (env
seeds ``--seed`` on, by default the compare's 1000) of each row in the env ``exo2d compare`` uses
for it, its gait modes included, but told the true activity from the first step (``exo2d compare``
tells it what the HAR model recognises, "walk" until the first window is complete). The stairs attempts in
docs/reference/training.md were measured with it. Prints falls, speed, distance and time per row,
and the steps: their mean length (front ankle ahead of the back one at each landing, in m and in
treads) and how many a second.

With ``--run-up LEAD`` each episode starts at walking speed instead: the policy LEAD walks it
in on flat ground for ``--run-up-s`` seconds, told "walk", then the row's ground begins
``ActivityConfig.terrain_lead_m`` ahead and MODEL, told the row's activity, takes over for the
10 s (``exo2d.run_up.RunUp``: as a transition of the course meets it, the label on time). Speed
and distance are then from the handover. Each ``--leg ACTIVITY POLICY SECONDS`` adds a leg to the
run-up after the walk: POLICY, told ACTIVITY, walks on that activity's ground for SECONDS before the
handover (``--rows walk --leg stairs_up CLIMBER 4``: MODEL starts on the landing after a climb).
``--label-delay S`` tells MODEL the row's activity only S seconds after the handover (until then
what the run-up did last, as a streamed HAR label arrives late: 0.66 s median with 32-sample
windows, docs/reference/har.md).

With ``--handover LEAD --har HAR_MODEL [--hop 0.2]`` each episode is a row of ``exo2d compare --hop``
itself (its env, its IMU recording, the label streamed by HAR_MODEL) with a perfect switch for a
controller: LEAD acts while the label says "walk", MODEL once it says anything else. A student
distilled from LEAD and MODEL can at best do what this does: it measures the experts at the start
``compare`` gives them. It also prints when the label came, and how far the first stair was then ahead
of the walker's front ankle.

``--checkpoints`` measures each MODEL's checkpoints as well and names the one with the fewest falls.
Choose on seeds the report does not use (``--seed 2000 --episodes 60``), then measure the chosen one
on the compare's seeds: the best of many on the same seeds is flattered by its luck.
"""

from __future__ import annotations

import argparse

import numpy as np

from exo2d.compare import (COMPARE_ACTIVITIES, CompareConfig, _episode_metrics, _evaluation_config, _run,
                           policy_controller)
from exo2d.gait import gait_stats
from exo2d.policies import load_policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", metavar="MODEL")
    parser.add_argument("--rise", type=float, default=0.15, help="stair rise (m; default 0.15)")
    parser.add_argument("--run", type=float, default=0.30, help="stair tread (m; default 0.30)")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=CompareConfig.seed,
                        help=f"the first episode's seed (default {CompareConfig.seed}, the compare's; choose "
                             "policies on other seeds, e.g. 2000, and report them on these)")
    parser.add_argument("--rows", default="stairs_up,stairs_down", help="comma-separated, of "
                                                                        f"{', '.join(COMPARE_ACTIVITIES)}")
    parser.add_argument("--run-up", metavar="LEAD", help="a walking policy that walks each episode in (see above)")
    parser.add_argument("--run-up-s", type=float, default=3.0, help="seconds of the run-up (default 3)")
    parser.add_argument("--leg", nargs=3, action="append", default=[], metavar=("ACTIVITY", "POLICY", "SECONDS"),
                        help="a leg of the run-up after the walk (repeatable; see above)")
    parser.add_argument("--label-delay", type=float, default=0.0, metavar="S",
                        help="with --run-up: seconds after the handover before MODEL is told the row (default 0)")
    parser.add_argument("--handover", metavar="LEAD", help="the compare's start: LEAD acts while the streamed "
                                                             "label says walk, MODEL after (see above)")
    parser.add_argument("--har", metavar="HAR_MODEL", help="with --handover: the HAR model that streams the label")
    parser.add_argument("--hop", type=float, default=0.2, help="with --handover: seconds between labels")
    parser.add_argument("--checkpoints", action="store_true",
                        help="measure each MODEL's checkpoints too (MODEL/checkpoints/steps_*), and name the one "
                             "with the fewest falls")
    args = parser.parse_args()
    if (args.leg or args.label_delay) and not args.run_up:
        parser.error("--leg and --label-delay go with --run-up")
    if args.handover and (args.run_up or not args.har):
        parser.error("--handover needs --har and goes without --run-up")
    config = CompareConfig(stair_rise_m=args.rise, stair_run_m=args.run, seed=args.seed)
    models = [candidate for model in args.models for candidate in (_with_checkpoints(model) if args.checkpoints
                                                                   else [model])]
    falls = {}
    for model in models:
        controller = policy_controller(model, load_policy(model))
        for row in args.rows.split(","):
            if args.run_up:
                legs = [(name, policy, float(seconds)) for name, policy, seconds in args.leg]
                walk_in = _walk_in(controller, row, args.run_up, args.run_up_s, config, legs, args.label_delay)
                episodes = [walk_in(config.seed + k) for k in range(args.episodes)]
            elif args.handover:
                episodes = _handed_over(controller, row, args.handover, args.har, args.hop, args.episodes, config)
            else:
                episodes = [_run(controller, row, 10.0, config.seed + k, config)[0] for k in range(args.episodes)]
            runs = [_episode_metrics(infos) for infos in episodes]
            falls[model] = falls.get(model, 0) + sum(r["fell"] for r in runs)
            distances = [r["distance_m"] for r in runs]
            gaits = [gait_stats(infos, [0.0] * len(infos), runs[k]["fell"]) for k, infos in enumerate(episodes)]
            lengths = [f[2] for g in gaits for f in g.footfalls]
            step_length = float(np.mean(lengths)) if lengths else float("nan")
            cadence = sum(len(g.footfalls) for g in gaits) / sum(g.seconds for g in gaits)
            print(f"{model}  {row} ({args.rise:g} m stairs): falls {np.mean([r['fell'] for r in runs]):.0%}, "
                  f"speed {np.mean([r['speed_mps'] for r in runs]):.2f} m/s, distance {np.mean(distances):.2f} m "
                  f"(least {np.min(distances):.2f}), {np.mean([r['time_s'] for r in runs]):.1f} s; steps of "
                  f"{step_length:.2f} m ({step_length / args.run:.1f} treads), {cadence:.2f} a second", flush=True)
            if args.handover:
                stairs_at = _evaluation_config(controller.env_values, row, True, 10.0, config).terrain.feature_start_m
                at = [_at_handover(infos, stairs_at) for infos in episodes]
                ahead = [a for _, a in at if a is not None]
                print(f"  handed over at {min(t for t, _ in at):.2f}-{max(t for t, _ in at):.2f} s"
                      + (f", the first stair {min(ahead):.2f}-{max(ahead):.2f} m ahead of the front ankle" if ahead
                         else ""), flush=True)
    if len(models) > 1:
        fewest = min(falls.values())
        print(f"fewest falls ({fewest} in {args.episodes * len(args.rows.split(','))} episodes, seeds "
              f"{args.seed} on): {', '.join(m for m in models if falls[m] == fewest)}")


def _with_checkpoints(model):
    """``model``'s checkpoints (``exo2d train`` writes them to ``checkpoints/steps_N``) in order of steps, then
    ``model``; the last checkpoint is left out when it is the final policy itself. A bundled policy or a folder
    without checkpoints is itself alone."""
    from pathlib import Path

    folder = Path(model)
    steps = sorted((folder / "checkpoints").glob("steps_*")) if folder.is_dir() else []
    final = (folder / "policy.zip").read_bytes() if (folder / "policy.zip").is_file() else None
    saved = [p for p in steps if (p / "policy.zip").is_file()]
    return [str(p) for p in saved if (p / "policy.zip").read_bytes() != final] + [model]


def _handed_over(controller, row, lead, har_path, hop_s, episodes, config):
    """The infos of ``episodes`` episodes of the compare's ``row`` with the label streamed from its IMU recording
    every ``hop_s``: ``lead`` acts while told walk, the controller's policy once told anything else."""
    import dataclasses

    from exo2d.compare import HAR_LABEL, row_recording
    from exo2d.env import observation_names
    from exo2d.har import HARModel
    from exo2d.run_up import adapted_lead

    if row not in HAR_LABEL:
        raise SystemExit(f"stairs.py: --handover needs a row the HAR model has a label for, not {row!r}")
    config = dataclasses.replace(config, hop_s=hop_s)
    env_config = _evaluation_config(controller.env_values, row, True, 10.0, config)
    walker, expert, har = adapted_lead(lead, env_config), controller.policy, HARModel.load(har_path)
    told_walk = observation_names(env_config).index("activity_walk")
    switch = dataclasses.replace(controller, policy=lambda obs: walker(obs) if obs[told_walk] > 0.5 else expert(obs))
    return [_run(switch, row, 10.0, config.seed + k, config, row_recording(row, k, config, har), har, "har")[0]
            for k in range(episodes)]


def _at_handover(infos, stairs_at):
    """When an episode's label first said something other than walk (s), and how far the first stair or the slope
    (at world x ``stairs_at``) then was ahead of the front ankle (m; None once it was under it). The episode's own
    end if it never did."""
    handover = next((i for i in infos if i["told_activity"] != "walk"), infos[-1])
    ahead = stairs_at - max(x for x, _ in handover["ankles"])
    return float(handover["time"]), (float(ahead) if ahead > 0 else None)


def _walk_in(controller, row, lead, seconds, config, legs=(), label_delay_s=0.0):
    """Episodes of ``row`` walked in by ``lead`` for ``seconds``, then by each of ``legs`` ((activity, policy,
    seconds)), the row told ``label_delay_s`` after the handover: a function of the seed giving an episode's infos
    from the handover on, with distance and time counted from it."""
    from exo2d.env import Exo2DEnv
    from exo2d.rollout import run_episode
    from exo2d.run_up import RunUp, load_lead, load_legs

    run_up_s = seconds + sum(leg_s for _, _, leg_s in legs)
    env_config = _evaluation_config(controller.env_values, row, controller.told, 10.0 + run_up_s, config)
    walkers = load_legs(env_config, [(name, folder, (leg_s, leg_s)) for name, folder, leg_s in legs])
    env = RunUp(Exo2DEnv(config=env_config), load_lead(env_config, lead), (seconds, seconds),
                (label_delay_s, label_delay_s), legs=walkers)

    def episode(seed):
        infos = run_episode(env, controller.policy, seed=seed).infos
        return [{**i, "distance": i["distance"] - env.run_up_m, "time": i["time"] - env.run_up_s} for i in infos]

    return episode


if __name__ == "__main__":
    main()
