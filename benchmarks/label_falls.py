"""Which falls of a compare row came after a wrong HAR label: the labels told before each fall.

Run: python benchmarks/label_falls.py STUDENT [--rows stairs_down,stairs_up] [--episodes 60] [--seed 2000] [--votes 3]

Each episode is a row of ``exo2d compare`` (its env, its IMU recording, the streamed ``svm-stream`` label). For
every episode that fell it looks at the HAR model's labels of the 2 s before the fall that were neither "walk" nor
the true activity, and counts the fall as after a standing label (an activity no policy has a mode for), after
another wrong label, or with none. With ``--each`` it prints every episode: where it ended and the wrong labels.
"""

from __future__ import annotations

import argparse
import sys

from exo2d.activity import activity_of_label
from exo2d.compare import CompareConfig, _run, policy_controller, row_recording
from exo2d.errors import Exo2DError
from exo2d.har import HARModel
from exo2d.policies import har_model_path, load_policy

BEFORE_S = 2.0
"""How long before a fall a wrong label counts as its cause."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", metavar="STUDENT", help="a policy told the activity (a folder or bundled name)")
    parser.add_argument("--rows", default="stairs_down,stairs_up", help="compare rows (default: both stairs)")
    parser.add_argument("--episodes", type=int, default=60)
    parser.add_argument("--seed", type=int, default=2000, help="first env seed (default 2000: not the compare's)")
    parser.add_argument("--votes", type=int, default=CompareConfig.votes,
                        help=f"the streamed label is the majority of the last N (default {CompareConfig.votes})")
    parser.add_argument("--each", action="store_true", help="print every episode")
    args = parser.parse_args()
    config = CompareConfig(episodes=args.episodes, seed=args.seed, votes=args.votes)
    har = HARModel.load(har_model_path("svm-stream"))
    controller = policy_controller("har-rl", load_policy(args.model))
    for activity in args.rows.split(","):
        kinds = {"after a standing label": 0, "after another wrong label": 0, "with no wrong label": 0}
        told_standing = 0
        for k in range(args.episodes):
            recording = row_recording(activity, k, config, har)
            infos, events = _run(controller, activity, config.seconds, config.seed + k, config, recording=recording,
                                 har_model=har, labels="har")
            wrong = [e for e in events if activity_of_label(e.predicted) not in ("walk", activity_of_label(e.true))]
            told_standing += any(activity_of_label(e.predicted) == "stand" for e in wrong)
            last = infos[-1]
            if last["fell"]:
                before = [e for e in wrong if last["time"] - BEFORE_S <= e.time_s <= last["time"]]
                kind = ("after a standing label" if any(activity_of_label(e.predicted) == "stand" for e in before)
                        else "after another wrong label" if before else "with no wrong label")
                kinds[kind] += 1
            if args.each:
                print(f"  seed {config.seed + k}: {'fell' if last['fell'] else 'up  '} at {last['time']:5.2f} s, "
                      f"{last['distance']:5.2f} m; wrong labels {[(round(e.time_s, 2), e.predicted) for e in wrong]}")
        falls = sum(kinds.values())
        print(f"{args.model} {activity}, seeds {config.seed}-{config.seed + args.episodes - 1}: {falls} of "
              f"{args.episodes} fell (" + ", ".join(f"{n} {kind}" for kind, n in kinds.items()) +
              f"); {told_standing} episodes had a standing label", flush=True)


if __name__ == "__main__":
    try:
        main()
    except Exo2DError as exc:
        sys.exit(f"label_falls.py: {str(exc).splitlines()[0]}")
