"""How far trained policies get on stairs and slopes, told the true activity from the start.

    python benchmarks/stairs.py MODEL [MODEL ...] [--rise 0.15] [--run 0.30] [--episodes 5]
                                [--rows stairs_up,stairs_down]
                                [--run-up LEAD [--run-up-s 3|LOW:HIGH] [--terrain-lead 0.3]
                                [--leg ACTIVITY POLICY SECONDS ...] [--label-delay S]]
                                [--handover LEAD --har HAR_MODEL [--hop 0.2]] [--seed 1000]
                                [--checkpoints] [--landings]

Each MODEL (a training folder or a bundled policy) walks ``--episodes`` episodes of 10 s (env
seeds ``--seed`` on, by default the compare's 1000) of each row in the env ``exo2d compare`` uses
for it, its gait modes included, but told the true activity from the first step (``exo2d compare``
tells it what the HAR model recognises, "walk" until the first window is complete). The stairs attempts in
docs/reference/training.md were measured with it. Prints falls, speed, distance and time per row,
and the steps: their mean length (front ankle ahead of the back one at each landing, in m and in
treads) and how many a second.

With ``--run-up LEAD`` each episode starts at walking speed instead: the policy LEAD walks it in on flat
ground for ``--run-up-s`` seconds (``LOW:HIGH``: drawn each episode, so that the handover comes at every
moment of the step), told "walk"; then the row's ground begins ``--terrain-lead`` m ahead (default 0.3,
``ActivityConfig.terrain_lead_m``) and MODEL, told the row's activity, takes over for the 10 s
(``exo2d.run_up.RunUp``: as a transition of the course meets it, the label on time). Speed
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

``--landings`` adds, on the stairs rows, where each foot lands on its tread (the ankle in the tread's back, middle
or front third, once both feet are on the flight) and, going down, how often the toe juts out past the tread's
edge, and how often, with a foot down, the support base reaches past that edge and the ZMP lies past it while
the stability margin counts it as stable (a ZMP over thin air: ``HARRewardConfig.ground_support`` measures the
base only where there is ground).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from exo2d.compare import (COMPARE_ACTIVITIES, CompareConfig, _episode_metrics, _evaluation_config, _run,
                           policy_controller)
from exo2d.errors import Exo2DError
from exo2d.gait import gait_stats
from exo2d.policies import har_model_path, load_policy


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
    parser.add_argument("--run-up-s", type=_seconds_range, default=(3.0, 3.0), metavar="S[:S2]",
                        help="seconds of the run-up, or LOW:HIGH to draw each episode's (default 3)")
    parser.add_argument("--terrain-lead", type=float, default=CompareConfig.terrain_lead_m, metavar="M",
                        help=f"with --run-up: how far ahead of the front foot the row's ground begins at the handover "
                             f"(default {CompareConfig.terrain_lead_m:g}; the NEAR_START experts trained with 0.4)")
    parser.add_argument("--leg", nargs=3, action="append", default=[], metavar=("ACTIVITY", "POLICY", "SECONDS"),
                        help="a leg of the run-up after the walk (repeatable; see above)")
    parser.add_argument("--label-delay", type=float, default=0.0, metavar="S",
                        help="with --run-up: seconds after the handover before MODEL is told the row (default 0)")
    parser.add_argument("--handover", metavar="LEAD", help="the compare's start: LEAD acts while the streamed "
                                                             "label says walk, MODEL after (see above)")
    parser.add_argument("--har", metavar="HAR_MODEL", help="with --handover: the HAR model that streams the label (a file, or svm-stream)")
    parser.add_argument("--hop", type=float, default=0.2, help="with --handover: seconds between labels")
    parser.add_argument("--landings", action="store_true",
                        help="on stairs rows also print where on its tread each foot lands; going down, how often "
                             "the toe, the support base and the ZMP lie past a tread's edge")
    parser.add_argument("--checkpoints", action="store_true",
                        help="measure each MODEL's checkpoints too (MODEL/checkpoints/steps_*), and name the one "
                             "with the fewest falls")
    args = parser.parse_args()
    if (args.leg or args.label_delay) and not args.run_up:
        parser.error("--leg and --label-delay go with --run-up")
    if args.handover and (args.run_up or not args.har):
        parser.error("--handover needs --har and goes without --run-up")
    config = CompareConfig(stair_rise_m=args.rise, stair_run_m=args.run, seed=args.seed,
                           terrain_lead_m=args.terrain_lead)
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
            env_config = _evaluation_config(controller.env_values, row, True, 10.0, config)
            stairs_at = env_config.terrain.feature_start_m
            if args.landings and row.startswith("stairs"):
                found = _landings(episodes, stairs_at, args.run, env_config.body.toe_length)
                print("  " + _describe_landings(found, args.run, edges=row == "stairs_down"), flush=True)
            if args.handover:
                at = [_at_handover(infos, stairs_at) for infos in episodes]
                ahead = [a for _, a in at if a is not None]
                print(f"  handed over at {min(t for t, _ in at):.2f}-{max(t for t, _ in at):.2f} s"
                      + (f", the first stair {min(ahead):.2f}-{max(ahead):.2f} m ahead of the front ankle" if ahead
                         else ""), flush=True)
    if len(models) > 1:
        fewest = min(falls.values())
        print(f"fewest falls ({fewest} in {args.episodes * len(args.rows.split(','))} episodes, seeds "
              f"{args.seed} on): {', '.join(m for m in models if falls[m] == fewest)}")


ON_THE_FLIGHT_M = 0.2
"""``_landings`` counts a step on the flight once both ankles are this far past the first stair's edge (m)."""


