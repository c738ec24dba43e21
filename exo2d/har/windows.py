"""Windows and their features (HAR paper, section 2.1: segmentation and eqs. 1-4)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Annotated, List, Optional, Sequence, Tuple

import numpy as np

from ..checks import Number, Positive, validate
from ..errors import Exo2DError
from .recordings import CHANNELS, Recording

FEATURES = ("mean", "std", "rms", "sma")
"""Per-channel features, eqs. (1)-(4)."""
FEATURE_NAMES = tuple(f"{channel}_{feature}" for feature in FEATURES for channel in CHANNELS)
"""The 24 feature names, in the order of ``window_features``' columns."""


@dataclass(frozen=True)
class WindowConfig:
    """How recordings are cut into windows; the defaults are the HAR paper's."""

    rate_hz: Positive = 50.0
    """Sampling rate of the recordings (Hz)."""
    window: Annotated[int, Number(whole=True, ge=2)] = 128
    """Samples per window, N (128 = 2.56 s at 50 Hz)."""
    overlap: Annotated[float, Number(ge=0, lt=1)] = 0.5
    """Fraction of a window shared with the next one, in [0, 1)."""

    def __post_init__(self) -> None:
        validate(self, says={"rate_hz": "the sampling rate (Hz)", "window": "the window (samples)",
                             "overlap": "the overlap"})

    @property
    def step(self) -> int:
        """Samples between the starts of consecutive windows."""
        return max(1, int(round(self.window * (1.0 - self.overlap))))

    @property
    def seconds(self) -> float:
        """Length of a window (s)."""
        return self.window / self.rate_hz


@dataclass
class Windows:
    """Windows cut from recordings, with where each came from."""

    data: np.ndarray
    """(n, N, 6) samples of each window."""
    labels: Optional[np.ndarray]
    """(n,) activity of each window, or None for unlabelled recordings."""
    subjects: np.ndarray
    """(n,) subject of each window."""
    sources: np.ndarray
    """(n,) file of each window."""
    start_times: np.ndarray
    """(n,) time of each window's first sample (s)."""
    end_times: np.ndarray
    """(n,) time of each window's last sample (s): when the window is complete."""
    unused_samples: int = 0
    """Samples at the ends of segments too short for another window."""
    config: WindowConfig = field(default_factory=WindowConfig)
    """The settings the windows were cut with."""

    def __len__(self) -> int:
        return len(self.data)

    @property
    def features(self) -> np.ndarray:
        """(n, 24) features of every window (computed once: a window's features depend on it alone)."""
        if getattr(self, "_features", None) is None:
            self._features = window_features(self.data)
        return self._features


def _segments(recording: Recording, by_activity: bool) -> List[Tuple[int, int]]:
    """(start, stop) of the runs of rows with the same subject (and activity)."""
    keys = recording.subjects
    if by_activity and recording.activities is not None:
        keys = np.array([f"{s}\x00{a}" for s, a in zip(recording.subjects, recording.activities)], dtype=object)
    changes = np.flatnonzero(keys[1:] != keys[:-1]) + 1
    bounds = np.concatenate([[0], changes, [len(keys)]])
    return list(zip(bounds[:-1].tolist(), bounds[1:].tolist()))


def segment(recordings: Sequence[Recording], config: WindowConfig = WindowConfig(),
            by_activity: bool = True) -> Windows:
    """Cut ``recordings`` into windows that never cross a change of file, subject or activity.

    With ``by_activity=False`` (unlabelled data, or prediction over a whole
    recording) only file and subject changes cut. Raises ``Exo2DError`` when a
    file gives no window at all.
    """
    from numpy.lib.stride_tricks import sliding_window_view

    n, step = config.window, config.step
    data, labels, subjects, sources, starts, ends = [], [], [], [], [], []
    unused = 0
    for rec in recordings:
        made = 0
        longest = 0
        for start, stop in _segments(rec, by_activity):
            length = stop - start
            longest = max(longest, length)
            if length < n:
                unused += length
                continue
            view = sliding_window_view(rec.signals[start:stop], n, axis=0)[::step]  # (k, 6, N)
            k = len(view)
            first = start + np.arange(k) * step
            unused += length - ((k - 1) * step + n)
            data.append(np.ascontiguousarray(view.transpose(0, 2, 1)))
            if rec.activities is not None:
                labels.append(rec.activities[first])
            subjects.append(rec.subjects[first])
            sources.append(np.full(k, rec.source, dtype=object))
            starts.append(rec.times[first])
            ends.append(rec.times[first + n - 1])
            made += k
        if made == 0:
            what = "subject and activity" if by_activity and rec.activities is not None else "subject"
            raise Exo2DError(
                f"{rec.source}: too few samples for one window: the longest run of one {what} has "
                f"{longest} samples, a window needs {n} ({config.seconds:.2f} s at {config.rate_hz:g} Hz)"
            )
    has_labels = all(rec.activities is not None for rec in recordings)
    return Windows(
        data=np.concatenate(data),
        labels=np.concatenate(labels) if has_labels and labels else None,
        subjects=np.concatenate(subjects),
        sources=np.concatenate(sources),
        start_times=np.concatenate(starts),
        end_times=np.concatenate(ends),
        unused_samples=int(unused),
        config=config,
    )


def window_features(windows: np.ndarray) -> np.ndarray:
    """The 24 features (``FEATURE_NAMES``) of windows shaped (n, N, 6) or (N, 6), vectorised.

    Per channel: mean (eq. 1), standard deviation with N - 1 (eq. 2), RMS (eq. 3)
    and SMA, the mean absolute value (eq. 4 per channel).
    """
    w = np.asarray(windows, dtype=np.float64)
    if w.ndim == 2:
        w = w[None]
    if w.ndim != 3 or w.shape[2] != len(CHANNELS) or w.shape[1] < 2:
        raise Exo2DError(f"windows must be shaped (n, N >= 2, 6), got {np.shape(windows)}")
    mean = w.mean(axis=1)
    std = w.std(axis=1, ddof=1)
    rms = np.sqrt(np.mean(w * w, axis=1))
    sma = np.abs(w).mean(axis=1)
    return np.concatenate([mean, std, rms, sma], axis=1)


def accelerometer_sma(window: np.ndarray) -> float:
    """Eq. (4) as printed: (1/N) sum(|acc_x| + |acc_y| + |acc_z|) of one (N, 6) window."""
    w = np.asarray(window, dtype=np.float64)
    return float(np.abs(w[:, :3]).sum(axis=1).mean())


def features_step():
    """The Pipeline step that turns (n, N, 6) windows into their 24 features: ``window_features`` in a
    scikit-learn ``FunctionTransformer`` (stateless: nothing to fit)."""
    from sklearn.preprocessing import FunctionTransformer

    return FunctionTransformer(window_features, feature_names_out=_feature_names_out)


def _feature_names_out(transformer, input_features) -> np.ndarray:
    """The features step's output names (``FEATURE_NAMES``), for ``get_feature_names_out``."""
    return np.asarray(FEATURE_NAMES, dtype=object)
