"""Figures of a HAR evaluation: the confusion matrix and the learning curve."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .classifiers import ClassifierConfig, _cv
from .evaluation import Evaluation
from .model import HARModel
from .recordings import PathLike
from .windows import Windows


def confusion_figure(result: Evaluation, path: PathLike, title: str = "") -> Path:
    """Write the confusion matrix (row-normalised, counts in the cells) as a PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from sklearn.metrics import ConfusionMatrixDisplay

    fig = Figure(figsize=(6.4, 5.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    matrix = np.array(result.confusion, dtype=float)
    normalised = matrix / np.maximum(matrix.sum(axis=1, keepdims=True), 1)
    display = ConfusionMatrixDisplay(normalised, display_labels=result.labels)
    display.plot(ax=ax, cmap="Blues", values_format=".2f", colorbar=False, xticks_rotation=30)
    ax.set_title(title or f"{result.split}: accuracy {result.accuracy:.3f}")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def learning_curve_figure(windows: Windows, path: PathLike, model: HARModel, split: str = "random",
                          seed: int = 0, config: ClassifierConfig = ClassifierConfig()) -> Path:
    """Write sklearn's learning curve (accuracy against training windows) as a PNG.

    The curve refits ``model``'s pipeline (for the SVM, with the gamma and C its
    search chose) on growing parts of each training fold.

    This replaces the paper's SVM "epochs" figures: an SVM is fitted by solving
    one convex optimisation problem to convergence, not by repeated passes over
    the data, so it has no epochs. What the paper's figures were after, whether
    the model overfits and whether more data would help, is what the learning
    curve shows.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from sklearn.base import clone
    from sklearn.model_selection import learning_curve

    cv = _cv(split, windows.labels, windows.subjects, config.cv_folds, seed)
    estimator = clone(model.estimator)
    sizes, train_scores, val_scores = learning_curve(
        estimator, windows.data, windows.labels, groups=windows.subjects if split == "subject" else None,
        cv=cv, train_sizes=np.linspace(0.2, 1.0, 5), n_jobs=1, shuffle=True, random_state=seed,
    )
    fig = Figure(figsize=(6.4, 4.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for scores, name in ((train_scores, "training"), (val_scores, "validation")):
        mean, std = scores.mean(axis=1), scores.std(axis=1)
        ax.plot(sizes, mean, marker="o", label=f"{name} accuracy")
        ax.fill_between(sizes, mean - std, mean + std, alpha=0.2)
    ax.set_xlabel("training windows")
    ax.set_ylabel("accuracy")
    ax.set_ylim(0, 1.02)
    ax.set_title(f"learning curve: {model.classifier}, {split} split")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
