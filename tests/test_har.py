"""HAR (paper 2.1) with real CSV files, real numpy features and real sklearn models."""

import csv
import json

from dataclasses import asdict

import numpy as np
import pytest

from exo2d import har
from exo2d.errors import Exo2DError
from helpers import exo2d_cli
from exo2d.imu import make_dataset

FAST = har.ClassifierConfig(svm_gammas=(0.01, 0.1), svm_cs=(1.0, 10.0), cv_folds=3, rf_trees=20)


def write_csv(path, rows, header=("time", "subject", "activity", *har.CHANNELS)):
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def rows_of(n, activity="walking", subject="S1", start=0):
    return [[f"{(start + i) / 50:.2f}", subject, activity,
             *(str(start + i + c / 10) for c in range(6))] for i in range(n)]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    folder = tmp_path_factory.mktemp("har")
    make_dataset(folder, subjects=4, seed=1, seconds=12.0)
    return folder


@pytest.fixture(scope="module")
def windows(dataset):
    return har.segment(har.load_recordings([dataset]))


# -- features ---------------------------------------------------------------------------------------


def test_each_feature_matches_the_papers_equations():
    rng = np.random.default_rng(0)
    window = rng.normal(0.0, 2.0, (128, 6)) + np.arange(6)
    features = dict(zip(har.FEATURE_NAMES, har.window_features(window)[0]))
    n = len(window)
    for c, channel in enumerate(har.CHANNELS):
        w = window[:, c]
        mu = sum(w) / n  # eq. 1
        sigma = (sum((x - mu) ** 2 for x in w) / (n - 1)) ** 0.5  # eq. 2, N - 1
        rms = (sum(x * x for x in w) / n) ** 0.5  # eq. 3
        sma = sum(abs(x) for x in w) / n  # eq. 4, per channel
        assert features[f"{channel}_mean"] == pytest.approx(mu)
        assert features[f"{channel}_std"] == pytest.approx(sigma)
        assert features[f"{channel}_rms"] == pytest.approx(rms)
        assert features[f"{channel}_sma"] == pytest.approx(sma)
    acc_sma = sum(abs(window[i, 0]) + abs(window[i, 1]) + abs(window[i, 2]) for i in range(n)) / n
    assert har.accelerometer_sma(window) == pytest.approx(acc_sma)
    assert acc_sma == pytest.approx(features["acc_x_sma"] + features["acc_y_sma"] + features["acc_z_sma"])
    assert len(har.FEATURE_NAMES) == 24


def test_features_are_vectorised_over_windows():
    data = np.random.default_rng(1).normal(size=(50, 64, 6))
    batch = har.window_features(data)
    assert batch.shape == (50, 24)
    np.testing.assert_allclose(batch[17], har.window_features(data[17])[0])


# -- windows ----------------------------------------------------------------------------------------


def test_windows_never_cross_a_change_of_activity_subject_or_file(tmp_path):
    a = write_csv(tmp_path / "a.csv", rows_of(300, "walking", "S1") + rows_of(200, "stairs_up", "S1", 300)
                  + rows_of(200, "stairs_up", "S2", 500))
    b = write_csv(tmp_path / "b.csv", rows_of(150, "stairs_up", "S2", 700))
    recs = har.load_recordings([a, b])
    w = har.segment(recs, har.WindowConfig(50.0, 128, 0.5))
    first_sample = w.data[:, :, 0]  # acc_x = the row's running number
    for k in range(len(w)):
        run = first_sample[k]
        assert np.all(np.diff(run) == 1)  # contiguous rows
        start = int(run[0])
        segment_of = lambda i: 0 if i < 300 else 1 if i < 500 else 2 if i < 700 else 3
        assert segment_of(start) == segment_of(start + 127)
    # 300 rows give 3 windows (starts 0, 64, 128; 192 + 128 > 300), 200 rows give 2, 150 rows give 1.
    assert len(w) == 3 + 2 + 2 + 1
    assert list(w.labels) == ["walking"] * 3 + ["stairs_up"] * 5
    assert list(w.subjects) == ["S1"] * 5 + ["S2"] * 3
    assert w.end_times[0] == pytest.approx(127 / 50) and w.start_times[1] == pytest.approx(64 / 50)
    assert w.unused_samples == (300 - 256) + (200 - 192) * 2 + (150 - 128)


