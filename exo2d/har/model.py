"""A fitted HAR model: the Pipeline with its window settings and labels, saved as a skops file that runs no code."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from ..errors import Exo2DError
from .classifiers import CLASSIFIERS, ClassifierConfig, _fit
from .recordings import CHANNELS, PathLike, Recording
from .windows import FEATURE_NAMES, WindowConfig, Windows, features_step, segment


@dataclass
class HARModel:
    """A fitted classifier with everything needed to use it on new recordings."""

    estimator: Any
    """The fitted sklearn Pipeline: features, z-score, then the classifier ((n, N, 6) windows in, labels out)."""
    windows: WindowConfig
    """Sampling rate, window and overlap the model was trained with."""
    labels: Tuple[str, ...]
    """The activities it knows."""
    classifier: str
    """The classifier: "svm" or "rf"."""
    feature_names: Tuple[str, ...] = FEATURE_NAMES
    """The features it was trained on."""
    exo2d_version: str = ""
    """The exo2d version that trained it."""
    hyperparameters: Dict[str, Any] = field(default_factory=dict)
    """What the cross-validated search chose (the SVM's gamma and C)."""

    def predict_windows(self, data: np.ndarray) -> np.ndarray:
        """Labels of (n, N, 6) windows (or one (N, 6) window)."""
        data = np.asarray(data, dtype=np.float64)
        if data.ndim == 2:
            data = data[None]
        if data.ndim != 3 or data.shape[1:] != (self.windows.window, len(CHANNELS)):
            raise Exo2DError(f"windows must be shaped (n, {self.windows.window}, 6) for this model, got {data.shape}")
        from sklearn import config_context

        with config_context(assume_finite=True):  # the features are finite by construction
            return self.estimator.predict(data)

    def predict_recording(self, recording: Recording) -> List[Tuple[float, float, str]]:
        """(start time, end time, label) of every window of a whole recording, in order.

        The windows follow the model's window and overlap and cut only at a change
        of subject: the recording's activity column, if any, is not used.
        """
        windows = segment([recording], self.windows, by_activity=False)
        labels = self.predict_windows(windows.data)
        return list(zip(windows.start_times.tolist(), windows.end_times.tolist(), labels.tolist()))

    def check_labels(self, recordings: Sequence[Recording]) -> None:
        """Raise ``Exo2DError`` at the first row whose activity the model does not know."""
        known = set(self.labels)
        for rec in recordings:
            if rec.activities is None:
                continue
            bad = np.flatnonzero([label not in known for label in rec.activities])
            if len(bad):
                row = int(bad[0]) + 1
                raise Exo2DError(
                    f"{rec.source}: row {row} (line {row + 1}), column activity: {rec.activities[bad[0]]!r} is not an "
                    f"activity this model knows ({', '.join(self.labels)})"
                )

    def save(self, path: PathLike) -> Path:
        """Write the model as a skops file (atomically: a temporary file moved into place).

        skops stores the fitted Pipeline without pickle; ``load`` refuses any type
        that is not a known scikit-learn or NumPy one, so the file cannot run code.
        """
        import skops.io

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        payload = {"format": MODEL_FORMAT, "version": MODEL_VERSION, "estimator": self.estimator,
                   "windows": asdict(self.windows), "labels": list(self.labels), "classifier": self.classifier,
                   "feature_names": list(self.feature_names),
                   "exo2d_version": self.exo2d_version,
                   "hyperparameters": {k: float(v) for k, v in self.hyperparameters.items()}}
        try:
            skops.io.dump(payload, tmp)
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()
        return path

    @staticmethod
    def load(path: PathLike, trust: bool = False) -> "HARModel":
        """Read a model written by ``save``, running no code from the file.

        A model saved by an older exo2d (a joblib pickle, which can run code when
        read) loads only with ``trust=True``, with a warning.
        """
        import zipfile

        path = Path(path)
        if not path.is_file():
            raise Exo2DError(f"{path}: no such model file")
        if not zipfile.is_zipfile(path):  # skops files are zips; joblib's are pickles
            return _load_pickled_model(path, trust)
        import skops.io

        try:
            untrusted = set(skops.io.get_untrusted_types(file=path))
            unknown = sorted(untrusted - TRUSTED_MODEL_TYPES)
            if unknown:
                raise Exo2DError(f"{path}: refused: it holds types exo2d does not trust ({', '.join(unknown)})")
            payload = skops.io.load(path, trusted=sorted(untrusted))
        except Exo2DError:
            raise
        except Exception as exc:  # a zip that is not a skops file
            raise Exo2DError(f"{path}: not an exo2d HAR model ({type(exc).__name__}: {exc})") from None
        if not (isinstance(payload, dict) and payload.get("format") == MODEL_FORMAT):
            raise Exo2DError(f"{path}: not an exo2d HAR model (made by 'exo2d har train')")
        try:
            estimator = payload["estimator"]
            if payload.get("version") != MODEL_VERSION:
                estimator = _with_features(estimator)
            return HARModel(estimator=estimator, windows=WindowConfig(**payload["windows"]),
                            labels=tuple(payload["labels"]), classifier=str(payload["classifier"]),
                            feature_names=tuple(payload["feature_names"]), exo2d_version=str(payload["exo2d_version"]),
                            hyperparameters=dict(payload["hyperparameters"]))
        except (KeyError, TypeError) as exc:
            raise Exo2DError(f"{path}: an exo2d HAR model with a missing or bad field ({exc})") from None


MODEL_FORMAT = "exo2d-har-model"
MODEL_VERSION = 3
"""3: the Pipeline starts with the features step (windows in); 2 and the pickles before: features in."""
TRUSTED_MODEL_TYPES = frozenset({"sklearn.tree._tree.Tree", "exo2d.har.windows.window_features",
                                 "exo2d.har.windows._feature_names_out"})
"""What a HAR model may hold beyond skops' defaults: the random forest's trees (arrays of split values) and the
features step's two functions, exo2d's own (found by name, not stored as code)."""


def _with_features(estimator):
    """A Pipeline saved by an older exo2d (features computed outside it), with the features step put first."""
    from sklearn.pipeline import Pipeline

    if isinstance(estimator, Pipeline) and estimator.steps[0][0] != "features":
        return Pipeline([("features", features_step())] + list(estimator.steps))
    return estimator


def _load_pickled_model(path: Path, trust: bool) -> HARModel:
    """A model saved by an older exo2d with joblib: a pickle, loaded only when trusted."""
    if not trust:
        raise Exo2DError(f"{path}: an old HAR model, stored as a pickle, which can run code when loaded; if you made "
                         f"it or trust it, load it with --trust (trust=True), or retrain it with 'exo2d har train'")
    import warnings

    import joblib

    warnings.warn(f"{path}: loading a pickle because you trust it (it could run code)", stacklevel=3)
    try:
        payload = joblib.load(path)
    except Exception as exc:  # a file that is not a joblib pickle at all
        raise Exo2DError(f"{path}: not an exo2d HAR model ({type(exc).__name__}: {exc})") from None
    if not (isinstance(payload, dict) and payload.get("format") == MODEL_FORMAT
            and isinstance(payload.get("model"), HARModel)):
        raise Exo2DError(f"{path}: not an exo2d HAR model (made by 'exo2d har train')")
    model = payload["model"]
    model.estimator = _with_features(model.estimator)
    return model


def train_model(windows: Windows, classifier: str = "svm", split: str = "random", seed: int = 0,
                config: ClassifierConfig = ClassifierConfig(), index: Optional[np.ndarray] = None) -> HARModel:
    """Fit a classifier on ``windows`` (or those at ``index``) and wrap it as a ``HARModel``."""
    from .. import __version__

    if windows.labels is None:
        raise Exo2DError("training needs an activity column in every file")
    index = np.arange(len(windows)) if index is None else index
    if classifier not in CLASSIFIERS:
        raise Exo2DError(f"unknown classifier {classifier!r}: expected one of {', '.join(CLASSIFIERS)}")
    estimator = _fit(classifier, seed, windows, index, split, config)
    chosen = {}
    if hasattr(estimator, "best_estimator_"):  # the SVM's search: keep the refitted best pipeline
        chosen = {name.split("__")[-1]: value for name, value in estimator.best_params_.items()}
        estimator = estimator.best_estimator_
    return HARModel(estimator, windows.config, tuple(sorted(set(windows.labels[index].tolist()))), classifier,
                    exo2d_version=__version__, hyperparameters=chosen)
