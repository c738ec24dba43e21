"""Streaming HAR: a new activity label every hop, from the latest window, smoothed, and how late it comes.

Offline (``exo2d.har``) a recording is cut into windows that never cross a
change of activity. An exoskeleton cannot wait for a recording to end: as the
samples arrive, it classifies the window of the last ``N`` samples every
``hop_s`` seconds, and smooths the raw labels by a majority vote of the last
``votes`` of them (ties go to the most recent). A label is issued the moment
its window's last sample has arrived, never earlier.

Two measures, both defined here and quoted by ``exo2d har sweep``:

* **label delay** of an activity change at time ``t_c`` to activity ``a``: the
  time from ``t_c`` to the first issued label that says ``a`` and keeps saying
  it for ``hold_s`` seconds (or until the next change). A change whose new
  activity is never held so is *missed*; the median counts it as infinitely late.
* **streaming accuracy**: the fraction of issued labels that are right, over the
  labels whose window lies within one activity (the windows the offline,
  subject-wise accuracy is scored on, so the two are comparable). Labels of
  windows that straddle a change are what the delay measures; their accuracy
  is reported beside it (``accuracy_all``).
"""

from __future__ import annotations

import math
import time
from collections import Counter, deque
from dataclasses import dataclass
from typing import Annotated, Any, Deque, Dict, List, Optional, Sequence

import numpy as np

from .checks import Number, validate
from .errors import Exo2DError


@dataclass(frozen=True)
class StreamConfig:
    """How often a streaming classifier labels, and how it smooths."""

    hop_s: Annotated[float, Number(gt=0, le=10, unit="s")] = 0.2
    """Time between labels (s); rounded to whole samples."""
    votes: Annotated[int, Number(whole=True, ge=1, le=100)] = 3
    """Majority vote over the last this many raw labels (1 = no smoothing)."""
    hold_s: Annotated[float, Number(ge=0, unit="s")] = 1.0
    """For the delay: how long the new label must hold to count as recognised (s)."""

    def __post_init__(self) -> None:
        validate(self)

    def hop_samples(self, rate_hz: float) -> int:
        """Samples between labels at ``rate_hz``."""
        return max(1, int(round(self.hop_s * rate_hz)))


def majority(labels: Sequence[str]) -> str:
    """The most common of ``labels``; a tie goes to the one seen most recently."""
    counts = Counter(labels)
    best = max(counts.values())
    return next(label for label in reversed(labels) if counts[label] == best)


class StreamingClassifier:
    """Feed IMU samples as they arrive; every hop it classifies the latest window and smooths the labels.

    Args:
        model: an ``exo2d.har.HARModel`` (its window size and sampling rate are used).
        config: hop, votes.

    ``push(sample)`` takes one (6,) sample and returns the new smoothed label
    when one is issued at that sample, else None.
    """

    def __init__(self, model: Any, config: StreamConfig = StreamConfig()) -> None:
        self.model = model
        self.config = config
        self.window = model.windows.window
        self.hop = config.hop_samples(model.windows.rate_hz)
        self.reset()

    def reset(self) -> None:
        """Forget every sample and label (a new recording starts)."""
        self._samples: Deque[np.ndarray] = deque(maxlen=self.window)
        self._raw: Deque[str] = deque(maxlen=self.config.votes)
        self._since = 0  # samples since the last label
        self.label: Optional[str] = None
        """The latest smoothed label (None before the first window is full)."""

    def push(self, sample: Any) -> Optional[str]:
        self._samples.append(np.asarray(sample, dtype=np.float64))
        self._since += 1
        if len(self._samples) < self.window or (self.label is not None and self._since < self.hop):
            return None
        self._since = 0
        self._raw.append(str(self.model.predict_windows(np.stack(self._samples))[0]))
        self.label = majority(list(self._raw))
        return self.label


