"""IMU in the loop: replay an IMU recording beside the walker, classify it as it streams, feed the label to the policy.

``HARInTheLoop`` wraps an ``Exo2DEnv`` made with activities. It replays an
IMU CSV (``exo2d.har.read_csv``; its ``activity`` column is the ground truth)
in step with simulated time: sample ``i`` "arrives" at ``times[i] - times[0]``
seconds into the episode. The moment a window of the HAR model's size is
complete (its last sample has arrived), the model classifies it and the
predicted activity goes into the observation; never earlier. The terrain
follows the ground truth: when the recording's activity changes, the env lays
the new ground ahead of the walker. The wrapper is the env's activity schedule
(``Exo2DEnv.set_activity_schedule``): after each step the env asks it for the
true activity and the label, and sets both before it makes the observation.

Before the first window is complete the policy is told ``initial_label``
(the exoskeleton is switched on in walking mode).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import gymnasium as gym
import numpy as np

from .activity import ACTIVITIES, activity_of_label
from .errors import Exo2DError

LABEL_SOURCES = ("har", "truth", "none")
"""What the observation is told: the HAR prediction, the true activity, or nothing new (the initial label)."""


@dataclass
class LabelEvent:
    """One window classified during the episode."""

    time_s: float
    """Episode time at which the window was complete and classified (s)."""
    window_start_s: float
    """Episode time of the window's first sample (s)."""
    predicted: str
    """The HAR model's label (as the model names it)."""
    true: str
    """The recording's activity at the window's last sample (as the recording names it)."""


