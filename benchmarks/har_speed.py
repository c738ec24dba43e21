"""HAR speed: featurise + predict windows per second in batch, and the latency of one window.

Run: ``python benchmarks/har_speed.py [--windows N]``. Both classifiers are trained
on the shipped sample data (128-sample windows); the batch is made of those
windows repeated to ``--windows``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from exo2d import har


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--windows", type=int, default=20_000, help="windows in the batch")
    parser.add_argument("--single", type=int, default=300, help="single-window calls to time")
    args = parser.parse_args()

    windows = har.segment(har.load_recordings([har.sample_data_dir()]))
    batch = np.concatenate([windows.data] * int(np.ceil(args.windows / len(windows))))[: args.windows]
    print(f"{len(windows)} training windows of {windows.config.window} samples; batch of {len(batch)} windows")
    for classifier in har.CLASSIFIERS:
        model = har.train_model(windows, classifier)
        model.predict_windows(batch[:10])  # warm up
        start = time.perf_counter()
        har.window_features(batch)
        featurised = time.perf_counter() - start
        start = time.perf_counter()
        model.predict_windows(batch)  # the whole Pipeline: features, z-score, classifier
        total = time.perf_counter() - start
        latencies = []
        for window in windows.data[: args.single]:
            start = time.perf_counter()
            model.predict_windows(window)
            latencies.append(time.perf_counter() - start)
        lat = np.array(latencies) * 1e3
        print(f"{classifier}: batch featurise + predict {len(batch) / total:,.0f} windows/s "
              f"(featurise alone {len(batch) / featurised:,.0f}/s; target >= 20,000/s); "
              f"one window: median {np.median(lat):.3f} ms, 95th percentile {np.percentile(lat, 95):.3f} ms"
              + (" (target < 1 ms)" if classifier == "svm" else ""))


if __name__ == "__main__":
    main()
