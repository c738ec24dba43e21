"""Streaming HAR on new people: label delay after an activity change, streaming vs offline accuracy, time per label.

Run: ``python benchmarks/har_stream.py [--windows 32,64,128] [--hop 0.1] [--votes 3]``.

A model is trained on the shipped sample (six subjects) for each window size;
three people who are not in it (synthetic subjects 7-9) each do a random
schedule of the five activities, 6-12 s each, 31 changes in all. Their
recordings stream through the model (``exo2d.har_stream``): a label every hop,
a majority vote of the last ``votes``. Printed per window size: the median
label delay over the changes (target <= 1.0 s, misses counted as infinitely
late), the streaming accuracy beside the offline subject-wise accuracy of the
same model on the same people's windows (target: within 2 points), and the
time of one streamed classification (target < 1 ms, median of single pushes).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from exo2d import har, har_stream, imu

DELAY_TARGET_S = 1.0
ACCURACY_GAP_POINTS = 2.0
LATENCY_TARGET_MS = 1.0


def new_people(segments: int = 11, people=(7, 8, 9), seed: int = 3):
    """Schedules of random activities for people not in the sample, (segments - 1) changes each."""
    rng = np.random.default_rng(seed)
    recordings = []
    for person in people:
        schedule, last = [], None
        for _ in range(segments):
            activity = str(rng.choice([a for a in har.ACTIVITIES if a != last]))
            schedule.append((activity, float(rng.uniform(6.0, 12.0))))
            last = activity
        recordings.append(imu.schedule_recording(schedule, subject=person, seed=int(rng.integers(2**31))))
    return recordings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", default="32,64,128", help="window sizes (samples at 50 Hz)")
    parser.add_argument("--hop", type=float, default=har_stream.StreamConfig.hop_s, help="seconds between labels")
    parser.add_argument("--votes", type=int, default=har_stream.StreamConfig.votes, help="majority "
                                                                                         "of the last N labels")
    parser.add_argument("--classifier", default="svm", choices=har.CLASSIFIERS)
    args = parser.parse_args()

    sample = har.load_recordings([har.sample_data_dir()])
    people = new_people()
    config = har_stream.StreamConfig(hop_s=args.hop, votes=args.votes)
    print(f"trained on the sample (6 subjects); streamed: 3 new people, {sum(len(r) for r in people) / 50:.0f} s; "
          f"hop {config.hop_s:g} s, vote of {config.votes}, hold {config.hold_s:g} s")
    print("| window | s | offline acc | streaming acc | gap (points) | changes | missed | median delay (s) | "
          "one label (ms) | verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for size in [int(w) for w in args.windows.split(",")]:
        r = har_stream.evaluate_streaming(sample, window=size, classifier=args.classifier, config=config, test=people)
        model = har.train_model(har.segment(sample, har.WindowConfig(window=size)), args.classifier, split="subject")
        streamer = har_stream.StreamingClassifier(model, har_stream.StreamConfig(hop_s=1 / 50, votes=config.votes))
        latencies = []
        for sample_row in people[0].signals[:size + 300]:
            start = time.perf_counter()
            label = streamer.push(sample_row)
            if label is not None:
                latencies.append(time.perf_counter() - start)
        latency_ms = float(np.median(latencies) * 1e3)
        gap = 100 * (r["offline_accuracy"] - r["streaming_accuracy"])
        ok = (r["median_delay_s"] is not None and r["median_delay_s"] <= DELAY_TARGET_S and gap <= ACCURACY_GAP_POINTS
              and latency_ms < LATENCY_TARGET_MS)
        print(f"| {size} | {r['window_s']:.2f} | {r['offline_accuracy']:.3f} | {r['streaming_accuracy']:.3f} | "
              f"{gap:+.1f} | {r['transitions']} | {r['missed']} | {r['median_delay_s']:.2f} | {latency_ms:.3f} | "
              f"{'meets' if ok else 'misses'} the targets |")
    print(f"targets: median delay <= {DELAY_TARGET_S} s, streaming accuracy within {ACCURACY_GAP_POINTS:g} points "
          f"of offline, one label < {LATENCY_TARGET_MS} ms")


if __name__ == "__main__":
    main()