@pytest.mark.parametrize("window, overlap, step", [(128, 0.5, 64), (64, 0.0, 64), (100, 0.75, 25)])
def test_window_step_follows_the_overlap(window, overlap, step):
    assert har.WindowConfig(50.0, window, overlap).step == step


@pytest.mark.parametrize("kwargs, message", [
    ({"window": 1}, "window"), ({"overlap": 1.0}, "overlap"), ({"rate_hz": 0}, "sampling rate"),
])
def test_invalid_window_settings_are_refused(kwargs, message):
    with pytest.raises(Exo2DError, match=message):
        har.WindowConfig(**kwargs)


# -- bad CSV files --------------------------------------------------------------------------------------


def bad(tmp_path, rows, header=("time", "subject", "activity", *har.CHANNELS)):
    return write_csv(tmp_path / "bad.csv", rows, header)


def test_missing_column_is_named(tmp_path):
    path = bad(tmp_path, [r[:-1] for r in rows_of(200)], header=("time", "subject", "activity", *har.CHANNELS[:-1]))
    with pytest.raises(Exo2DError, match=r"bad\.csv: missing column\(s\) gyro_z"):
        har.read_csv(path)


def test_missing_activity_column_is_named_only_when_needed(tmp_path):
    rows = [[r[0], r[1], *r[3:]] for r in rows_of(200)]
    path = bad(tmp_path, rows, header=("time", "subject", *har.CHANNELS))
    with pytest.raises(Exo2DError, match=r"missing column\(s\) activity"):
        har.read_csv(path)
    assert har.read_csv(path, require_activity=False).activities is None


@pytest.mark.parametrize("value, message", [
    ("", r"row 7 \(line 8\), column acc_y: an empty value, expected a number"),
    ("nan", r"row 7 \(line 8\), column acc_y: 'nan', expected a finite number"),
    ("fast", r"row 7 \(line 8\), column acc_y: 'fast', expected a number"),
])
def test_bad_values_name_file_row_and_column(tmp_path, value, message):
    rows = rows_of(200)
    rows[6][4] = value  # acc_y of the 7th data row
    with pytest.raises(Exo2DError, match=r"bad\.csv: " + message):
        har.read_csv(bad(tmp_path, rows))


def test_empty_label_and_ragged_row_are_named(tmp_path):
    rows = rows_of(200)
    rows[3][2] = ""
    with pytest.raises(Exo2DError, match=r"row 4 \(line 5\), column activity: an empty value"):
        har.read_csv(bad(tmp_path, rows))
    rows = rows_of(200)
    rows[9] = rows[9][:5]
    with pytest.raises(Exo2DError, match=r"row 10 \(line 11\) has 5 values, expected 9"):
        har.read_csv(bad(tmp_path, rows))


def test_too_few_samples_for_one_window(tmp_path):
    path = bad(tmp_path, rows_of(100) + rows_of(100, "stairs_up", start=100))
    with pytest.raises(Exo2DError, match=r"bad\.csv: too few samples for one window: .* 100 "
                                         r"samples, a window needs 128"):
        har.segment([har.read_csv(path)])