class HARInTheLoop(gym.Wrapper):
    """Replay ``recording`` in step with the env, classify windows with ``har_model`` as they complete.

    Args:
        env: an ``Exo2DEnv`` (or a wrapper of one) made with ``ActivityConfig(activity=...)``.
        recording: an ``exo2d.har.Recording`` with an activity column (the ground truth).
        har_model: an ``exo2d.har.HARModel``; needed with ``labels="har"``.
        labels: "har" (the prediction goes into the observation), "truth" (the true
            activity does, the moment it changes) or "none" (the policy keeps being told
            ``initial_label``).
        initial_label: what the policy is told before the first window completes.
        stream: an ``exo2d.har_stream.StreamConfig``: classify the latest window every
            ``hop_s`` and tell the policy the vote of the last ``votes`` labels
            (``exo2d.har_stream.StreamingClassifier``). Without it (the default), one label
            per window at the model's own overlap (every 1.28 s for the bundled model).
        modes: the activities the policy has a mode for, i.e. was trained to be told (default: the env's
            ``ActivityConfig.choices``). A label of any other activity (the HAR model's sit-to-stand labels, for a
            policy that walks, climbs and descends) leaves the policy told what it was told before, as an
            exoskeleton's mode switch ignores a mode it does not have; the events keep the HAR model's label.

    ``info`` gains ``true_activity``, ``told_activity`` and ``har_events`` (the
    windows classified during that step, as ``LabelEvent``s). The episode is
    truncated when the recording ends.
    """

    def __init__(self, env: gym.Env, recording: Any, har_model: Any = None, labels: str = "har",
                 initial_label: str = "walk", stream: Any = None, modes: Optional[Sequence[str]] = None) -> None:
        super().__init__(env)
        base = env.unwrapped
        if not getattr(base.config, "activity", None) or not base.config.activity.enabled:
            raise Exo2DError("HARInTheLoop needs an env made with activity=ActivityConfig(activity=...)")
        self.modes = tuple(base.config.activity.choices if modes is None else modes)
        unknown = sorted(set(self.modes) - set(ACTIVITIES))
        if not self.modes or unknown:
            raise Exo2DError(f"modes must name one or more of {', '.join(ACTIVITIES)}, got {list(self.modes)!r}")
        if labels not in LABEL_SOURCES:
            raise Exo2DError(f"labels must be one of {', '.join(LABEL_SOURCES)}, got {labels!r}")
        if recording.activities is None:
            raise Exo2DError(f"{recording.source}: an IMU schedule needs an activity column (the true activity)")
        if labels == "har" and har_model is None:
            raise Exo2DError("labels='har' needs a HAR model")
        self.recording = recording
        self.har_model = har_model
        self.labels = labels
        self.initial_label = activity_of_label(initial_label)
        self._true = [activity_of_label(str(a)) for a in recording.activities]
        self._times = np.asarray(recording.times, dtype=np.float64) - float(recording.times[0])
        self.duration_s = float(self._times[-1])
        if har_model is not None:
            har_model.check_labels([recording])
            self._window = har_model.windows.window
            self._step = har_model.windows.step
            if len(recording) < self._window:
                raise Exo2DError(f"{recording.source}: {len(recording)} samples, the HAR model's "
                                 f"window needs {self._window}")
        self._streamer = None
        if stream is not None and har_model is not None:
            from .har_stream import StreamingClassifier

            self._streamer = StreamingClassifier(har_model, stream)
        self.events: List[LabelEvent] = []

    def _sample_index(self, t: float) -> int:
        """Index of the last sample that has arrived by episode time ``t``."""
        return int(np.searchsorted(self._times, t + 1e-9, side="right")) - 1

    def reset(self, **kwargs: Any) -> Tuple[np.ndarray, Dict[str, Any]]:
        self._told = self.initial_label
        if self.labels == "truth":
            self._told = self._mode(self._true[0])
        self._true_now = self._true[0]
        self._next_window = 0  # index of the next window to classify
        self._next_sample = 0  # index of the next sample to stream
        if self._streamer is not None:
            self._streamer.reset()
        self.events = []
        self._new_events: List[LabelEvent] = []
        options = dict(kwargs.pop("options", None) or {})
        options.update(activity=self._true[0], label=self._told)
        self.env.unwrapped.set_activity_schedule(self._schedule)
        obs, info = self.env.reset(options=options, **kwargs)
        info.update(true_activity=self._true[0], told_activity=self._told, har_events=[])
        return obs, info

    def _schedule(self, t: float) -> Tuple[str, str]:
        """The env's activity schedule: (true activity, label told) at episode time ``t``.

        Classifies every window complete by ``t`` (its events are this step's);
        the env sets both before it makes the step's observation.
        """
        index = self._sample_index(t)
        self._true_now = self._true[index]
        if self.labels == "har" and self._streamer is not None:
            while self._next_sample <= index:
                label = self._streamer.push(self.recording.signals[self._next_sample])
                if label is not None:
                    start = self._next_sample - self._window + 1
                    self._new_events.append(LabelEvent(t, float(self._times[start]), label,
                                                       str(self.recording.activities[self._next_sample])))
                    self._told = self._mode(label)
                self._next_sample += 1
        elif self.labels == "har":
            while self._next_window * self._step + self._window - 1 <= index:
                start = self._next_window * self._step
                last = start + self._window - 1
                predicted = str(self.har_model.predict_windows(self.recording.signals[start:last + 1])[0])
                self._new_events.append(LabelEvent(t, float(self._times[start]), predicted,
                                                   str(self.recording.activities[last])))
                self._told = self._mode(predicted)
                self._next_window += 1
        elif self.labels == "truth":
            self._told = self._mode(self._true_now)
        return self._true_now, self._told

    def _mode(self, label: str) -> str:
        """What the policy is told on ``label``: its activity if the policy has a mode for it, else what it was told."""
        activity = activity_of_label(label)
        return activity if activity in self.modes else self._told

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        self._new_events = []
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.events += self._new_events
        info.update(true_activity=self._true_now, told_activity=self._told, har_events=self._new_events)
        if float(info["time"]) >= self.duration_s - 1e-9:
            truncated = True
        return obs, reward, terminated, truncated, info

    def close(self) -> None:
        self.env.unwrapped.set_activity_schedule(None)
        super().close()


def load_schedule(path: Any, rate_hz: float = 50.0):
    """Read an IMU schedule CSV (``exo2d.har.read_csv`` with its activity column required)."""
    from .har import read_csv

    recording = read_csv(path, rate_hz=rate_hz, require_activity=True)
    unknown = sorted({str(a) for a in recording.activities} - set(_known_labels()))
    if unknown:
        row = next(i for i, a in enumerate(recording.activities) if str(a) in unknown) + 1
        raise Exo2DError(f"{path}: row {row} (line {row + 1}), column activity: {unknown[0]!r} is not an activity "
                         f"(expected one of {', '.join(_known_labels())})")
    return recording


