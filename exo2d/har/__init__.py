"""Human activity recognition from IMU CSVs (HAR paper, section 2.1): windows, features, SVM and RF.

The pipeline, as in the paper:

1. **Segmentation**: each recording is cut into windows of ``window`` samples
   (N = 128, 2.56 s at 50 Hz) overlapping by ``overlap`` (50 %). Windows never
   cross a change of file, subject or activity.
2. **Features** per window and channel: mean (eq. 1), standard deviation with
   N - 1 (eq. 2), RMS (eq. 3) and the signal magnitude area (eq. 4), 4 x 6 = 24
   features. Eq. 4 sums |acc_x| + |acc_y| + |acc_z| over the window; with a
   feature per channel, as the paper's count of 24 implies, each channel's SMA
   is its mean absolute value, and the accelerometer's SMA of eq. 4 is the sum
   of its three.
3. **Normalisation**: z-score with the training windows' mean and standard
   deviation (eq. 5): a ``StandardScaler`` inside the sklearn ``Pipeline``, so
   cross-validation and test sets never leak into it.
4. **Classifiers**: an RBF-kernel SVC whose gamma and C are chosen by 5-fold
   cross-validation, and a random forest of T = 100 trees.

Evaluation follows the paper (a stratified 70/30 split and 5-fold CV) and adds a
subject-wise evaluation (whole subjects held out), because random splits of
overlapping windows from the same people inflate accuracy.

Steps 2-4 are one scikit-learn ``Pipeline`` (``build_pipeline``): it takes raw
windows and returns labels, so the Pipeline is the model. Saved models are
skops files: the fitted Pipeline without pickle, and loading refuses any type
that is not a known scikit-learn or NumPy one or exo2d's features function, so
a shared model file cannot run code.

One module per stage, in the order above: ``recordings`` (the CSV files),
``windows`` (segmentation and features), ``classifiers`` (the Pipelines),
``model`` (a fitted, saved model), ``evaluation`` (scores, CV, the window
sweep), ``figures`` and ``report``. Everything is importable from ``exo2d.har``.
"""

from ..constants import ACTIVITIES, CHANNELS
from .classifiers import CLASSIFIERS, SPLITS, ClassifierConfig, build_pipeline
from .evaluation import Evaluation, evaluate, evaluate_model, score, split_indices, window_sweep
from .figures import confusion_figure, learning_curve_figure
from .model import MODEL_FORMAT, MODEL_VERSION, TRUSTED_MODEL_TYPES, HARModel, train_model
from .recordings import (MAX_ABS_VALUE, MAX_TIME, SAMPLE, PathLike, Recording, find_csv_files, load_recordings,
                         read_csv, sample_data_dir)
from .report import evaluation_table, sweep_table, write_report
from .windows import (FEATURE_NAMES, FEATURES, WindowConfig, Windows, accelerometer_sma, features_step, segment,
                      window_features)

__all__ = [
    "ACTIVITIES", "CHANNELS", "CLASSIFIERS", "FEATURES", "FEATURE_NAMES", "MAX_ABS_VALUE", "MAX_TIME", "MODEL_FORMAT",
    "MODEL_VERSION", "SAMPLE", "SPLITS", "TRUSTED_MODEL_TYPES", "ClassifierConfig", "Evaluation", "HARModel",
    "PathLike", "Recording", "WindowConfig", "Windows", "accelerometer_sma", "build_pipeline", "confusion_figure",
    "evaluate", "evaluate_model", "evaluation_table", "features_step", "find_csv_files", "learning_curve_figure",
    "load_recordings", "read_csv", "sample_data_dir", "score", "segment", "split_indices", "sweep_table",
    "train_model", "window_features", "window_sweep", "write_report",
]