@dataclass
class StreamedLabel:
    """One label issued while a recording streamed."""

    time_s: float
    """When it was issued: the time of its window's last sample (s)."""
    raw: str
    """The classifier's label of that window."""
    label: str
    """The smoothed label (what the controller is told)."""
    true: str
    """The recording's activity at the window's last sample."""
    pure: bool
    """Whether the whole window lies within one activity."""


def stream(model: Any, recording: Any, config: StreamConfig = StreamConfig()) -> List[StreamedLabel]:
    """Stream ``recording`` through ``model``: the labels a ``StreamingClassifier`` issues, in order.

    Computed in one batch (every hop's window at once), with the same result as
    pushing the samples one by one. A change of subject restarts the stream.
    """
    from numpy.lib.stride_tricks import sliding_window_view

    if recording.activities is None:
        raise Exo2DError(f"{recording.source}: streaming evaluation needs an activity column (the true activity)")
    model.check_labels([recording])
    n, hop = model.windows.window, config.hop_samples(model.windows.rate_hz)
    subjects = recording.subjects
    bounds = np.concatenate([[0], np.flatnonzero(subjects[1:] != subjects[:-1]) + 1, [len(subjects)]])
    activities = np.asarray(recording.activities, dtype=object)
    change = np.concatenate([[0], np.cumsum(activities[1:] != activities[:-1])])  # activity run of each sample
    out: List[StreamedLabel] = []
    for start, stop in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
        if stop - start < n:
            continue
        ends = np.arange(start + n - 1, stop, hop)  # the last sample of each window
        view = sliding_window_view(recording.signals[start:stop], n, axis=0)[ends - start - n + 1]
        raw = [str(label) for label in model.predict_windows(np.ascontiguousarray(view.transpose(0, 2, 1)))]
        recent: Deque[str] = deque(maxlen=config.votes)
        for end, label in zip(ends.tolist(), raw):
            recent.append(label)
            out.append(StreamedLabel(float(recording.times[end]), label, majority(list(recent)), str(activities[end]),
                                     bool(change[end] == change[end - n + 1])))
    if not out:
        raise Exo2DError(f"{recording.source}: too few samples of one subject for one window of {n}")
    return out


def changes(recording: Any) -> List[Dict[str, Any]]:
    """Every change of activity in ``recording`` (within one subject): its time, subject, from and to."""
    activities = np.asarray(recording.activities, dtype=object)
    same_subject = recording.subjects[1:] == recording.subjects[:-1]
    return [{"time_s": float(recording.times[i]), "subject": str(recording.subjects[i]),
             "from": str(activities[i - 1]), "to": str(activities[i])}
            for i in (np.flatnonzero((activities[1:] != activities[:-1]) & same_subject) + 1).tolist()]


def delays(labels: Sequence[StreamedLabel], recording: Any, hold_s: float = 1.0) -> List[Optional[float]]:
    """The label delay (s) of every activity change in ``recording`` (None: missed), as defined above."""
    found_changes = changes(recording)
    label_times = np.array([label.time_s for label in labels])
    said = [label.label for label in labels]
    result: List[Optional[float]] = []
    for k, change in enumerate(found_changes):
        t_change, new = change["time_s"], change["to"]
        t_next = found_changes[k + 1]["time_s"] if k + 1 < len(found_changes) else float(recording.times[-1])
        found = None
        for i in np.flatnonzero((label_times >= t_change) & (label_times < t_next)).tolist():
            if said[i] != new:
                continue
            until = min(label_times[i] + hold_s, t_next)
            last = int(np.searchsorted(label_times, until, side="right"))
            if all(s == new for s in said[i:last]):
                found = float(label_times[i] - t_change)
                break
        result.append(found)
    return result


def _accuracy(labels: Sequence[StreamedLabel]) -> float:
    """Fraction of ``labels`` that tell the true activity (nan for none)."""
    return float(np.mean([label.label == label.true for label in labels])) if labels else float("nan")


