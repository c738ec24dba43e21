"""Synthetic IMU recordings of the HAR paper's five activities, from a seeded model of each subject.

A waist-worn IMU (x forward, y left, z up when standing upright) records, at
``rate_hz``, the accelerometer's specific force (gravity included: +9.81 m/s^2
on z when upright and still) and the gyroscope's angular rate:

* **walking, stairs up, stairs down**: periodic trunk accelerations at the step
  frequency with a second harmonic, sideways sway and roll at the stride
  frequency (half the step frequency), pitch and yaw rates, a trunk lean
  (stairs up leans forward, stairs down slightly back) and, going down stairs,
  a sharp impact at every footfall;
* **sitting down, standing up**: repeated chair transitions (quiet, transition,
  quiet, a slow return to the starting posture). Both lean the trunk forward and back (similar pitch rates): they
  differ in whether the pelvis first drops or first rises, and in the posture
  they start and end in. They are the hard pair, as in the paper.

Subjects differ in cadence, movement amplitude, transition speed, how the
sensor sits on the body (a fixed tilt that moves gravity between the axes),
sensor bias and noise, and stride-to-stride variability, so a model that
learns one person's sensor offsets does not get them for free on another.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Sequence, Tuple, Union

import numpy as np

from .constants import ACTIVITIES, CHANNELS, GRAVITY
from .errors import Exo2DError


@dataclass(frozen=True)
class GaitPattern:
    """How one periodic activity moves the trunk (before subject scaling)."""

    step_hz: float
    """Footfalls per second."""
    vertical: float
    """Vertical acceleration amplitude (m/s^2)."""
    forward: float
    """Forward acceleration amplitude (m/s^2)."""
    lateral: float
    """Sideways acceleration amplitude at the stride frequency (m/s^2)."""
    pitch_rate: float
    """Pitch rate amplitude (rad/s)."""
    roll_rate: float
    """Roll rate amplitude (rad/s)."""
    yaw_rate: float
    """Yaw rate amplitude (rad/s)."""
    lean_deg: float
    """Mean trunk lean, forward positive (degrees)."""
    impact: float
    """Height of a footfall impact pulse (m/s^2)."""


GAITS: Dict[str, GaitPattern] = {
    "walking": GaitPattern(1.9, 2.4, 1.6, 0.9, 0.45, 0.30, 0.35, 3.0, 0.0),
    "stairs_up": GaitPattern(1.5, 2.9, 1.0, 1.1, 0.65, 0.35, 0.30, 12.0, 0.0),
    "stairs_down": GaitPattern(1.7, 2.6, 1.2, 1.2, 0.55, 0.45, 0.30, -3.0, 4.5),
}
"""The periodic activities."""


@dataclass(frozen=True)
class Subject:
    """One person wearing the sensor."""

    name: str
    cadence: float
    """Multiplies every step frequency."""
    amplitude: float
    """Multiplies every movement amplitude."""
    transition_s: float
    """Duration of a chair transition (s)."""
    tilt_pitch_deg: float
    """How far the sensor is pitched on the body (degrees)."""
    tilt_roll_deg: float
    """How far the sensor is rolled on the body (degrees)."""
    acc_bias: tuple
    """Accelerometer bias per axis (m/s^2)."""
    gyro_bias: tuple
    """Gyroscope bias per axis (rad/s)."""
    acc_noise: float
    """Accelerometer white noise (m/s^2)."""
    gyro_noise: float
    """Gyroscope white noise (rad/s)."""
    variability: float
    """Stride-to-stride amplitude variation (fraction)."""


def make_subject(index: int, rng: np.random.Generator) -> Subject:
    """Draw subject number ``index`` (1-based) from ``rng``."""
    return Subject(
        name=f"S{index:02d}",
        cadence=float(rng.uniform(0.85, 1.15)),
        amplitude=float(rng.uniform(0.75, 1.25)),
        transition_s=float(rng.uniform(2.0, 3.2)),
        tilt_pitch_deg=float(rng.normal(0.0, 5.0)),
        tilt_roll_deg=float(rng.normal(0.0, 4.0)),
        acc_bias=tuple(float(v) for v in rng.normal(0.0, 0.15, 3)),
        gyro_bias=tuple(float(v) for v in rng.normal(0.0, 0.02, 3)),
        acc_noise=float(rng.uniform(0.05, 0.25)),
        gyro_noise=float(rng.uniform(0.01, 0.05)),
        variability=float(rng.uniform(0.05, 0.15)),
    )


def _smooth_noise(n: int, rate_hz: float, rng: np.random.Generator, cutoff_hz: float = 0.5) -> np.ndarray:
    """Zero-mean noise of unit standard deviation varying at about ``cutoff_hz``."""
    knots = max(2, int(n / rate_hz * cutoff_hz) + 2)
    values = rng.normal(0.0, 1.0, knots)
    return np.interp(np.linspace(0, knots - 1, n), np.arange(knots), values)


def _gait(pattern: GaitPattern, subject: Subject, t: np.ndarray, rate_hz: float, rng: np.random.Generator):
    """Body-frame accelerations, angular rates and trunk pitch of a periodic activity."""
    f = pattern.step_hz * subject.cadence
    phase = rng.uniform(0, 2 * math.pi)
    w = 2 * math.pi * f * t + phase
    gain = subject.amplitude * (1.0 + subject.variability * _smooth_noise(len(t), rate_hz, rng, cutoff_hz=f))
    acc = np.zeros((len(t), 3))
    gyro = np.zeros((len(t), 3))
    acc[:, 0] = pattern.forward * gain * np.sin(w + math.pi / 2)
    acc[:, 1] = pattern.lateral * gain * np.sin(w / 2)
    acc[:, 2] = pattern.vertical * gain * (np.sin(w) + 0.35 * np.sin(2 * w + 0.8))
    if pattern.impact:
        # a short pulse just after every footfall (phase 0 of each step)
        step_phase = np.mod(w, 2 * math.pi)
        acc[:, 2] += pattern.impact * gain * np.exp(-0.5 * ((step_phase - 0.3) / 0.18) ** 2)
    gyro[:, 0] = pattern.roll_rate * gain * np.sin(w / 2 + 0.4)
    gyro[:, 1] = pattern.pitch_rate * gain * np.sin(w + 1.2)
    gyro[:, 2] = pattern.yaw_rate * gain * np.sin(w / 2 + 2.0)
    pitch = np.radians(pattern.lean_deg) + 0.03 * gain * np.sin(w + 1.2 - math.pi / 2)
    return acc, gyro, pitch


def _chair(activity: str, subject: Subject, t: np.ndarray, rate_hz: float, rng: np.random.Generator):
    """Repeated sit-down or stand-up transitions, each clip: quiet, transition, quiet, reset.

    During the reset the trunk drifts slowly back to the starting posture (the
    change of height between clips is not seen: each clip's accelerations come
    from its own height profile, as in a dataset of repeated trials).
    """
    n = len(t)
    dt = 1.0 / rate_hz
    acc = np.zeros((n, 3))
    gyro = np.zeros((n, 3))
    lean = np.zeros(n)  # trunk pitch, forward positive (rad)
    seated_lean = math.radians(8.0)
    drop = 0.45 * subject.amplitude
    sitting_down = activity == "sitting_down"
    begin = 0
    while begin < n:
        quiet_before, quiet_after, reset = rng.uniform(0.6, 1.4), rng.uniform(0.6, 1.4), rng.uniform(1.0, 1.6)
        d = subject.transition_s * rng.uniform(0.9, 1.1)
        length = int(round((quiet_before + d + quiet_after + reset) * rate_hz))
        local = np.arange(length) * dt
        u = np.clip((local - quiet_before) / d, 0.0, 1.0)
        progress = u * u * (3 - 2 * u)  # smooth 0 -> 1
        peak = math.radians(rng.uniform(28, 40) * subject.amplitude)
        forward_lean = peak * np.sin(math.pi * np.clip(u * 1.15, 0, 1)) ** 2
        if sitting_down:  # upright and high -> seated and low
            height = -drop * progress
            posture = seated_lean * progress
        else:  # seated and low -> upright and high
            height = -drop * (1 - progress)
            posture = seated_lean * (1 - progress)
        r = np.clip((local - (quiet_before + d + quiet_after)) / reset, 0.0, 1.0)
        back = r * r * (3 - 2 * r)
        posture = posture + (posture[0] - posture[-1]) * back  # drift back to the starting posture
        clip_lean = forward_lean + posture
        stop = min(n, begin + length)
        k = stop - begin
        acc[begin:stop, 2] = np.gradient(np.gradient(height, dt), dt)[:k]
        acc[begin:stop, 0] = 0.35 * np.gradient(np.gradient(np.sin(clip_lean), dt), dt)[:k]  # the trunk's swing
        lean[begin:stop] = clip_lean[:k]
        begin = stop
    lean = lean + 0.01 * _smooth_noise(n, rate_hz, rng, cutoff_hz=1.0)
    gyro[:, 1] = np.gradient(lean, dt)
    gyro[:, 0] = 0.02 * _smooth_noise(n, rate_hz, rng, cutoff_hz=2.0)
    return acc, gyro, lean


def synthesize(activity: str, subject: Subject, seconds: float = 30.0, rate_hz: float = 50.0,
               seed: int = 0) -> np.ndarray:
    """One recording of ``activity`` by ``subject``: an (n, 6) array of acc_x..gyro_z."""
    if activity not in ACTIVITIES:
        raise Exo2DError(f"unknown activity {activity!r}: expected one of {', '.join(ACTIVITIES)}")
    rng = np.random.default_rng(seed)
    n = int(round(seconds * rate_hz))
    t = np.arange(n) / rate_hz
    if activity in GAITS:
        acc, gyro, pitch = _gait(GAITS[activity], subject, t, rate_hz, rng)
    else:
        acc, gyro, pitch = _chair(activity, subject, t, rate_hz, rng)
    # Gravity seen by a sensor pitched by the trunk lean plus its mounting tilt, and rolled.
    theta = pitch + math.radians(subject.tilt_pitch_deg)
    phi = math.radians(subject.tilt_roll_deg)
    gravity = np.stack([-GRAVITY * np.sin(theta), GRAVITY * np.cos(theta) * math.sin(phi),
                        GRAVITY * np.cos(theta) * math.cos(phi)], axis=1)
    acc = acc + gravity + np.array(subject.acc_bias) + rng.normal(0.0, subject.acc_noise, (n, 3))
    gyro = gyro + np.array(subject.gyro_bias) + rng.normal(0.0, subject.gyro_noise, (n, 3))
    return np.hstack([acc, gyro])


def make_dataset(out_dir: Union[str, os.PathLike], subjects: int = 6, seed: int = 0, seconds: float = 30.0,
                 rate_hz: float = 50.0, activities: Sequence[str] = ACTIVITIES) -> List[Path]:
    """Write one CSV per subject (``subject_01.csv``, ...) with a recording of each activity.

    Columns: ``time, subject, activity`` and the six IMU channels. Returns the paths written.
    """
    if not (isinstance(subjects, int) and subjects >= 1):
        raise Exo2DError(f"subjects must be a whole number >= 1, got {subjects!r}")
    if not (seconds > 0 and rate_hz > 0):
        raise Exo2DError(f"seconds and rate_hz must be > 0, got {seconds!r} and {rate_hz!r}")
    if int(round(seconds * rate_hz)) < 2:
        raise Exo2DError(f"seconds = {seconds!r} at {rate_hz:g} Hz gives {int(round(seconds * rate_hz))} samples an "
                         f"activity; expected at least 2 (a window of the HAR paper needs 128: 2.56 s)")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    paths = []
    for index in range(1, subjects + 1):
        subject = make_subject(index, rng)
        path = out / f"subject_{index:02d}.csv"
        tmp = path.with_name(f".{path.name}.tmp")
        try:
            _write_subject(tmp, subject, activities, seconds, rate_hz, rng)
            os.replace(tmp, path)
        finally:
            if tmp.exists():
                tmp.unlink()
        paths.append(path)
    return paths


def _write_subject(tmp: Path, subject: "Subject", activities: Sequence[str], seconds: float, rate_hz: float,
                   rng: np.random.Generator) -> None:
    """One subject's recordings of ``activities``, back to back, as a CSV at ``tmp``."""
    with open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time", "subject", "activity", *CHANNELS])
        offset = 0.0
        for activity in activities:
            data = synthesize(activity, subject, seconds, rate_hz, seed=int(rng.integers(2**31)))
            times = offset + np.arange(len(data)) / rate_hz
            for time, row in zip(times, data):
                writer.writerow([f"{time:.3f}", subject.name, activity, *(f"{v:.4f}" for v in row)])
            offset = times[-1] + 1.0 / rate_hz


