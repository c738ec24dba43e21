"""HAR in the loop: an IMU recording streams beside the walker, and each recognised activity goes into its observation.

Run: python examples/05_har_in_the_loop.py [--out-dir DIR] [--seconds 20]

Shows: the bundled SVM classifying 2.56 s windows of a new subject's IMU signals the moment each
window is complete, the bundled har-walk policy told those labels, and the terrain following the
true activity (walk, then stairs up). Prints every classified window; writes a GIF.
"""

import argparse
from pathlib import Path

from exo2d.har import HARModel
from exo2d.har_loop import har_walk
from exo2d.imu import schedule_recording
from exo2d.policies import bundled_har_model, load_policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("exo2d-examples"))
    parser.add_argument("--seconds", type=float, default=20.0)
    args = parser.parse_args()

    half = args.seconds / 2
    recording = schedule_recording((("walking", half), ("stairs_up", half)), subject=9, seed=3)
    model = HARModel.load(bundled_har_model())
    policy = load_policy("har-walk")
    gif = args.out_dir / "har_in_the_loop.gif"
    result = har_walk(policy, recording, model, labels="har", gif=gif, seed=0)
    print(f"schedule: walking {half:g} s, then stairs up {half:g} s (the terrain changes at {half:g} s)")
    for event in result.events:
        mark = "" if event.predicted == event.true else "  <- wrong"
        print(f"  t = {event.time_s:5.2f} s: window {event.window_start_s:5.2f}-{event.time_s:5.2f} s "
              f"is {event.predicted}{mark}")
    print(result.summary())
    print(f"wrote {gif}")


if __name__ == "__main__":
    main()