def measures(labels: Sequence[StreamedLabel], recording: Any, config: StreamConfig = StreamConfig()) -> Dict[str, Any]:
    """Delays and accuracies of one streamed recording (see the module docstring)."""
    found = delays(labels, recording, config.hold_s)
    pure = [label for label in labels if label.pure]
    return {
        "transitions": len(found),
        "delays_s": found,
        "missed": sum(d is None for d in found),
        "median_delay_s": _median_delay(found),
        "accuracy": _accuracy(pure),
        "accuracy_all": _accuracy(labels),
        "labels": len(labels),
    }


def _median_delay(found: Sequence[Optional[float]]) -> Optional[float]:
    """Median with misses as infinitely late; None when there is nothing to take it of, inf when most are missed."""
    if not found:
        return None
    return float(np.median([math.inf if d is None else d for d in found]))


def evaluate_streaming(recordings: Sequence[Any], window: int = 64, classifier: str = "svm",
                       config: StreamConfig = StreamConfig(), rate_hz: float = 50.0, overlap: float = 0.5,
                       folds: int = 5, test: Optional[Sequence[Any]] = None,
                       classifier_config: Any = None) -> Dict[str, Any]:
    """Subject-wise streaming evaluation: offline and streaming accuracy, label delays, time per label.

    Without ``test``: subjects are held out in ``folds`` groups (at most one per
    subject); each group's recordings are streamed through a model trained on
    the others. With ``test``: one model on all of ``recordings``, streamed over
    ``test`` (e.g. new people doing a schedule of activities). The offline
    accuracy is the same models on the held-out windows cut by activity.
    ``classifier_config`` is an ``exo2d.har.ClassifierConfig`` (default: its defaults).
    """
    from sklearn.model_selection import GroupKFold

    from . import har

    cfg = har.WindowConfig(rate_hz, int(window), overlap)
    windows = har.segment(recordings, cfg)
    if windows.labels is None:
        raise Exo2DError("streaming evaluation needs an activity column in every file")
    if test is None:
        subjects = np.array(sorted(set(windows.subjects.tolist())), dtype=object)
        if len(subjects) < 2:
            raise Exo2DError("a subject-wise streaming evaluation needs at least 2 subjects, "
                             f"the data has {len(subjects)}")
        groups = GroupKFold(n_splits=min(folds, len(subjects))).split(subjects, groups=subjects)
        plan = []
        for train_index, test_index in groups:
            held = set(subjects[test_index].tolist())
            plan.append(([r for r in recordings if not held & set(r.subjects.tolist())],
                         [r for r in recordings if held & set(r.subjects.tolist())]))
    else:
        plan = [(list(recordings), list(test))]
    offline_right = offline_total = 0
    labels_all: List[StreamedLabel] = []
    found: List[Optional[float]] = []
    described: List[Dict[str, Any]] = []
    seconds = 0.0
    for train_recordings, test_recordings in plan:
        model = har.train_model(har.segment(train_recordings, cfg), classifier, split="subject",
                                config=classifier_config or har.ClassifierConfig())
        held_windows = har.segment(test_recordings, cfg)
        offline_right += int(np.sum(model.predict_windows(held_windows.data) == held_windows.labels))
        offline_total += len(held_windows)
        for recording in test_recordings:
            start = time.perf_counter()
            streamed = stream(model, recording, config)
            seconds += time.perf_counter() - start
            labels_all += streamed
            found += delays(streamed, recording, config.hold_s)
            described += changes(recording)
    pure = [label for label in labels_all if label.pure]
    return {
        "window": int(window),
        "window_s": cfg.seconds,
        "hop_s": config.hop_samples(rate_hz) / rate_hz,
        "votes": config.votes,
        "offline_accuracy": offline_right / offline_total,
        "streaming_accuracy": _accuracy(pure),
        "accuracy_all": _accuracy(labels_all),
        "transitions": len(found),
        "missed": sum(d is None for d in found),
        "median_delay_s": _median_delay(found),
        "delays_s": found,
        "changes": [{**change, "delay_s": delay} for change, delay in zip(described, found)],
        "ms_per_label": seconds / len(labels_all) * 1e3,
    }