def _known_labels() -> Tuple[str, ...]:
    from .activity import ACTIVITIES, HAR_LABEL_TO_ACTIVITY

    return tuple(HAR_LABEL_TO_ACTIVITY) + tuple(a for a in ACTIVITIES if a not in HAR_LABEL_TO_ACTIVITY)


@dataclass
class HarWalkResult:
    """What ``har_walk`` measured."""

    distance_m: float
    time_s: float
    fell: bool
    events: List[LabelEvent]
    """Every window the HAR model classified, in order."""
    label_accuracy: float
    """Fraction of the classified windows whose predicted activity is the true one (as env activities)."""
    told_correct_fraction: float
    """Fraction of the steps during which the policy was told the true activity."""
    frames: int
    """Frames written to the GIF (0 without one)."""

    def summary(self) -> str:
        end = "fell" if self.fell else "did not fall"
        right = f"{self.label_accuracy:.0%} right" if self.events else "none complete yet"
        return (f"{self.time_s:.1f} s, {self.distance_m:+.2f} m, {end}; {len(self.events)} windows classified, "
                f"{right}; the policy was told the true activity "
                f"{self.told_correct_fraction:.0%} of the time")


def har_walk_config(policy: Any, seconds: float, compared: Any = None) -> Any:
    """The env ``har_walk`` walks ``policy`` in: its own, for evaluation; with ``compared`` (an
    ``exo2d.compare.CompareConfig``), the one ``exo2d compare``'s course gives it: that config's stairs, slope and
    terrain lead, the policy's own gait modes."""
    if compared is None:
        return policy.env_config.for_evaluation()
    from .compare import _evaluation_config, policy_controller

    controller = policy_controller("policy", policy)
    return _evaluation_config(controller.env_values, "walk", controller.told, seconds, compared)


def har_walk(policy: Any, recording: Any, har_model: Any = None, labels: str = "har", gif: Any = None,
             seed: int = 0, seconds: Optional[float] = None, frame_every: int = 2, stream: Any = None,
             compared: Any = None) -> HarWalkResult:
    """Walk ``policy`` (a ``TrainedPolicy`` made with activities) through ``recording``'s schedule with HAR in the loop.

    ``stream`` (an ``exo2d.har_stream.StreamConfig``) streams the labels as in
    ``HARInTheLoop``. With ``gif``, draws every ``frame_every``-th step (terrain,
    walker, true and told activity) and writes the GIF there. The ground is the
    policy's own training terrain, or with ``compared`` the comparison's
    (``har_walk_config``): ``exo2d compare``'s course is then this walk through
    its schedule.
    """
    from .env import Exo2DEnv

    length = seconds if seconds is not None else float(recording.times[-1] - recording.times[0])
    render_mode = "rgb_array" if gif is not None else None
    length = max(length, 1.0 / 30.0)
    env = HARInTheLoop(Exo2DEnv(render_mode=render_mode, config=har_walk_config(policy, length, compared),
                                max_episode_seconds=length),
                       recording, har_model, labels=labels, stream=stream)
    from .rollout import run_episode

    try:
        episode = run_episode(env, policy, seed=seed, render=gif is not None, frame_every=frame_every)
    finally:
        env.close()
    if gif is not None:
        from .render import save_gif

        save_gif(episode.frames, gif, fps=env.unwrapped.metadata["render_fps"] / frame_every)
    infos = episode.infos
    info = infos[-1]
    told_right = sum(i["told_activity"] == i["true_activity"] for i in infos)
    events = env.events
    right = [activity_of_label(e.predicted) == activity_of_label(e.true) for e in events]
    return HarWalkResult(float(info["distance"]), float(info["time"]), bool(info["fell"]), list(events),
                         float(np.mean(right)) if right else float("nan"), told_right / len(infos), len(episode.frames))
