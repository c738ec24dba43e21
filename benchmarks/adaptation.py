"""Why a policy falls in ``exo2d compare``'s adaptation test: told the truth or the HAR label, the stairs near or far.

    python benchmarks/adaptation.py MODEL [--labels truth,har] [--leads 0.3,1.5] [--episodes 10]
        [--har HAR_MODEL] [--hop 0.2] [--walk-s 8] [--after-s 12] [--seed 1000] [--walk WALK]

MODEL walks the compare's adaptation test (``--walk-s`` of walking, then stairs up for ``--after-s``; the IMU
schedule of episode k by subject 7 + k, env seed ``--seed`` + k, as ``exo2d compare`` runs it) once for each
of ``--leads`` (where the change lays the stairs ahead of the front foot, ``CompareConfig.terrain_lead_m``)
and each of ``--labels``: ``har`` tells it what the HAR model recognises, streamed every ``--hop`` s as
``compare --hop`` does; ``truth`` tells it the true activity from the change on, as a perfect recogniser would.
Per cell it prints the falls, the walker's speed over the second before the change, when the label said
stairs up (median after the change), when the falls came (after the change), and whether the label changed
again after it first said stairs up (a flickering label switches the mode back and forth).

With ``--walk WALK``, MODEL is a stairs-up expert and the controller is two experts switched by the label: WALK
acts while the label says anything but stairs up, MODEL while it says stairs up (in MODEL's env, its modes). It is
what a student distilled from the two would do at best, measured before spending a distillation on them.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from exo2d.compare import CompareConfig, _run, default_har_model, policy_controller
from exo2d.errors import Exo2DError
from exo2d.har import HARModel
from exo2d.imu import schedule_recording
from exo2d.policies import har_model_path, load_policy


class LabelSwitch:
    """Two experts as one controller: ``climber`` while the observation's label is stairs up, the model ``walk``
    (a folder or bundled name) otherwise."""

    def __init__(self, walk, climber) -> None:
        from exo2d.env import observation_names

        self.env_config = climber.env_config
        self.walk = load_policy(walk, env_config=climber.env_config)  # checks the two layouts agree
        self.climber = climber
        self.stairs_up = observation_names(climber.env_config).index("activity_stairs_up")

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        return self.climber(obs) if obs[self.stairs_up] > 0.5 else self.walk(obs)


def cell(controller, config: CompareConfig, har, labels: str) -> dict:
    """The adaptation test's episodes for one lead and one label source."""
    change = config.adaptation_schedule[0][1]
    total = sum(seconds for _, seconds in config.adaptation_schedule)
    new = config.adaptation_schedule[1][0]
    falls, speeds, told, fell_at, flickers = 0, [], [], [], 0
    for k in range(config.episodes):
        recording = schedule_recording(config.adaptation_schedule, subject=7 + k, seed=config.seed + k)
        infos, events = _run(controller, "walk", total, config.seed + k, config, recording, har, labels=labels)
        speeds.append(float(np.mean([i["v_forward_mps"] for i in infos if change - 1.0 <= i["time"] < change])))
        said = [e for e in events if e.time_s >= change]
        first = next((e for e in said if e.predicted == new), None)
        if labels == "truth":  # told at the change, and never otherwise
            told.append(0.0)
        elif first is not None:
            told.append(first.time_s - change)
            flickers += any(e.predicted != new for e in said if e.time_s > first.time_s)
        if infos[-1]["fell"] or infos[-1]["physics_blowup"]:
            falls += 1
            fell_at.append(infos[-1]["time"] - change)
    return {"falls": falls, "speed": float(np.mean(speeds)), "told": told, "fell_at": fell_at,
            "flickers": flickers}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", metavar="MODEL")
    parser.add_argument("--labels", default="truth,har", help="comma-separated, of truth, har (default: both)")
    parser.add_argument("--leads", default="0.3,1.5", help="comma-separated terrain leads (m; default 0.3,1.5)")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--har", metavar="HAR_MODEL", help="HAR model file or shipped name (default: svm-stream, the 0.64 s SVM)")
    parser.add_argument("--hop", type=float, default=0.2, help="seconds between streamed labels (default 0.2)")
    parser.add_argument("--walk-s", type=float, default=8.0, help="seconds of walking before the change")
    parser.add_argument("--after-s", type=float, default=12.0, help="seconds of stairs up after it")
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--walk", metavar="WALK", help="MODEL is a stairs-up expert, WALK the walk expert: the "
                        "controller switches between them by the label")
    args = parser.parse_args(argv)
    labels = [name.strip() for name in args.labels.split(",") if name.strip()]
    if not labels or any(name not in ("truth", "har") for name in labels):
        parser.error(f"--labels: expected some of truth, har, got {args.labels!r}")
    try:
        leads = [float(lead) for lead in args.leads.split(",")]
    except ValueError as exc:
        parser.error(f"--leads: expected numbers, got {args.leads!r} ({exc})")
    try:
        configs = [CompareConfig(episodes=args.episodes, seed=args.seed, hop_s=args.hop, terrain_lead_m=lead,
                                 adaptation_schedule=(("walking", args.walk_s), ("stairs_up", args.after_s)))
                   for lead in leads]
        policy = load_policy(args.model)
        if args.walk:
            policy = LabelSwitch(args.walk, policy)
        controller = policy_controller("har-rl", policy)
        har = HARModel.load(har_model_path(args.har or default_har_model(configs[0])))
    except Exo2DError as exc:
        print(f"adaptation.py: {exc}", file=sys.stderr)
        return 2

    def spread(values) -> str:
        return (f"{np.median(values):.2f} s ({min(values):.2f}-{max(values):.2f})" if values else "-")

    who = f"{args.walk} switched to {args.model} by the label" if args.walk else args.model
    print(f"{who}: walking {args.walk_s:g} s, then stairs up {args.after_s:g} s; {args.episodes} episodes "
          f"from seed {args.seed}")
    for config in configs:
        for source in labels:
            try:
                result = cell(controller, config, har, source)
            except Exo2DError as exc:  # e.g. a schedule shorter than the HAR model's window
                print(f"adaptation.py: {exc}", file=sys.stderr)
                return 2
            told = "true activity" if source == "truth" else "HAR label"
            print(f"stairs {config.terrain_lead_m:g} m ahead, told the {told}: "
                  f"falls {result['falls']}/{config.episodes}; {result['speed']:.2f} m/s before the change; "
                  f"told stairs up {spread(result['told'])} after it; falls {spread(result['fell_at'])} after it; "
                  f"the label changed again in {result['flickers']}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
