"""The classifiers as scikit-learn Pipelines: features, z-score (eq. 5), then an RBF SVC or a random forest."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Tuple

import numpy as np

from ..errors import Exo2DError
from .windows import Windows, features_step

CLASSIFIERS = ("svm", "rf")
"""Classifier kinds: RBF SVC and random forest."""
SPLITS = ("random", "subject")
"""Evaluation splits: stratified random windows (the paper) or whole subjects held out."""


@dataclass(frozen=True)
class ClassifierConfig:
    """Hyperparameters of the two classifiers (HAR paper, section 2.1)."""

    svm_gammas: Tuple[float, ...] = (0.003, 0.01, 0.03, 0.1)
    """RBF gamma values searched by cross-validation."""
    svm_cs: Tuple[float, ...] = (1.0, 10.0, 100.0)
    """SVC C values searched by cross-validation."""
    cv_folds: int = 5
    """Folds of the cross-validation (k = 5)."""
    rf_trees: int = 100
    """Trees of the random forest (T = 100)."""


def build_pipeline(classifier: str = "svm", seed: int = 0, config: ClassifierConfig = ClassifierConfig(),
                   cv: Any = None):
    """An unfitted sklearn Pipeline from raw (n, N, 6) windows: features (eqs. 1-4), z-score (eq. 5), the classifier.

    The Pipeline *is* the model: it takes windows of samples and returns labels,
    so cross-validation, the learning curve and a saved model all run the same
    three steps. For ``"svm"`` the pipeline is wrapped in a ``GridSearchCV`` that
    picks gamma and C by cross-validation over the folds ``cv`` (a scikit-learn
    splitter, or by default ``cv_folds`` stratified folds; grouped by subject
    when ``cv`` is a ``GroupKFold`` and ``fit`` is given ``groups``). The z-score
    sits inside, so it is fitted on each training fold only.
    """
    from sklearn.ensemble import RandomForestClassifier
    from sklearn.model_selection import GridSearchCV
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    if classifier == "svm":
        pipeline = Pipeline([("features", features_step()), ("zscore", StandardScaler()), ("svc", SVC(kernel="rbf"))])
        grid = {"svc__gamma": list(config.svm_gammas), "svc__C": list(config.svm_cs)}
        return GridSearchCV(pipeline, grid, cv=cv if cv is not None else config.cv_folds, n_jobs=1)
    if classifier == "rf":
        return Pipeline([
            ("features", features_step()),
            ("zscore", StandardScaler()),
            ("forest", RandomForestClassifier(n_estimators=config.rf_trees, random_state=seed, n_jobs=1)),
        ])
    raise Exo2DError(f"unknown classifier {classifier!r}: expected one of {', '.join(CLASSIFIERS)}")


def _fit(classifier: str, seed: int, windows: Windows, index: np.ndarray, split: str, config: ClassifierConfig):
    """The classifier's Pipeline fitted on the windows at ``index``; an SVM's search gets folds of those windows."""
    X, y, groups = windows.data[index], windows.labels[index], windows.subjects[index]
    kinds = sorted(set(y.tolist()))
    if len(kinds) < 2:
        raise Exo2DError(f"a classifier needs windows of at least two activities to learn from; the training data "
                         f"has only {', '.join(map(repr, kinds)) or 'none'}")
    if classifier == "svm":
        estimator = build_pipeline(classifier, seed, config, cv=_cv(split, y, groups, config.cv_folds, seed=0))
        return estimator.fit(X, y, **({"groups": groups} if split == "subject" else {}))
    return build_pipeline(classifier, seed, config).fit(X, y)


def _cv(split: str, labels: np.ndarray, groups: np.ndarray, folds: int, seed: int):
    from sklearn.model_selection import GroupKFold, StratifiedKFold

    if split == "subject":
        n_groups = len(set(groups.tolist()))
        if n_groups < 2:
            raise Exo2DError(f"subject-wise evaluation needs at least 2 subjects, the data has {n_groups}")
        return GroupKFold(n_splits=min(folds, n_groups))
    smallest = min(np.unique(labels, return_counts=True)[1])
    if smallest < 2:
        raise Exo2DError("every activity needs at least 2 windows for cross-validation")
    return StratifiedKFold(n_splits=min(folds, smallest), shuffle=True, random_state=seed)


def _nested(classifier: str, seed: int, config: ClassifierConfig, split: str, windows: Windows, outer_cv):
    """The unfitted Pipeline for cross-validation over ``outer_cv``: an SVM's inner gamma/C search gets folds that
    fit inside every outer training fold (subject-wise: no more folds than the fewest subjects of one)."""
    from sklearn.model_selection import GroupKFold

    if classifier != "svm" or split != "subject":
        return build_pipeline(classifier, seed, config)
    fewest = min(len(set(windows.subjects[train].tolist()))
                 for train, _ in outer_cv.split(windows.data, windows.labels, windows.subjects))
    if fewest < 2:
        raise Exo2DError("subject-wise cross-validation needs at least 3 subjects")
    return build_pipeline(classifier, seed, config, cv=GroupKFold(n_splits=min(config.cv_folds, fewest)))
