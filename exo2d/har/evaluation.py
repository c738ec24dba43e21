"""Scoring a classifier: held-out windows, k-fold cross-validation and the window-size sweep (Table 2)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..errors import Exo2DError
from .classifiers import SPLITS, ClassifierConfig, _cv, _nested
from .model import HARModel, train_model
from .recordings import Recording
from .windows import WindowConfig, Windows, segment


@dataclass
class Evaluation:
    """Scores of a classifier on held-out windows."""

    accuracy: float
    """Fraction of windows classified correctly (eq. 6)."""
    per_class: Dict[str, Dict[str, float]]
    """Per activity: precision, recall, f1 (eqs. 7-9) and support."""
    labels: List[str]
    """Row and column order of ``confusion``."""
    confusion: List[List[int]]
    """Confusion matrix: rows true activity, columns predicted."""
    split: str = ""
    """How the test windows were chosen."""
    n_train: int = 0
    """Training windows."""
    n_test: int = 0
    """Test windows."""
    cv_mean: Optional[float] = None
    """Mean accuracy of the k-fold cross-validation."""
    cv_std: Optional[float] = None
    """Standard deviation of the k-fold accuracies."""
    cv_folds: int = 0
    """Folds of that cross-validation."""
    details: Dict[str, Any] = field(default_factory=dict)
    """Anything else worth reporting (chosen hyperparameters, ...)."""

    def to_dict(self) -> Dict[str, Any]:
        return asdict(self)

    def summary(self) -> str:
        """A few lines for the terminal."""
        lines = [f"split: {self.split}   train windows: {self.n_train}   test windows: {self.n_test}",
                 f"accuracy: {self.accuracy:.3f}"]
        if self.cv_mean is not None:
            lines.append(f"{self.cv_folds}-fold CV accuracy: {self.cv_mean:.3f} +- {self.cv_std:.3f}")
        lines.append(f"{'activity':<14}{'precision':>10}{'recall':>8}{'f1':>8}{'windows':>9}")
        for label in self.labels:
            s = self.per_class[label]
            lines.append(f"{label:<14}{s['precision']:>10.3f}{s['recall']:>8.3f}{s['f1']:>8.3f}{int(s['support']):>9d}")
        for key, value in self.details.items():
            lines.append(f"{key}: {value}")
        return "\n".join(lines)


def score(y_true: np.ndarray, y_pred: np.ndarray, labels: Sequence[str]) -> Evaluation:
    """Accuracy, per-class precision/recall/F1 and the confusion matrix (sklearn's metrics)."""
    from sklearn.metrics import (
        accuracy_score,
        confusion_matrix,
        precision_recall_fscore_support,
    )

    labels = list(labels)
    precision, recall, f1, support = precision_recall_fscore_support(y_true, y_pred, labels=labels, zero_division=0)
    per_class = {
        label: {"precision": float(p), "recall": float(r), "f1": float(f), "support": int(s)}
        for label, p, r, f, s in zip(labels, precision, recall, f1, support)
    }
    matrix = confusion_matrix(y_true, y_pred, labels=labels)
    return Evaluation(float(accuracy_score(y_true, y_pred)), per_class, labels, matrix.tolist(), n_test=len(y_true))


def split_indices(windows: Windows, split: str, seed: int = 0, test_size: float = 0.3) -> Tuple[np.ndarray, np.ndarray]:
    """Train and test window indices: stratified random (the paper's 70/30) or by whole subjects."""
    from sklearn.model_selection import GroupShuffleSplit, train_test_split

    index = np.arange(len(windows))
    if split == "random":
        try:
            return tuple(train_test_split(index, test_size=test_size, stratify=windows.labels, random_state=seed))
        except ValueError as exc:
            raise Exo2DError(f"cannot make a stratified {1 - test_size:.0%}/{test_size:.0%} split: {exc}") from None
    if split == "subject":
        n_subjects = len(set(windows.subjects.tolist()))
        if n_subjects < 2:
            raise Exo2DError(f"a subject-wise split needs at least 2 subjects, the data has {n_subjects}")
        splitter = GroupShuffleSplit(n_splits=1, test_size=test_size, random_state=seed)
        train, test = next(splitter.split(index, groups=windows.subjects))
        return train, test
    raise Exo2DError(f"unknown split {split!r}: expected one of {', '.join(SPLITS)}")


def evaluate(windows: Windows, classifier: str = "svm", split: str = "random", seed: int = 0,
             config: ClassifierConfig = ClassifierConfig(), test_size: float = 0.3) -> Tuple[HARModel, Evaluation]:
    """Hold out ``test_size`` of the windows (by ``split``), fit on the rest, score, and cross-validate.

    Returns the model fitted on the training part and its ``Evaluation``, which
    also carries the k-fold CV accuracy over all windows (stratified folds for
    ``"random"``, subject folds for ``"subject"``).
    """
    from sklearn.model_selection import cross_val_score

    if windows.labels is None:
        raise Exo2DError("evaluation needs an activity column in every file")
    train, test = split_indices(windows, split, seed, test_size)
    model = train_model(windows, classifier, split, seed, config, index=train)
    result = score(windows.labels[test], model.predict_windows(windows.data[test]),
                   sorted(set(windows.labels.tolist())))
    result.split, result.n_train = split, len(train)
    cv = _cv(split, windows.labels, windows.subjects, config.cv_folds, seed)
    estimator = _nested(classifier, seed, config, split, windows, cv)
    grouped_search = split == "subject" and classifier == "svm"
    scores = cross_val_score(estimator, windows.data, windows.labels, cv=cv, n_jobs=1,
                             params={"groups": windows.subjects} if grouped_search else None,
                             groups=windows.subjects if split == "subject" else None)
    result.cv_mean, result.cv_std, result.cv_folds = float(scores.mean()), float(scores.std()), len(scores)
    for name, value in model.hyperparameters.items():
        result.details[f"svm_{name}"] = value
    result.details["test_subjects"] = sorted(set(windows.subjects[test].tolist()))
    return model, result


def evaluate_model(model: HARModel, recordings: Sequence[Recording]) -> Evaluation:
    """Score a saved model on labelled recordings (windows cut with the model's settings)."""
    model.check_labels(recordings)
    windows = segment(recordings, model.windows)
    if windows.labels is None:
        raise Exo2DError("evaluation needs an activity column in every file")
    result = score(windows.labels, model.predict_windows(windows.data), list(model.labels))
    result.split = "given data"
    return result


def window_sweep(recordings: Sequence[Recording], sizes: Sequence[int] = (64, 128, 256), classifier: str = "svm",
                 split: str = "random", seed: int = 0, rate_hz: float = 50.0, overlap: float = 0.5,
                 repeats: int = 5, config: ClassifierConfig = ClassifierConfig(),
                 stream: Any = None) -> List[Dict[str, float]]:
    """The HAR paper's Table 2: test accuracy and processing time for each window size.

    Processing time is the wall time to featurise and classify all test windows
    (mean and standard deviation over ``repeats`` runs), also given per window.
    With ``stream`` (an ``exo2d.har_stream.StreamConfig``) each row also has the
    streaming measures of that window size, subject-wise
    (``exo2d.har_stream.evaluate_streaming``): ``median_delay_s`` after an
    activity change, ``missed`` changes, ``streaming_accuracy``.
    """
    rows = []
    for size in sizes:
        cfg = WindowConfig(rate_hz, int(size), overlap)
        windows = segment(recordings, cfg)
        model, result = evaluate(windows, classifier, split, seed, config)
        _, test = split_indices(windows, split, seed)
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            model.predict_windows(windows.data[test])
            times.append(time.perf_counter() - start)
        rows.append({
            "window": int(size),
            "seconds": cfg.seconds,
            "accuracy": result.accuracy,
            "cv_mean": result.cv_mean,
            "cv_std": result.cv_std,
            "test_windows": len(test),
            "processing_s": float(np.mean(times)),
            "processing_std_s": float(np.std(times)),
            "ms_per_window": float(np.mean(times)) / max(1, len(test)) * 1e3,
        })
        if stream is not None:
            from ..har_stream import evaluate_streaming

            streamed = evaluate_streaming(recordings, int(size), classifier, stream, rate_hz, overlap,
                                          folds=config.cv_folds, classifier_config=config)
            rows[-1].update({key: streamed[key] for key in ("median_delay_s", "missed", "transitions",
                                                            "streaming_accuracy", "hop_s")})
    return rows
