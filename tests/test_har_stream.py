"""Streaming HAR: labels every hop from the latest window, the vote, the label delay, the sweep's columns."""


import numpy as np
import pytest

from exo2d import har, har_stream
from helpers import exo2d_cli
from exo2d.errors import Exo2DError
from exo2d.imu import make_dataset, schedule_recording

FAST = har.ClassifierConfig(svm_gammas=(0.01, 0.1), svm_cs=(1.0, 10.0), cv_folds=3, rf_trees=20)
SCHEDULE = (("walking", 6.0), ("stairs_up", 6.0), ("walking", 6.0), ("sitting_down", 6.0))


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    folder = tmp_path_factory.mktemp("har")
    make_dataset(folder, subjects=4, seed=1, seconds=12.0)
    return har.load_recordings([folder])


@pytest.fixture(scope="module")
def model(sample):
    return har.train_model(har.segment(sample, har.WindowConfig(window=32)), "rf", config=FAST)


def recording_of(activities, rate_hz=50.0):
    """A recording whose activity column is ``activities`` (one per sample) and whose signals are zeros."""
    n = len(activities)
    return har.Recording("<test>", np.zeros((n, 6)), np.full(n, "s1", dtype=object), np.arange(n) / rate_hz,
                         np.array(activities, dtype=object))


def labels_at(times, said):
    return [har_stream.StreamedLabel(t, s, s, s, True) for t, s in zip(times, said)]


def test_the_vote_takes_the_commonest_and_a_tie_goes_to_the_latest():
    assert har_stream.majority(["walking", "stairs_up", "walking"]) == "walking"
    assert har_stream.majority(["walking", "stairs_up"]) == "stairs_up"
    assert har_stream.majority(["a", "b", "b", "a"]) == "a"


def test_pushing_samples_one_by_one_gives_the_batch_stream(model):
    recording = schedule_recording(SCHEDULE, subject=9, seed=4)
    config = har_stream.StreamConfig(hop_s=0.2, votes=3)
    batch = har_stream.stream(model, recording, config)
    streamer = har_stream.StreamingClassifier(model, config)
    pushed = [(t, label) for t, row in zip(recording.times, recording.signals)
              if (label := streamer.push(row)) is not None]
    assert [(round(t, 3), label) for t, label in pushed] == [(round(l.time_s, 3), l.label) for l in batch]
    # one label every 10 samples (0.2 s at 50 Hz) once the first 32-sample window is full
    assert batch[0].time_s == pytest.approx(recording.times[31])
    assert np.allclose(np.diff([l.time_s for l in batch]), 0.2)
    # a label is pure only if its window does not straddle a change (changes at 6, 12, 18 s)
    straddles = [l for l in batch if not l.pure]
    assert straddles and all(any(0 < l.time_s - c < 32 / 50 for c in (6.0, 12.0, 18.0)) for l in straddles)


def test_the_delay_is_the_first_label_of_the_new_activity_that_holds():
    recording = recording_of(["walking"] * 100 + ["stairs_up"] * 200)  # the change at 2.0 s, the end at 5.98 s
    times = np.round(np.arange(5, 60) * 0.1, 1)
    said = ["walking" if t < 2.6 else "stairs_up" for t in times]
    said[times.tolist().index(min(times, key=lambda t: abs(t - 2.3)))] = "stairs_up"  # a flicker that does not hold
    found = har_stream.delays(labels_at(times, said), recording, hold_s=1.0)
    assert found == [pytest.approx(0.6)]
    never = ["walking"] * len(times)
    assert har_stream.delays(labels_at(times, never), recording) == [None]
    measured = har_stream.measures(labels_at(times, never), recording)
    assert measured["missed"] == 1 and measured["median_delay_s"] == float("inf")