def test_missing_files_and_empty_folders(tmp_path):
    with pytest.raises(Exo2DError, match="no such file or folder"):
        har.load_recordings([tmp_path / "nope.csv"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(Exo2DError, match="holds no .csv file"):
        har.load_recordings([tmp_path / "empty"])
    (tmp_path / "blank.csv").write_text("")
    with pytest.raises(Exo2DError, match="the file is empty"):
        har.read_csv(tmp_path / "blank.csv")


def test_a_label_the_model_does_not_know(tmp_path, windows):
    model = har.train_model(windows, "rf", config=FAST)
    path = write_csv(tmp_path / "jog.csv", rows_of(200, "walking") + rows_of(200, "jogging", start=200))
    with pytest.raises(Exo2DError, match=r"jog\.csv: row 201 \(line 202\), column activity: 'jogging' is not an "
                                         r"activity this model knows"):
        har.evaluate_model(model, [har.read_csv(path)])


# -- models and evaluation ----------------------------------------------------------------------------


def test_zscore_is_fitted_on_the_training_windows_only(windows):
    train, test = har.split_indices(windows, "random", seed=0)
    model = har.train_model(windows, "svm", config=FAST, index=train)
    scaler = model.estimator.named_steps["zscore"]
    assert set(model.hyperparameters) == {"gamma", "C"}
    np.testing.assert_allclose(scaler.mean_, windows.features[train].mean(axis=0))
    np.testing.assert_allclose(scaler.scale_, windows.features[train].std(axis=0))
    assert not np.allclose(scaler.mean_, windows.features.mean(axis=0))


def test_the_pipeline_is_the_model_windows_in_labels_out(windows):
    """The features are the Pipeline's first step: it takes raw (n, N, 6) windows, as cross-validation does."""
    from sklearn.model_selection import cross_val_score

    pipeline = har.build_pipeline("rf", config=FAST)
    assert [name for name, _ in pipeline.steps] == ["features", "zscore", "forest"]
    pipeline.fit(windows.data, windows.labels)
    assert list(pipeline[:-1].get_feature_names_out()) == list(har.FEATURE_NAMES)
    np.testing.assert_allclose(pipeline[:1].transform(windows.data[:3]), windows.features[:3])
    scores = cross_val_score(har.build_pipeline("rf", config=FAST), windows.data, windows.labels, cv=3)
    assert scores.mean() > 0.6  # five activities: chance is 0.2


def test_a_model_saved_before_the_features_step_loads_and_predicts_the_same(tmp_path, windows):
    """A version-2 file (features computed outside the Pipeline) gets the features step put first on loading."""
    import skops.io
    from sklearn.pipeline import Pipeline

    model = har.train_model(windows, "rf", config=FAST)
    old = Pipeline(model.estimator.steps[1:])  # zscore and forest only: what version 2 stored
    payload = {"format": har.MODEL_FORMAT, "version": 2, "estimator": old, "windows": asdict(model.windows),
               "labels": list(model.labels), "classifier": "rf", "feature_names": list(har.FEATURE_NAMES),
               "exo2d_version": "0.1.0", "hyperparameters": {}}
    skops.io.dump(payload, tmp_path / "v2.skops")
    loaded = har.HARModel.load(tmp_path / "v2.skops")
    assert loaded.estimator.steps[0][0] == "features"
    np.testing.assert_array_equal(loaded.predict_windows(windows.data), model.predict_windows(windows.data))
    model.save(tmp_path / "v3.skops")
    assert har.HARModel.load(tmp_path / "v3.skops").estimator.steps[0][0] == "features"


def test_random_split_is_stratified_and_seeded(windows):
    train, test = har.split_indices(windows, "random", seed=3)
    assert len(test) == pytest.approx(0.3 * len(windows), abs=1)
    labels, counts = np.unique(windows.labels[test], return_counts=True)
    assert counts.max() - counts.min() <= 1
    again, _ = har.split_indices(windows, "random", seed=3)
    np.testing.assert_array_equal(train, again)
    other, _ = har.split_indices(windows, "random", seed=4)
    assert not np.array_equal(train, other)


def test_subject_split_holds_out_whole_subjects(windows):
    train, test = har.split_indices(windows, "subject", seed=0)
    assert set(windows.subjects[train]).isdisjoint(windows.subjects[test])
    assert set(windows.subjects[train]) | set(windows.subjects[test]) == set(windows.subjects)


@pytest.mark.parametrize("classifier", ["svm", "rf"])
@pytest.mark.parametrize("split", ["random", "subject"])
def test_evaluation_reports_accuracy_per_class_scores_and_cv(windows, classifier, split):
    model, result = har.evaluate(windows, classifier, split, seed=0, config=FAST)
    assert 0.2 < result.accuracy <= 1.0  # well above chance (0.2 for five classes)
    assert set(result.per_class) == set(har.ACTIVITIES)
    matrix = np.array(result.confusion)
    assert matrix.shape == (5, 5) and matrix.sum() == result.n_test
    assert result.accuracy == pytest.approx(np.trace(matrix) / matrix.sum())
    assert result.cv_mean is not None and 0 <= result.cv_std < 0.5 and result.cv_folds >= 2
    _, again = har.evaluate(windows, classifier, split, seed=0, config=FAST)
    assert again.to_dict() == result.to_dict()  # same seed, same result


def test_saved_model_reloads_and_predicts_the_same(tmp_path, windows):
    for classifier in har.CLASSIFIERS:
        model = har.train_model(windows, classifier, config=FAST)
        path = model.save(tmp_path / f"model-{classifier}.skops")
        loaded = har.HARModel.load(path)
        np.testing.assert_array_equal(loaded.predict_windows(windows.data), model.predict_windows(windows.data))
        assert loaded.windows == har.WindowConfig() and loaded.labels == tuple(sorted(har.ACTIVITIES))
        assert loaded.feature_names == har.FEATURE_NAMES and loaded.hyperparameters == model.hyperparameters


def test_loading_something_that_is_not_a_model_is_refused(tmp_path):
    import zipfile

    import skops.io

    (tmp_path / "text.skops").write_text("hello")
    with pytest.raises(Exo2DError, match="an old HAR model, stored as a pickle"):
        har.HARModel.load(tmp_path / "text.skops")
    with pytest.raises(Exo2DError, match="not an exo2d HAR model"):
        har.HARModel.load(tmp_path / "text.skops", trust=True)
    skops.io.dump({"weights": [1, 2]}, tmp_path / "other.skops")
    with pytest.raises(Exo2DError, match="not an exo2d HAR model"):
        har.HARModel.load(tmp_path / "other.skops")
    with zipfile.ZipFile(tmp_path / "zip.skops", "w") as archive:
        archive.writestr("schema.json", "{}")
    with pytest.raises(Exo2DError, match="not an exo2d HAR model"):
        har.HARModel.load(tmp_path / "zip.skops")
    with pytest.raises(Exo2DError, match="no such model file"):
        har.HARModel.load(tmp_path / "missing.skops")


class _Payload:
    """Unpickling this creates the file ``marker``: what a crafted model file could do instead."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_a_crafted_model_file_is_refused_and_its_payload_does_not_run(tmp_path, windows):
    import joblib
    import skops.io

    marker = tmp_path / "ran"
    joblib.dump({"format": "exo2d-har-model", "version": 1, "model": _Payload(marker)}, tmp_path / "old.joblib")
    with pytest.raises(Exo2DError, match="can run code when loaded"):
        har.HARModel.load(tmp_path / "old.joblib")
    assert not marker.exists()
    # a skops file holding a type skops does not know by default: refused before anything is built
    model = har.train_model(windows, "svm", config=FAST)
    payload = {"format": "exo2d-har-model", "estimator": model.estimator, "extra": har.WindowConfig()}
    skops.io.dump(payload, tmp_path / "strange.skops")
    with pytest.raises(Exo2DError, match="refused: it holds types exo2d does not trust .*WindowConfig"):
        har.HARModel.load(tmp_path / "strange.skops")


def test_an_old_pickled_model_loads_only_when_trusted(tmp_path, windows):
    import joblib

    model = har.train_model(windows, "rf", config=FAST)
    joblib.dump({"format": "exo2d-har-model", "version": 1, "model": model}, tmp_path / "old.joblib")
    with pytest.warns(UserWarning, match="loading a pickle because you trust it"):
        loaded = har.HARModel.load(tmp_path / "old.joblib", trust=True)
    np.testing.assert_array_equal(loaded.predict_windows(windows.data[:5]), model.predict_windows(windows.data[:5]))
    result = run("predict", str(tmp_path / "old.joblib"), str(har.sample_data_dir() / "subject_01.csv"))
    assert result.returncode == 2 and "--trust" in result.stderr and "Traceback" not in result.stderr


def test_predict_gives_one_label_per_window_with_its_time(dataset, windows):
    model = har.train_model(windows, "rf", config=FAST)
    recording = har.read_csv(dataset / "subject_01.csv", require_activity=False)
    labels = model.predict_recording(recording)
    step, n = model.windows.step, model.windows.window
    assert len(labels) == (len(recording) - n) // step + 1  # whole recording, no activity cuts
    starts = [s for s, _, _ in labels]
    assert np.allclose(np.diff(starts), step / 50)
    assert all(end == pytest.approx(start + (n - 1) / 50) for start, end, _ in labels)
    assert {label for _, _, label in labels} <= set(har.ACTIVITIES)


def test_window_sweep_rows(dataset):
    rows = har.window_sweep(har.load_recordings([dataset]), sizes=(64, 128), classifier="rf", repeats=2, config=FAST)
    assert [r["window"] for r in rows] == [64, 128]
    assert rows[0]["test_windows"] > rows[1]["test_windows"]
    assert all(0 < r["accuracy"] <= 1 and r["processing_s"] > 0 for r in rows)
    assert "| 64 | 1.28 |" in har.sweep_table(rows)


def test_report_files(tmp_path, windows):
    model, result = har.evaluate(windows, "rf", "subject", config=FAST)
    written = har.write_report(tmp_path, windows, model, result, "subject")
    assert {p.name for p in written} == {"confusion_matrix.png", "learning_curve.png", "metrics.json", "report.md"}
    for p in written:
        assert p.stat().st_size > 0
    assert json.loads((tmp_path / "metrics.json").read_text())["accuracy"] == result.accuracy


# -- sample data ----------------------------------------------------------------------------------------


def test_generator_is_seeded_and_the_shipped_sample_is_its_output(tmp_path):
    made = make_dataset(tmp_path / "a", subjects=6, seed=0)
    shipped = sorted(har.sample_data_dir().glob("*.csv"))
    assert [p.name for p in shipped] == [p.name for p in made]
    for ours, theirs in zip(made, shipped):
        assert ours.read_bytes() == theirs.read_bytes()
    other = make_dataset(tmp_path / "b", subjects=1, seed=1)
    assert other[0].read_bytes() != made[0].read_bytes()


def test_sample_data_looks_like_an_imu(tmp_path):
    recs = har.load_recordings([har.sample_data_dir()])
    assert len(recs) == 6 and len({s for r in recs for s in r.subjects}) == 6
    for rec in recs:
        assert set(rec.activities) == set(har.ACTIVITIES)
        acc = np.linalg.norm(rec.signals[:, :3], axis=1)
        assert 9.0 < np.median(acc) < 10.6  # gravity is in the accelerometer
        walking = rec.signals[rec.activities == "walking"]
        sitting = rec.signals[rec.activities == "sitting_down"]
        assert walking[:, 2].std() > sitting[:, 2].std()  # walking shakes more than a chair transition


# -- CLI -----------------------------------------------------------------------------------------------


def run(*args):
    return exo2d_cli("har", *args)  # the command in this process (tests/helpers.py)


@pytest.mark.slow
def test_cli_round_trip(tmp_path):
    data = tmp_path / "data"
    result = run("make-data", str(data), "--subjects", "3", "--seconds", "10", "--seed", "2")
    assert result.returncode == 0, result.stderr
    assert len(list(data.glob("*.csv"))) == 3
    model = tmp_path / "rf.skops"
    result = run("train", str(data), "--classifier", "rf", "--split", "subject", "--out", str(model),
                 "--report", str(tmp_path / "report"))
    assert result.returncode == 0, result.stderr
    assert "accuracy:" in result.stdout and "CV accuracy" in result.stdout
    assert model.is_file() and (tmp_path / "report" / "confusion_matrix.png").is_file()
    result = run("evaluate", str(model), str(data / "subject_01.csv"), "--json")
    assert result.returncode == 0, result.stderr
    scores = json.loads(result.stdout)
    assert 0 <= scores["accuracy"] <= 1
    assert set(scores["per_class"]["walking"]) >= {"precision", "recall", "f1"}
    result = run("predict", str(model), str(data / "subject_02.csv"))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[0] == "start_s\tend_s\tactivity" and len(lines) > 10
    assert lines[1].split("\t")[2] in har.ACTIVITIES


def test_cli_errors_are_one_line(tmp_path):
    path = write_csv(tmp_path / "short.csv", rows_of(50))
    result = run("train", str(path), "--out", str(tmp_path / "m.skops"))
    assert result.returncode == 2
    assert result.stderr.startswith("exo2d: error: ") and "too few samples" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    result = run("predict", str(tmp_path / "nothing.skops"), str(path))
    assert result.returncode == 2 and "no such model file" in result.stderr


def test_the_shipped_schedule_is_what_make_schedule_writes(tmp_path):
    from pathlib import Path

    import exo2d
    from exo2d.imu import make_schedule

    shipped = Path(exo2d.__file__).resolve().parent / "data" / "har_schedule.csv"
    assert make_schedule(tmp_path / "s.csv").read_bytes() == shipped.read_bytes()


def test_the_shipped_transition_course_is_what_make_schedule_writes(tmp_path):
    from pathlib import Path

    import exo2d
    from exo2d.cli import SHIPPED_SCHEDULES
    from exo2d.imu import TRANSITION_SCHEDULE, make_schedule

    shipped = Path(exo2d.__file__).resolve().parent / "data" / SHIPPED_SCHEDULES["transition"]
    assert make_schedule(tmp_path / "t.csv", TRANSITION_SCHEDULE).read_bytes() == shipped.read_bytes()
    recording = har.read_csv(shipped, require_activity=True)
    changes = [a for k, a in enumerate(recording.activities) if k == 0 or a != recording.activities[k - 1]]
    assert changes == ["walking", "stairs_up", "walking", "stairs_down", "walking"]


# -- faults in the files a student brings ---------------------------------------------------------------


def test_an_excel_csv_with_a_byte_order_mark_keeps_its_first_column(tmp_path):
    path = write_csv(tmp_path / "excel.csv", rows_of(10, start=5000))
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())  # Excel's "CSV UTF-8"
    recording = har.read_csv(path)
    assert recording.times[0] == pytest.approx(100.0)  # the time column, not a numbering from 0


def test_a_blank_last_line_is_not_a_row(tmp_path):
    path = write_csv(tmp_path / "blank.csv", rows_of(10))
    path.write_text(path.read_text() + "\n\n")
    assert len(har.read_csv(path)) == 10


@pytest.mark.parametrize("change, message", [
    (lambda rows: rows[3].__setitem__(4, "1e160"), r"row 4 \(line 5\), column acc_y: '1e160', expected "
                                                   r"a number within \+-1e\+06"),
    (lambda rows: rows[6].__setitem__(0, rows[5][0]), r"row 7 \(line 8\), column time: '0.10', expected a time "
                                                      r"after the previous row's 0.10"),
    (lambda rows: rows.reverse(), r"row 2 \(line 3\), column time: .* \(times must increase\)"),
])
def test_bad_values_are_named_by_file_row_and_column(tmp_path, change, message):
    rows = rows_of(10)
    change(rows)
    with pytest.raises(Exo2DError, match=message):
        har.read_csv(write_csv(tmp_path / "bad.csv", rows))


def test_a_column_twice_in_the_header_is_refused(tmp_path):
    header = ("time", "subject", "activity", *har.CHANNELS, "acc_x")
    path = write_csv(tmp_path / "twice.csv", [row + ["9"] for row in rows_of(10)], header=header)
    with pytest.raises(Exo2DError, match=r"column 'acc_x' appears twice in the header \(columns 4 and 10\)"):
        har.read_csv(path)


def test_upper_case_csv_names_are_found_and_a_file_given_twice_is_refused(tmp_path):
    write_csv(tmp_path / "DATA.CSV", rows_of(10))
    assert [p.name for p in har.find_csv_files([tmp_path])] == ["DATA.CSV"]
    with pytest.raises(Exo2DError, match="given twice"):
        har.find_csv_files([tmp_path / "DATA.CSV", tmp_path])


def test_make_data_too_short_to_hold_samples_is_refused_and_leaves_nothing(tmp_path):
    with pytest.raises(Exo2DError, match="gives 0 samples an activity; expected at least 2"):
        make_dataset(tmp_path / "short", subjects=1, seconds=0.01)
    assert not (tmp_path / "short").exists()  # refused before anything was written


def test_training_on_one_activity_says_so(tmp_path):
    make_dataset(tmp_path, subjects=2, seconds=6.0, activities=("walking",))
    windows = har.segment(har.load_recordings([tmp_path]))
    for classifier in har.CLASSIFIERS:
        with pytest.raises(Exo2DError, match="at least two activities.*only 'walking'"):
            har.train_model(windows, classifier, config=FAST)


@pytest.mark.slow  # an SVM fitted on every 0.64 s window of the sample: about 10 s
@pytest.mark.parametrize("name, window", [("svm", 128), ("svm-stream", 32)])
def test_each_shipped_har_model_is_its_recorded_training(name, window):
    """The shipped models are `exo2d har train sample --split subject` (with `--window 32` for svm-stream): refitting
    on the shipped sample gives the same labels on every window."""
    from exo2d.policies import bundled_har_model

    shipped = har.HARModel.load(bundled_har_model(name))
    assert shipped.windows == har.WindowConfig(50.0, window, 0.5)
    windows = har.segment(har.load_recordings(["sample"], rate_hz=50.0), shipped.windows)
    refitted = har.train_model(windows, "svm", "subject", seed=0)
    assert np.array_equal(refitted.predict_windows(windows.data), shipped.predict_windows(windows.data))
    with pytest.raises(Exo2DError, match="'svm-fast': no such shipped HAR model"):
        bundled_har_model("svm-fast")