DEFAULT_SCHEDULE: Tuple[Tuple[str, float], ...] = (
    ("walking", 8.0), ("stairs_down", 10.0), ("walking", 8.0), ("stairs_up", 8.0),
)
"""A 34 s walk: walk, go down stairs, walk, climb stairs ((activity, seconds) pairs)."""
TRANSITION_SCHEDULE: Tuple[Tuple[str, float], ...] = (
    ("walking", 5.0), ("stairs_up", 8.0), ("walking", 3.0), ("stairs_down", 8.0), ("walking", 4.0),
)
"""The transition course, 28 s: walk, climb stairs, a landing, go down stairs, walk (``exo2d har-walk transition``,
and the course of ``exo2d compare``)."""


def schedule_recording(schedule: Sequence[Tuple[str, float]] = DEFAULT_SCHEDULE, subject: int = 7, seed: int = 1,
                       rate_hz: float = 50.0):
    """One subject doing the ``schedule``'s (activity, seconds) back to back, as an ``exo2d.har.Recording``.

    The subject and seed default to one that is not in the shipped sample
    (``make_dataset(subjects=6, seed=0)``), so a model trained on the sample
    meets a new person.
    """
    from .har import Recording

    if not schedule:
        raise Exo2DError("the schedule must list at least one (activity, seconds) pair")
    for activity, seconds in schedule:
        if activity not in ACTIVITIES:
            raise Exo2DError(f"unknown activity {activity!r} in the schedule: expected one of {', '.join(ACTIVITIES)}")
        if not seconds > 0:
            raise Exo2DError(f"each schedule entry needs seconds > 0, got {seconds!r} for {activity}")
    rng = np.random.default_rng(seed)
    person = make_subject(subject, rng)
    signals, activities = [], []
    for activity, seconds in schedule:
        data = synthesize(activity, person, seconds, rate_hz, seed=int(rng.integers(2**31)))
        signals.append(np.round(data, 4))
        activities += [activity] * len(data)
    signals = np.concatenate(signals)
    times = np.round(np.arange(len(signals)) / rate_hz, 3)
    return Recording(f"<schedule of {person.name}>", signals, np.full(len(signals), person.name, dtype=object), times,
                     np.array(activities, dtype=object))


def make_schedule(path: Union[str, os.PathLike], schedule: Sequence[Tuple[str, float]] = DEFAULT_SCHEDULE,
                  subject: int = 7, seed: int = 1, rate_hz: float = 50.0) -> Path:
    """Write ``schedule_recording(...)`` as a CSV (columns as in ``make_dataset``), for ``exo2d har-walk``."""
    recording = schedule_recording(schedule, subject, seed, rate_hz)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["time", "subject", "activity", *CHANNELS])
        for time, name, activity, row in zip(recording.times, recording.subjects, recording.activities,
                                             recording.signals):
            writer.writerow([f"{time:.3f}", name, activity, *(f"{v:.4f}" for v in row)])
    os.replace(tmp, path)
    return path
