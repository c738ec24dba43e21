"""The HAR paper's comparison (Tables 3-4): a PD baseline, RL without HAR labels, RL with HAR labels, per activity.

Every controller walks ``episodes`` episodes of ``seconds`` on each activity's
terrain, starting at rest, with only falls ending an episode (no speed line, no
flight limit: those are training devices). Measured per episode, from the env's
``info`` (``exo2d.har_reward``): speed (distance / time), the metabolic proxy
(mean actuator power per kg, J/kg each second), the ZMP stability margin
(mean over the steps with a foot down, cm) and whether it fell.

- ``pd``: ``exo2d.baseline.PDWalker``, whose stair mode (``PDConfig.modes``) the HAR label
  selects, as har-rl is told it (its feedback is the same on every terrain);
- ``rl``: a policy trained on the terrains without the activity (default: the bundled
  ``stairs-blind``, distilled from the same experts as ``stairs`` but not told the label);
- ``har-rl``: a policy trained with the activity one-hot (default: the bundled ``stairs``),
  told what a HAR model recognises in a synthetic IMU recording of the activity,
  streamed in step with the walk (``exo2d.har_loop``): by default the shipped
  ``svm-stream`` model's 0.64 s window classified every 0.2 s (``hop_s``), and until
  the first window is complete it is told "walk". With ``hop_s=None``, one label per
  window step of the shipped ``svm`` (2.56 s windows), as the paper. The HAR data have
  no slope class, so on the slope it is told the true activity.

Adaptation time (paper 3.3): each controller walks ``adaptation_schedule`` (flat
walking, then stairs up); it is the time from the change until the 1 s moving
means of speed and stability margin enter, and stay in, a band around their
means over the last 3 s (``settle_speed_mps``, ``settle_stability_cm``). An
episode that stays up but never settles counts as settling when that last 3 s
window begins, and the controller's time is then a lower bound
(``adaptation_entry``).

The transition course (``course``: walk -> stairs up -> a landing -> stairs
down -> walk, a wearer's errand in one episode) is one episode per seed of it,
the ground following the true activity and the label streamed from the IMU as
on the rows; it counts the falls, and in which section each came (``run_course``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Annotated, Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .activity import HAR_LABEL_TO_ACTIVITY, ActivityConfig
from .checks import Count, Number, Positive, validate
from .errors import Exo2DError
from .gait import gait_stats, symmetry_measures
from .imu import TRANSITION_SCHEDULE

if TYPE_CHECKING:  # pragma: no cover
    from .env import EnvConfig
    from .har_stream import StreamConfig

GAIT_KEYS = ("step_length_symmetry_pct", "step_time_symmetry_pct", "double_support_fraction", "flight_fraction",
             "step_through")
"""The gait-lab measures (``exo2d.gait``) each row of the comparison carries."""

CONTROLLERS = ("pd", "rl", "har-rl")
"""The three controllers of the comparison."""
COMPARE_ACTIVITIES = ("walk", "stairs_up", "stairs_down", "slope", "slope_down")
"""The rows of the comparison (the HAR paper's 3.2): level ground, stairs up and down, a slope up and down."""
ENV_ACTIVITY = {"slope_down": "slope"}
"""The env activity of a comparison row that has none of its own (downhill is the slope activity, inclined down)."""
HAR_LABEL = {activity: label for label, activity in HAR_LABEL_TO_ACTIVITY.items() if activity != "stand"}
"""The HAR data's label for each activity it has."""


@dataclass(frozen=True)
class CompareConfig:
    """How the comparison is run."""

    episodes: Count = 3
    """Episodes per controller and activity."""
    seconds: Annotated[float, Number(gt=0, le=3600)] = 10.0
    """Length of each episode (s)."""
    seed: Annotated[int, Number(whole=True, ge=0)] = 1000
    """Env seed of the first episode (episode k uses seed + k), and of the IMU recordings."""
    stair_rise_m: Annotated[float, Number(gt=0, le=0.3, unit="m")] = 0.15
    """Rise of each stair (m): a building's stairs are 15-18 cm (the bundled policies trained on 1-5 cm)."""
    stair_run_m: Annotated[float, Number(gt=0, le=1.0, unit="m")] = 0.30
    """Tread of each stair (m): 28-30 cm in a building."""
    slope_deg: Annotated[float, Number(gt=0, lt=45)] = 10.0
    """Incline of the slopes, walked up and down (degrees)."""
    adaptation_schedule: Tuple[Tuple[str, float], ...] = (("walking", 8.0), ("stairs_up", 12.0))
    """(HAR label, seconds) of the adaptation test."""
    terrain_lead_m: Annotated[float, Number(ge=0, le=10, unit="m")] = ActivityConfig.terrain_lead_m
    """How far ahead of the front ankle a change of activity lays its stairs or slope, in the adaptation test and
    the course (m). At the default, a walker at 2 m/s is on the first stair about 0.15 s after the change, before
    a streamed label (about 0.4 s) can tell it; further ahead, the label comes before the stairs do."""
    course: Tuple[Tuple[str, float], ...] = TRANSITION_SCHEDULE
    """(HAR label, seconds) of the transition course, one episode: walk, stairs up, a landing, stairs down, walk.
    The ground follows the true activity; each controller is told what it is told on the rows."""
    settle_window_s: Positive = 1.0
    """Moving-mean window of the settling test (s)."""
    settle_speed_mps: Positive = 0.1
    """Band around the final speed that counts as settled (m/s)."""
    settle_stability_cm: Positive = 1.0
    """Band around the final stability margin that counts as settled (cm)."""
    final_s: Positive = 3.0
    """The final level is the mean over the last this many seconds (s)."""
    hop_s: Annotated[Optional[float], Number(gt=0, le=10, optional=True, unit="s")] = 0.2
    """Stream the HAR label: classify the latest window every this many seconds, the majority of the last ``votes``
    (``exo2d.har_stream``; the shipped ``svm-stream`` model's 32-sample window then tells a change in about
    0.5 s); None: one label per window step, as the HAR paper (1.28 s apart with its 128-sample windows)."""
    votes: Annotated[int, Number(whole=True, ge=1, le=100)] = 3
    """With ``hop_s``: the label told is the majority of the last this many."""

    def __post_init__(self) -> None:
        _check_schedule("adaptation_schedule", self.adaptation_schedule, least=2)  # it needs a change
        _check_schedule("course", self.course, least=1)
        validate(self, says={**{name: name for name in ("episodes", "seconds", "seed")},
                             "stair_rise_m": "the stair rise "
                                             "(--stair-rise)", "stair_run_m": "the stair tread (--stair-run)",
                             "slope_deg": "the slope (--slope)", "hop_s": "the hop (--hop)",
                             "votes": "the votes (--votes)", "terrain_lead_m": "the terrain lead (--terrain-lead)"})

    @property
    def stream(self) -> Optional["StreamConfig"]:
        """The ``StreamConfig`` of ``hop_s`` and ``votes``; None without streaming."""
        if self.hop_s is None:
            return None
        from .har_stream import StreamConfig

        return StreamConfig(hop_s=self.hop_s, votes=self.votes)


def _check_schedule(name: str, schedule: Tuple[Tuple[str, float], ...], least: int) -> None:
    """A schedule is at least ``least`` (HAR label, seconds) pairs of labels the walker has ground for."""
    if len(schedule) < least:
        raise Exo2DError(f"CompareConfig.{name} must list at least {least} (HAR label, seconds) pair"
                         f"{'s' if least > 1 else ''}, got {schedule!r}")
    for k, pair in enumerate(schedule):
        if len(pair) != 2 or pair[0] not in HAR_LABEL.values() or not (isinstance(pair[1], (int, float))
                                                                      and 0 < pair[1] <= 3600):
            raise Exo2DError(f"CompareConfig.{name}[{k}] must be (HAR label, seconds) with a label of "
                             f"{', '.join(HAR_LABEL.values())} and 0 < seconds <= 3600, got {pair!r}")


@dataclass
class Controller:
    """A policy and the env it runs in."""

    name: str
    policy: Callable[[np.ndarray], np.ndarray]
    env_values: Dict[str, Any]
    """``EnvConfig`` values (as in a preset) of the env it runs in."""
    told: bool
    """Whether the observation carries the activity one-hot."""
    labelled: Optional[bool] = None
    """Whether the HAR label reaches it at all (the one-hot, or a mode it selects); None: as ``told``."""

    def __post_init__(self) -> None:
        if self.labelled is None:
            self.labelled = self.told


def _evaluation_config(values: Dict[str, Any], activity: str, told: bool, seconds: float,
                       config: CompareConfig = CompareConfig()) -> "EnvConfig":
    """The env a controller is compared in: its own settings for evaluation (``EnvConfig.for_evaluation``), one
    activity (a comparison row) on the comparison's stairs or slope, effort measured."""
    from .presets import env_config_from_dict

    terrain = values.get("terrain", {})
    terrain = dataclasses.asdict(terrain) if dataclasses.is_dataclass(terrain) else dict(terrain)
    terrain.update(step_rise_m=config.stair_rise_m, step_run_m=config.stair_run_m,
                   slope_deg=-config.slope_deg if activity == "slope_down" else config.slope_deg)
    # The controller's gait modes (ActivityConfig.gaits) and ankle stops (ankle_ranges) go with it, how fast a
    # new mode blends in, and the activities it was trained to be told (choices: a HAR label of another leaves it
    # told what it was, exo2d.har_loop.HARInTheLoop's modes).
    own = values.get("activity", {})
    own = dataclasses.asdict(own) if isinstance(own, ActivityConfig) else dict(own)
    modes = tuple(own.get("gaits", ()))
    ankles = tuple(own.get("ankle_ranges", ()))
    blend = own.get("mode_blend_s", ActivityConfig.mode_blend_s)
    env = env_config_from_dict({**values, "terrain": terrain, "measure_effort": True, "max_episode_seconds": seconds,
                                "activity": ActivityConfig(activity=ENV_ACTIVITY.get(activity, activity),
                                                           choices=tuple(own.get("choices", ActivityConfig.choices)),
                                                           in_observation=told, gaits=modes,
                                                           ankle_ranges=ankles, mode_blend_s=blend,
                                                           terrain_lead_m=config.terrain_lead_m)})
    return env.for_evaluation()


def row_config(policy: Any, activity: str, seconds: float = 10.0, config: CompareConfig = CompareConfig()) -> "EnvConfig":
    """The env a trained ``policy`` (``exo2d.policies.load_policy``) meets on one row of the comparison: its own
    settings and gait modes, on the comparison's stairs or slope, told the activity if it was trained told it.
    What ``exo2d render --on`` draws."""
    if activity not in COMPARE_ACTIVITIES:
        raise Exo2DError(f"unknown comparison row {activity!r}: expected one of {', '.join(COMPARE_ACTIVITIES)}")
    controller = policy_controller("policy", policy)
    return _evaluation_config(controller.env_values, activity, controller.told, seconds, config)


def load_controllers(rl_model: str = "stairs-blind", har_rl_model: str = "stairs") -> List[Controller]:
    """The PD baseline and the two trained policies (names of bundled policies, or training folders)."""
    from .baseline import PDConfig, PDWalker, pd_env_options
    from .env import observation_names
    from .policies import load_policy

    pd_values = pd_env_options()
    names = observation_names(_evaluation_config(pd_values, "walk", False, 10.0))  # the same on every row
    controllers = [Controller("pd", PDWalker(names, 30.0, PDConfig()), pd_values, told=False, labelled=True)]
    for name, model, told in (("rl", rl_model, False), ("har-rl", har_rl_model, True)):
        policy = load_policy(model)
        if policy.env_config.activity.one_hot != told:
            want = "with" if told else "without"
            raise Exo2DError(f"{model}: the '{name}' controller needs a policy trained {want} the "
                             "activity in its observation")
        controllers.append(policy_controller(name, policy))
    return controllers


def policy_controller(name: str, policy: Any) -> Controller:
    """A trained policy as a controller: its own env settings, gait modes and ankle stops; the activity is the
    comparison's."""
    from .presets import env_config_to_dict

    values = env_config_to_dict(policy.env_config)
    values["activity"] = {name: values["activity"][name] for name in ("gaits", "ankle_ranges", "mode_blend_s")}
    return Controller(name, policy, values, told=policy.env_config.activity.one_hot)


def _run(controller: Controller, activity: str, seconds: float, seed: int, config: CompareConfig, recording=None,
         har_model=None, labels: str = "none") -> Tuple[List[Dict[str, Any]], list]:
    """One episode: the infos of every step, and the HAR windows classified (``LabelEvent``s)."""
    from .env import Exo2DEnv
    from .har_loop import HARInTheLoop
    from .rollout import run_episode

    env: Any = Exo2DEnv(config=_evaluation_config(controller.env_values, activity, controller.told, seconds, config))
    if recording is not None:
        env = HARInTheLoop(env, recording, har_model, labels=labels, stream=config.stream)
    episode = run_episode(env, controller.policy, seed=seed)
    return episode.infos, list(getattr(env, "events", []))


def row_recording(activity: str, episode: int, config: CompareConfig, har_model: Any) -> Any:
    """The IMU recording episode ``episode`` of a comparison row streams to the HAR model: the row's activity for
    the episode and at least one whole window more, by the episode's own subject and seed."""
    from .imu import schedule_recording

    length = max(config.seconds, har_model.windows.seconds) + 1.0  # at least one window
    return schedule_recording(((HAR_LABEL[activity], length),), subject=7 + episode, seed=config.seed + episode)


def _episode_metrics(infos: Sequence[Dict[str, Any]]) -> Dict[str, float]:
    last = infos[-1]
    down = [i["stability_cm"] for i in infos if np.any(np.asarray(i["foot_contacts"]) > 0)]
    return {
        "speed_mps": last["distance"] / last["time"],
        "metabolic_j_per_kg": float(np.mean([i["metabolic_w_per_kg"] for i in infos])),
        "stability_cm": float(np.mean(down)) if down else math.nan,
        "fell": bool(last["fell"] or last["physics_blowup"]),
        "distance_m": float(last["distance"]),
        "time_s": float(last["time"]),
    }


def settle_time(times: np.ndarray, speed: np.ndarray, stability: np.ndarray, change_s: float,
                config: CompareConfig = CompareConfig(), dt: float = 1.0 / 30.0) -> float:
    """Seconds from ``change_s`` until the moving means of speed and stability stay within their bands.

    NaN ("never") when they do not settle before the final ``final_s`` seconds
    the bands are centred on begin (settling into them is no news).
    """
    n = max(1, int(round(config.settle_window_s / dt)))
    kernel = np.ones(n) / n
    mean_speed = np.convolve(speed, kernel, mode="valid")
    mean_stability = np.convolve(stability, kernel, mode="valid")
    ends = times[n - 1:]
    final = times >= times[-1] - config.final_s
    inside = ((np.abs(mean_speed - speed[final].mean()) <= config.settle_speed_mps)
              & (np.abs(mean_stability - stability[final].mean()) <= config.settle_stability_cm))
    after = ends >= change_s
    if not inside[after].any():
        return math.nan
    outside = np.flatnonzero(after & ~inside)
    if len(outside) == 0:
        return 0.0
    if outside[-1] + 1 >= len(ends) or ends[outside[-1] + 1] > times[-1] - config.final_s:
        return math.nan
    return float(ends[outside[-1] + 1] - change_s)


def adaptation_entry(controller: str, settle_times: Sequence[float], falls: int, delays: Sequence[float], episodes: int,
                     latest_s: float) -> Dict[str, Any]:
    """One controller's adaptation: the mean and spread of its episodes' settling times (``settle_time``).

    ``settle_times`` has one entry per episode that did not fall (NaN: never settled). Such an
    episode counts as settling at ``latest_s``, when the final level's window begins (the latest
    it could) and ``lower_bound`` says so: a controller that stays up always has a time, and only
    one that fell in every episode has none.
    """
    times = [v if math.isfinite(v) else latest_s for v in settle_times]
    return {
        "controller": controller,
        "adaptation_s": float(np.mean(times)) if times else math.nan,
        "adaptation_std_s": float(np.std(times)) if times else math.nan,
        "lower_bound": any(not math.isfinite(v) for v in settle_times),
        "settled": sum(math.isfinite(v) for v in settle_times),
        "episodes": episodes,
        "fell": falls,
        "label_delay_s": float(np.mean(delays)) if delays else math.nan,
    }


def default_har_model(config: CompareConfig = CompareConfig()) -> str:
    """The shipped HAR model a comparison uses unless given one: ``svm-stream`` when it streams, else ``svm``."""
    return "svm-stream" if config.stream is not None else "svm"


def _har_model_or_bundled(har_model: Any, config: CompareConfig = CompareConfig()) -> Any:
    """``har_model``, or the shipped SVM ``default_har_model`` names when it is None."""
    if har_model is not None:
        return har_model
    from .har import HARModel
    from .policies import bundled_har_model

    return HARModel.load(bundled_har_model(default_har_model(config)))


def compare(controllers: Optional[List[Controller]] = None, config: CompareConfig = CompareConfig(),
            har_model: Any = None, activities: Sequence[str] = COMPARE_ACTIVITIES,
            progress: Optional[Callable[[str], None]] = None) -> Dict[str, Any]:
    """Run the comparison; returns ``{"rows": [...], "adaptation": [...], "config": {...}}``."""
    from .imu import schedule_recording

    controllers = controllers if controllers is not None else load_controllers()
    har_model = _har_model_or_bundled(har_model, config)
    adaptation: Dict[str, Dict[str, Any]] = {}
    change_s = config.adaptation_schedule[0][1]
    schedule_s = sum(s for _, s in config.adaptation_schedule)
    new_activity = config.adaptation_schedule[1][0]
    for controller in controllers:
        values, delays, falls = [], [], 0
        for k in range(config.episodes):
            recording = schedule_recording(config.adaptation_schedule, subject=7 + k, seed=config.seed + k)
            infos, events = _run(controller, "walk", schedule_s, config.seed + k, config, recording, har_model,
                                 labels="har" if controller.labelled else "none")
            told = [e.time_s for e in events if e.time_s >= change_s and e.predicted == new_activity]
            if told:
                delays.append(told[0] - change_s)
            if infos[-1]["fell"] or infos[-1]["physics_blowup"]:
                falls += 1
                continue
            times = np.array([i["time"] for i in infos])
            speed = np.array([i["v_forward_mps"] for i in infos])
            stability = np.array([i["stability_cm"] for i in infos])
            values.append(settle_time(times, speed, stability, change_s, config))
        adaptation[controller.name] = adaptation_entry(controller.name, values, falls, delays, config.episodes,
                                                       latest_s=schedule_s - config.final_s - change_s)
        if progress:
            progress(f"{controller.name}: adaptation {adaptation[controller.name]['adaptation_s']:.2f} s")
    course = {controller.name: run_course(controller, config, har_model) for controller in controllers}
    if progress:
        for entry in course.values():
            progress(f"{entry['controller']}: course falls {entry['fell']}/{entry['episodes']}")
    rows = []
    for controller in controllers:
        for activity in activities:
            episodes, gaits = [], []
            for k in range(config.episodes):
                recording, labels = None, "none"
                if controller.labelled:
                    if activity in HAR_LABEL:
                        recording = row_recording(activity, k, config, har_model)
                        labels = "har"
                infos, _ = _run(controller, activity, config.seconds, config.seed + k, config, recording, har_model,
                                labels)
                episodes.append(_episode_metrics(infos))
                gaits.append(gait_stats(infos, [0.0] * len(infos), episodes[-1]["fell"]))
            row: Dict[str, Any] = {"controller": controller.name, "activity": activity}
            for key in ("speed_mps", "metabolic_j_per_kg", "stability_cm"):
                data = np.array([e[key] for e in episodes], dtype=float)
                row[key] = float(np.nanmean(data)) if np.isfinite(data).any() else math.nan
                row[f"{key}_std"] = float(np.nanstd(data)) if np.isfinite(data).any() else math.nan
            row["fall_rate"] = float(np.mean([e["fell"] for e in episodes]))
            row["fall_rate_ci"] = list(fall_interval(sum(e["fell"] for e in episodes), config.episodes))
            symmetry = symmetry_measures(gaits)
            row.update({key: symmetry[key] for key in GAIT_KEYS})
            row["adaptation_s"] = adaptation[controller.name]["adaptation_s"]
            row["episodes"] = config.episodes
            rows.append(row)
            if progress:
                progress(f"{controller.name:6s} {activity:11s} {row['speed_mps']:5.2f} m/s  "
                         f"{row['metabolic_j_per_kg']:5.2f} J/kg/s  {row['stability_cm']:5.2f} cm  "
                         f"falls {row['fall_rate']:.0%}")
    return {"rows": rows, "adaptation": list(adaptation.values()), "course": list(course.values()),
            "config": asdict(config)}


def run_course(controller: Controller, config: CompareConfig = CompareConfig(), har_model: Any = None
               ) -> Dict[str, Any]:
    """The transition course (``CompareConfig.course``) for ``config.episodes`` episodes of one controller.

    Returns ``fell`` (episodes that fell) and ``fall_rate``, ``falls_by_section``
    (per course section, the falls in it: the section is the true activity's,
    by time), ``finished`` (episodes that reached the end of the schedule), and
    the mean and spread of the distance walked (``distance_m``, ``distance_std_m``).
    """
    from .imu import schedule_recording

    # Only a labelled controller is told the HAR label: for the others no window needs classifying.
    har_model = _har_model_or_bundled(har_model, config) if controller.labelled else None
    ends = np.cumsum([seconds for _, seconds in config.course])
    falls_by_section = [0] * len(config.course)
    distances, fell = [], 0
    for k in range(config.episodes):
        recording = schedule_recording(config.course, subject=7 + k, seed=config.seed + k)
        infos, _ = _run(controller, "walk", float(ends[-1]), config.seed + k, config, recording, har_model,
                        labels="har" if controller.labelled else "none")
        last = infos[-1]
        distances.append(float(last["distance"]))
        if last["fell"] or last["physics_blowup"]:
            fell += 1
            falls_by_section[min(int(np.searchsorted(ends, last["time"], side="left")), len(ends) - 1)] += 1
    return {
        "controller": controller.name,
        "episodes": config.episodes,
        "fell": fell,
        "fall_rate": fell / config.episodes,
        "falls_by_section": falls_by_section,
        "finished": config.episodes - fell,
        "distance_m": float(np.mean(distances)),
        "distance_std_m": float(np.std(distances)),
    }


def fall_interval(falls: int, episodes: int, confidence: float = 0.95) -> Tuple[float, float]:
    """The Wilson score interval of a fall rate of ``falls`` in ``episodes`` (SciPy's ``binomtest``): where the
    true rate lies with ``confidence``. 3 falls in 30 episodes: 3-26 %, so 30 episodes tell 10 % from 30 %, not
    from 15 %."""
    from scipy.stats import binomtest

    interval = binomtest(int(falls), int(episodes)).proportion_ci(confidence, method="wilson")
    return float(interval.low), float(interval.high)


def _falls(row: Dict[str, Any]) -> str:
    """A row's fall rate, with its 95 % interval where the row has one (e.g. ``10% (3-26)``)."""
    if "fall_rate_ci" not in row:
        return f"{row['fall_rate']:.0%}"
    low, high = row["fall_rate_ci"]
    return f"{row['fall_rate']:.0%} ({100 * low:.0f}-{100 * high:.0f})"


def _cell(mean: float, std: float, digits: int = 2) -> str:
    if not math.isfinite(mean):
        return "-"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _percent(value: Optional[float]) -> str:
    return "-" if value is None else f"{value:.0f}"


def markdown_tables(result: Dict[str, Any]) -> str:
    """The comparison as Markdown: per-activity metrics (paper Tables 3-4) and adaptation times (3.3)."""
    lines = ["| activity | controller | speed (m/s) | metabolic proxy (J/kg/s) | stability (cm) | falls (95 % interval) "
             "| step length SI (%) | step-through |",
             "|---|---|---|---|---|---|---|---|"]
    for row in sorted(result["rows"], key=lambda r: (COMPARE_ACTIVITIES.index(r["activity"]),
                                                     CONTROLLERS.index(r["controller"]))):
        lines.append(f"| {row['activity']} | {row['controller']} | {_cell(row['speed_mps'], row['speed_mps_std'])} | "
                     f"{_cell(row['metabolic_j_per_kg'], row['metabolic_j_per_kg_std'])} | "
                     f"{_cell(row['stability_cm'], row['stability_cm_std'])} | {_falls(row)} | "
                     f"{_percent(row.get('step_length_symmetry_pct'))} | {'yes' if row.get('step_through') else 'no'} "
                     "|")
    change = " then ".join(f"{label} {seconds:g} s" for label, seconds in result["config"]["adaptation_schedule"])
    lead = result["config"].get("terrain_lead_m", ActivityConfig.terrain_lead_m)
    lines += ["", f"Adaptation ({change}; the stairs laid {lead:g} m ahead of the front foot at the change):", "",
              "| controller | adaptation time (s) | settled | fell | HAR label "
              "after the change (s) |", "|---|---|---|---|---|"]
    for a in result["adaptation"]:
        delay = f"{a['label_delay_s']:.2f}" if math.isfinite(a["label_delay_s"]) else "-"
        at_least = ">= " if a.get("lower_bound") and math.isfinite(a["adaptation_s"]) else ""
        lines.append(f"| {a['controller']} | {at_least}{_cell(a['adaptation_s'], a['adaptation_std_s'])} | "
                     f"{a['settled']}/{a['episodes']} | {a['fell']}/{a['episodes']} | {delay} |")
    if "course" in result:
        sections = [f"{label} {seconds:g} s" for label, seconds in result["config"]["course"]]
        lines += ["", f"Transition course ({', '.join(sections)}; one episode each):", "",
                  "| controller | falls | falls per section | distance (m) |", "|---|---|---|---|"]
        for entry in result["course"]:
            lines.append(f"| {entry['controller']} | {entry['fell']}/{entry['episodes']} | "
                         f"{' / '.join(str(n) for n in entry['falls_by_section'])} | "
                         f"{_cell(entry['distance_m'], entry['distance_std_m'], 1)} |")
    c = result["config"]
    lines += ["", f"{c['episodes']} episodes of {c['seconds']:g} s per cell (env seeds "
                  f"{c['seed']}-{c['seed'] + c['episodes'] - 1}); "
              "mean ± standard deviation over episodes; step length SI: the symmetry index of the left and right "
              "step lengths (0 % symmetric, 200 % a step-to gait), footfalls pooled over the episodes; falls: the share of "
              "episodes that fell, and the Wilson interval that holds the true rate with 95 % confidence."]
    if c.get("hop_s"):
        lines[-1] += (f" The HAR label streamed: the latest window classified every {c['hop_s']:g} s, the majority "
                      f"of the last {c['votes']} told.")
    if "models" in result:  # what `exo2d compare` loaded: names of bundled models, or files
        m = result["models"]
        lines[-1] += f" Policies: rl `{m['rl']}`, har-rl `{m['har-rl']}`; HAR model `{m['har']}`."
    return "\n".join(lines)
