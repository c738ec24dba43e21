"""Recognise activities from the shipped IMU sample: SVM against random forest, random against subject-wise.

Run: python examples/03_recognise_activities.py [--out-dir DIR]

Shows: the HAR paper's pipeline (windows, 24 features, z-score, SVM / RF) and how much a random
split of overlapping windows flatters the score compared with holding out whole subjects.
Writes the subject-wise SVM's confusion matrix.
"""

import argparse
from pathlib import Path

from exo2d import har


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("exo2d-examples"))
    args = parser.parse_args()

    windows = har.segment(har.load_recordings([har.sample_data_dir()]))
    print(f"{len(windows)} windows of {windows.config.window} samples from {len(set(windows.subjects))} subjects")
    print(f"{'classifier':<11}{'split':<9}{'test accuracy':>14}{'5-fold CV':>18}")
    for classifier in ("svm", "rf"):
        for split in ("random", "subject"):
            model, result = har.evaluate(windows, classifier, split, seed=0)
            print(f"{classifier:<11}{split:<9}{result.accuracy:>14.3f}{result.cv_mean:>11.3f} +- {result.cv_std:.3f}")
            if (classifier, split) == ("svm", "subject"):
                figure = har.confusion_figure(result, args.out_dir / "confusion_svm_subject.png")
    print(f"wrote {figure}")


if __name__ == "__main__":
    main()