def test_a_label_held_until_the_next_change_counts_though_shorter_than_hold():
    recording = recording_of(["walking"] * 100 + ["stairs_up"] * 30 + ["walking"] * 100)  # stairs 2.0-2.6 s
    times = np.round(np.arange(5, 46) * 0.1, 1)
    said = ["stairs_up" if 2.3 <= t < 2.75 else "walking" for t in times]
    found = har_stream.delays(labels_at(times, said), recording, hold_s=1.0)
    assert found[0] == pytest.approx(0.3) and found[1] == pytest.approx(0.2)


def test_a_shorter_window_tells_a_change_sooner_on_new_people(sample):
    people = [schedule_recording(SCHEDULE, subject=8, seed=2), schedule_recording(SCHEDULE, subject=9, seed=3)]
    short = har_stream.evaluate_streaming(sample, window=32, classifier="rf", test=people, classifier_config=FAST)
    long = har_stream.evaluate_streaming(sample, window=128, classifier="rf", test=people, classifier_config=FAST)
    assert short["transitions"] == long["transitions"] == 6
    assert short["median_delay_s"] < long["median_delay_s"]
    for result in (short, long):
        assert 0.5 < result["offline_accuracy"] <= 1 and 0.5 < result["streaming_accuracy"] <= 1
        assert result["accuracy_all"] <= result["streaming_accuracy"] + 0.05
        assert len(result["delays_s"]) == 6 and result["ms_per_label"] > 0


def test_the_subject_wise_stream_holds_every_subject_out_once(sample):
    result = har_stream.evaluate_streaming(sample, window=32, classifier="rf", folds=4, classifier_config=FAST)
    assert result["transitions"] == 4 * 4  # each subject's file: five activities back to back
    assert result["median_delay_s"] is not None and result["median_delay_s"] < 3.0


@pytest.mark.parametrize("field, value", [("hop_s", 0), ("hop_s", float("nan")), ("votes", 0), ("votes", 2.5),
                                          ("hold_s", -1)])
def test_bad_stream_settings_name_the_field(field, value):
    with pytest.raises(Exo2DError, match=f"StreamConfig.{field}"):
        har_stream.StreamConfig(**{field: value})


def test_streaming_needs_the_true_activity(model):
    recording = schedule_recording(SCHEDULE, subject=9, seed=4)
    unlabelled = har.Recording("<no activity>", recording.signals, recording.subjects, recording.times, None)
    with pytest.raises(Exo2DError, match="activity column"):
        har_stream.stream(model, unlabelled)


def test_the_sweep_table_gains_the_delay_columns(sample):
    rows = har.window_sweep(sample, sizes=(32,), classifier="rf", repeats=1, config=FAST,
                            stream=har_stream.StreamConfig())
    table = har.sweep_table(rows)
    assert "streaming accuracy | label delay (s) |" in table.splitlines()[0]
    assert rows[0]["transitions"] == 16 and 0 < rows[0]["median_delay_s"] < 3.0
    assert "label delay" not in har.sweep_table(har.window_sweep(sample, sizes=(32,), classifier="rf", repeats=1,
                                                                 config=FAST))


@pytest.mark.slow
def test_har_sweep_cli_prints_the_delay_column(tmp_path):
    make_dataset(tmp_path, subjects=3, seed=1, seconds=8.0)
    result = exo2d_cli("har", "sweep", str(tmp_path), "--windows", "32", "--classifier", "rf", "--hop", "0.25")
    assert result.returncode == 0, result.stderr
    assert "label delay (s)" in result.stdout
    bad = exo2d_cli("har", "sweep", str(tmp_path), "--votes", "0")
    assert bad.returncode == 2 and "votes" in bad.stderr and "Traceback" not in bad.stderr


def test_each_change_is_listed_with_its_delay(sample):
    result = har_stream.evaluate_streaming(sample, window=32, classifier="rf", folds=4, classifier_config=FAST)
    assert len(result["changes"]) == result["transitions"] == 16
    assert [c["delay_s"] for c in result["changes"]] == result["delays_s"]
    first = result["changes"][0]
    assert set(first) == {"time_s", "subject", "from", "to", "delay_s"} and first["from"] != first["to"]