def _landings(episodes, stairs_at, run, toe_length):
    """Where the feet land on the stairs that begin at world x ``stairs_at`` with treads ``run`` long: the ankle's
    distance into its tread at each touchdown on the flight (m, 0 at the tread's back edge), how many of them put
    the toe (``toe_length`` ahead of the ankle) past the tread's front edge; and over the steps on the flight with a
    foot down, how many had the support base reaching past the front edge of the foremost foot's tread, and how
    many the ZMP past that edge while ``stability_cm`` counted it stable."""
    into, steps, base_past, zmp_past = [], 0, 0, 0
    for infos in episodes:
        was_down = np.zeros(2, dtype=bool)
        for info in infos:
            down, ankles = np.asarray(info["foot_contacts"]) > 0, np.asarray(info["ankles"])
            into += [float((ankles[leg, 0] - stairs_at) % run) for leg in range(2)
                     if down[leg] and not was_down[leg] and ankles[leg, 0] - stairs_at > ON_THE_FLIGHT_M / 2]
            was_down = down
            if down.any() and ankles[:, 0].min() - stairs_at > ON_THE_FLIGHT_M:
                steps += 1
                edge = max(stairs_at + np.ceil((ankles[leg, 0] - stairs_at) / run) * run for leg in range(2)
                           if down[leg])
                base_past += int(info["support_base"][1] > edge + 0.01)
                zmp_past += int(info["zmp_x"] > edge and info["stability_cm"] > 0)
    into = np.asarray(into)
    return {"into_m": into, "toe_past": int(np.sum(into + toe_length > run)), "steps": steps,
            "base_past": base_past, "zmp_past": zmp_past}


def _describe_landings(found, run, edges=True):
    """One line of ``_landings``'s findings; ``edges``: with the toe, the base and the ZMP past a tread's edge (going
    down; going up the front edge is the next riser)."""
    into = found["into_m"]
    if into.size == 0:
        return "landings: none on the flight"
    thirds = np.histogram(into, bins=3, range=(0.0, run))[0] / into.size
    line = (f"landings ({into.size}): the ankle in the tread's back, middle and front third {thirds[0]:.0%}, "
            f"{thirds[1]:.0%}, {thirds[2]:.0%}")
    if edges:
        line += f"; the toe past the edge {found['toe_past'] / into.size:.0%}"
    if edges and found["steps"]:
        line += (f"; of {found['steps']} steps with a foot down, the support base past the edge in "
                 f"{found['base_past'] / found['steps']:.0%}, the ZMP past it and counted stable in "
                 f"{found['zmp_past'] / found['steps']:.0%}")
    return line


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
    walker, expert, har = adapted_lead(lead, env_config), controller.policy, HARModel.load(har_model_path(har_path))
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


def _seconds_range(text: str):
    """``S`` or ``LOW:HIGH`` (s) as (low, high)."""
    try:
        low, high = (float(part) for part in (text.split(":") if ":" in text else (text, text)))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds S or LOW:HIGH, got {text!r}") from None
    if not 0 < low <= high:
        raise argparse.ArgumentTypeError(f"expected 0 < LOW <= HIGH, got {text!r}")
    return low, high


def _walk_in(controller, row, lead, seconds, config, legs=(), label_delay_s=0.0):
    """Episodes of ``row`` walked in by ``lead`` for ``seconds`` ((low, high), drawn with the episode's seed), then by
    each of ``legs`` ((activity, policy, seconds)), the row told ``label_delay_s`` after the handover: a function of
    the seed giving an episode's infos from the handover on, with distance and time counted from it."""
    from exo2d.env import Exo2DEnv
    from exo2d.rollout import run_episode
    from exo2d.run_up import RunUp, load_lead, load_legs

    run_up_s = seconds[1] + sum(leg_s for _, _, leg_s in legs)
    env_config = _evaluation_config(controller.env_values, row, controller.told, 10.0 + run_up_s, config)
    walkers = load_legs(env_config, [(name, folder, (leg_s, leg_s)) for name, folder, leg_s in legs])
    env = RunUp(Exo2DEnv(config=env_config), load_lead(env_config, lead), seconds,
                (label_delay_s, label_delay_s), legs=walkers)

    def episode(seed):
        infos = run_episode(env, controller.policy, seed=seed).infos
        return [{**i, "distance": i["distance"] - env.run_up_m, "time": i["time"] - env.run_up_s} for i in infos]

    return episode


if __name__ == "__main__":
    try:
        main()
    except Exo2DError as exc:  # our own error in one line (e.g. a lead of another body); a bug keeps its traceback
        sys.exit(f"stairs.py: {str(exc).splitlines()[0]}")
