"""Activities the walker can be asked to do, the ground each one needs, and the reward emphasis of each.

The HAR paper (2.2, 3.2) passes the recognised activity "as additional input to
the RL state space" and adjusts the reward by it ("stability emphasis for
climbing stairs, speed emphasis for normal walking"). Here an activity picks:

- the terrain (``TERRAIN_OF``): walking and standing on level ground, stairs
  up, stairs down, a 5 degree slope;
- an ``Emphasis``: how much speed and how much stability the reward asks for.

Sitting down and standing up (the HAR data's chair activities) map to
"stand": the 2D biped has no chair, so the task is to keep balance with no
progress expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Annotated, Any, Dict, Optional, Tuple

from .checks import Interval, Names, NonNegative, Number, OneOf, Switch, validate
from .errors import Exo2DError
from .shaping import GaitConfig

ACTIVITIES = ("walk", "stairs_up", "stairs_down", "slope", "stand")
"""The env's activities, in the order of the observation's one-hot."""

TERRAIN_OF: Dict[str, str] = {
    "walk": "flat",
    "stairs_up": "stairs_up",
    "stairs_down": "stairs_down",
    "slope": "slope",
    "stand": "flat",
}
"""The terrain kind (``exo2d.terrain.TERRAIN_KINDS``) each activity is done on."""

HAR_LABEL_TO_ACTIVITY: Dict[str, str] = {
    "walking": "walk",
    "stairs_up": "stairs_up",
    "stairs_down": "stairs_down",
    "sitting_down": "stand",
    "standing_up": "stand",
}
"""The HAR classifier's labels (``exo2d.har.ACTIVITIES``) as env activities."""


def activity_of_label(label: str) -> str:
    """The env activity of a HAR label (env activity names are accepted as they are)."""
    if label in ACTIVITIES:
        return label
    try:
        return HAR_LABEL_TO_ACTIVITY[label]
    except KeyError:
        known = sorted(set(ACTIVITIES) | set(HAR_LABEL_TO_ACTIVITY))
        raise Exo2DError(f"unknown activity {label!r}: expected one of {', '.join(known)}") from None


@dataclass(frozen=True)
class Emphasis:
    """What the reward asks for in one activity."""

    speed: NonNegative = 1.0
    """Multiplies every forward-speed reward term, and the speed below which the episode ends (min_speed_mps)."""
    stability: NonNegative = 1.0
    """Multiplies the stability term of the HAR reward (w3 * S_stability)."""
    speed_cap_mps: Annotated[Optional[float], Number(gt=0, le=10, optional=True, unit="m/s")] = None
    """Forward speed above this earns no more reward, in R_forward and in the HAR reward's w1 * v (m/s); None: no cap."""
    over_cap_cost: NonNegative = 0.0
    """Each m/s above ``speed_cap_mps`` costs this many times what a m/s below it earns, in the same terms (1: they
    peak at the cap, so going faster than it is as bad as going slower); 0: it only earns no more."""

    def __post_init__(self) -> None:
        validate(self)
        if self.over_cap_cost > 0 and self.speed_cap_mps is None:
            raise Exo2DError(f"Emphasis.over_cap_cost ({self.over_cap_cost!r}) is a cost of speed above "
                             "speed_cap_mps: set that cap too")


def _default_emphasis() -> Tuple[Tuple[str, Emphasis], ...]:
    return (
        ("walk", Emphasis(speed=1.0, stability=0.5)),
        ("stairs_up", Emphasis(speed=0.6, stability=1.0)),
        ("stairs_down", Emphasis(speed=0.6, stability=1.0)),
        ("slope", Emphasis(speed=0.8, stability=0.75)),
        ("stand", Emphasis(speed=0.0, stability=1.0)),
    )


@dataclass(frozen=True)
class ActivityConfig:
    """Which activity an episode asks for, whether the policy is told, and the reward emphasis of each.

    ``activity`` None (the default) leaves the env as the case report has it:
    flat ground, no activity in the observation. A name from ``ACTIVITIES``
    fixes it; "random" draws one at reset and a new one every ``period_s``
    from ``choices`` (for training policies that adapt to changes).
    """

    activity: Annotated[Optional[str], OneOf(ACTIVITIES + ("random",), optional=True)] = None
    """None, one of ``ACTIVITIES``, or "random"."""
    in_observation: Switch = True
    """Append the activity as a one-hot to the observation (the HAR paper's "HAR labels as input")."""
    choices: Annotated[Tuple[str, ...], Names(ACTIVITIES, nonempty=True)] = ("walk", "stairs_up", "stairs_down",
                                                                             "slope")
    """Activities "random" draws from."""
    period_s: NonNegative = 6.0
    """With "random": seconds between activity changes (0: one activity per episode)."""
    walk_first_s: Annotated[Tuple[float, float], Interval(closed=True, within=(0.0, 60.0))] = (0.0, 0.0)
    """With "random": each episode starts walking (told so) for a time drawn from this range, then the activity
    drawn from ``choices`` begins as a change does (its ground laid ``terrain_lead_m`` ahead; told late with
    ``change_label_delay_s``), the next one ``period_s`` later (0: none): the adaptation test's walk, then its
    change. (0, 0): the episode starts in its drawn activity."""
    walk_first_share: Annotated[float, Number(ge=0, le=1)] = 1.0
    """With ``walk_first_s``: the fraction of episodes walked first (each reset draws); the others start in their drawn
    activity as without it."""
    change_label_delay_s: Annotated[Tuple[float, float], Interval(closed=True, within=(0.0, 10.0))] = (0.0, 0.0)
    """With "random" and ``period_s``: each change is told this late (s, drawn per change), as a streamed HAR label
    arrives after the change: the ground and the true activity change at once, the label (and its mode) after;
    (0, 0): told at once."""
    terrain_lead_m: NonNegative = 0.3
    """A change to stairs or a slope lays its ground this far ahead of the front ankle (m)."""
    level_lead_m: NonNegative = 0.0
    """A change to level ground (walk, stand) lays it this far ahead of the front ankle (m); 0: from the front foot
    on, so a walker told "walk" at the top of a climb is on the landing, as the person whose IMU says so is."""
    emphasis: Tuple[Tuple[str, Emphasis], ...] = field(default_factory=_default_emphasis)
    """(activity, Emphasis) pairs: stability for stairs, speed for walking (HAR paper 2.2)."""
    gaits: Tuple[Tuple[str, Tuple[Tuple[str, float], ...]], ...] = ()
    """The reference gait each activity label selects, as an exoskeleton's modes do: (activity, ((GaitConfig
    field, value), ...)) pairs on top of the env's gait; an activity not named keeps the walking reference.
    The label picks it (what the controller is told), not the true activity: a wrong label, a wrong mode."""
    ankle_ranges: Tuple[Tuple[str, Tuple[float, float]], ...] = ()
    """The ankle's stops each activity label selects, as an exoskeleton's mode may set its joint stops: (activity,
    (plantarflexion, dorsiflexion) degrees) pairs, e.g. ``(("stairs_down", (-50, 30)),)``; an activity not named
    keeps the body's ``BodyConfig.ankle_range_deg``. The label picks them, as it picks ``gaits``. A stop that
    narrows waits for the ankle to come back inside it, so a change of label never pushes the joint."""
    first_label_s: NonNegative = 0.0
    """Each episode starts told "walk" for this long (s), then the activity, as a HAR label arrives only when its
    first window is complete (0.64 s with 32 samples at 50 Hz); 0: told at once. A ``reset`` told a label, or an
    IMU schedule, says for itself."""
    mode_blend_s: NonNegative = 1.0
    """Seconds over which a newly selected mode's reference replaces the one in use (0: at once)."""
    run_up_policy: Optional[str] = None
    """Training: a walking policy (a bundled name or a training folder) that walks each episode in on flat ground
    for ``run_up_s``, told "walk", before the episode's activity begins and the policy in training takes over, so
    that it meets its terrain at walking speed (``exo2d.run_up.RunUp``); None: episodes start at rest."""
    run_up_s: Annotated[Tuple[float, float], Interval(closed=True, within=(0.1, 60.0))] = (1.5, 4.0)
    """(low, high) seconds of the run-up, drawn each episode."""
    run_up_share: Annotated[float, Number(ge=0, le=1)] = 1.0
    """The fraction of training episodes walked in (each reset draws); the others start at rest."""
    run_up_label_delay_s: Annotated[Tuple[float, float], Interval(closed=True, within=(0.0, 10.0))] = (0.0, 0.0)
    """(low, high) seconds, drawn each episode, for which the policy is still told "walk" after the activity begins
    (the HAR label's delay; its mode stays walking's too); (0, 0): told at once."""
    run_up_legs: Tuple[Tuple[str, str, Tuple[float, float]], ...] = ()
    """Training: more of the way after the walking run-up, before the handover: (activity, policy, (low, high)
    seconds) legs, each walked by its policy on its activity's ground, told that activity; e.g. ``(("stairs_up",
    CLIMBER, (3, 6)),)`` with the episode's activity "walk" starts it on the landing after a climb."""
    run_up_walk_on_s: Annotated[Tuple[float, float], Interval(closed=True, within=(0.0, 10.0))] = (0.0, 0.0)
    """(low, high) seconds, drawn each episode, for which the run-up's last walker goes on into the activity's ground,
    still told "walk" (or the last leg's activity), before the policy in training takes over: a late label spent by
    the walk, as a controller that follows the label spends it; (0, 0): the handover at the change."""

    def __post_init__(self) -> None:
        validate(self)
        gait_fields = {f.name for f in fields(GaitConfig)} - {"clock_hz"}
        gaits = []
        for entry in self.gaits:
            try:
                activity, changes = entry
                changes = tuple((str(name), float(value)) for name, value in changes)
            except (TypeError, ValueError):
                raise Exo2DError("ActivityConfig.gaits: each entry is (activity, ((field, "
                                 f"value), ...)), got {entry!r}") from None
            if activity not in ACTIVITIES:
                raise Exo2DError(f"ActivityConfig.gaits: unknown activity {activity!r}: expected "
                                 f"one of {', '.join(ACTIVITIES)}")
            unknown = sorted({name for name, _ in changes} - gait_fields)
            if unknown:
                raise Exo2DError(f"ActivityConfig.gaits[{activity!r}]: GaitConfig has no field {unknown[0]!r} that a "
                                 f"mode may set (fields: {', '.join(sorted(gait_fields))})")
            gaits.append((activity, changes))
        if len({a for a, _ in gaits}) != len(gaits):
            raise Exo2DError(f"ActivityConfig.gaits names an activity twice: {[a for a, _ in gaits]}")
        object.__setattr__(self, "gaits", tuple(gaits))
        object.__setattr__(self, "ankle_ranges", tuple(self._checked_ankle_range(e) for e in self.ankle_ranges))
        if len({a for a, _ in self.ankle_ranges}) != len(self.ankle_ranges):
            raise Exo2DError(f"ActivityConfig.ankle_ranges names an activity twice: {[a for a, _ in self.ankle_ranges]}")
        names = [name for name, _ in self.emphasis]
        if sorted(names) != sorted(ACTIVITIES) or not all(isinstance(e, Emphasis) for _, e in self.emphasis):
            raise Exo2DError("ActivityConfig.emphasis must give one Emphasis for each of "
                             f"{', '.join(ACTIVITIES)}, got {self.emphasis!r}")
        if self.run_up_policy is not None and not (isinstance(self.run_up_policy, str) and self.run_up_policy.strip()):
            raise Exo2DError(f"ActivityConfig.run_up_policy must be None or a policy (a bundled name or a training "
                             f"folder), got {self.run_up_policy!r}")
        if self.run_up_policy is not None and self.activity is None:
            raise Exo2DError("ActivityConfig.run_up_policy walks an episode in before its activity: set "
                             "ActivityConfig.activity too")
        object.__setattr__(self, "run_up_legs", tuple(self._checked_leg(entry) for entry in self.run_up_legs))
        changes = self.activity == "random" and (self.period_s > 0 or self.walk_first_s[1] > 0)
        if self.change_label_delay_s[1] > 0 and not changes:
            raise Exo2DError("ActivityConfig.change_label_delay_s tells the changes within an episode late: it needs "
                             f"activity='random' and period_s > 0 or walk_first_s (got {self.activity!r}, "
                             f"{self.period_s!r}, {self.walk_first_s!r})")
        if self.walk_first_s[1] > 0 and self.activity != "random":
            raise Exo2DError(f"ActivityConfig.walk_first_s walks each episode in before its drawn activity: it needs "
                             f"activity='random' (got {self.activity!r})")
        if self.walk_first_s[1] > 0 and "walk" in self.choices:
            raise Exo2DError("ActivityConfig.walk_first_s: the activity after the walk is drawn from choices, which "
                             f"must not hold walk then (got {list(self.choices)})")
        if self.run_up_legs and self.run_up_policy is None:
            raise Exo2DError("ActivityConfig.run_up_legs follow the walking run-up: set ActivityConfig.run_up_policy "
                             "too")

    @staticmethod
    def _checked_ankle_range(entry: Any) -> Tuple[str, Tuple[float, float]]:
        """One of ``ankle_ranges`` as (activity, (low, high)), or an error naming what is wrong with it."""
        try:
            activity, (low, high) = entry
            low, high = float(low), float(high)
        except (TypeError, ValueError):
            raise Exo2DError(f"ActivityConfig.ankle_ranges: each entry is (activity, (low, high) degrees), got "
                             f"{entry!r}") from None
        if activity not in ACTIVITIES:
            raise Exo2DError(f"ActivityConfig.ankle_ranges: unknown activity {activity!r} in {entry!r}: expected one "
                             f"of {', '.join(ACTIVITIES)}")
        if not (math.isfinite(low) and math.isfinite(high) and -90 <= low < 0 < high <= 90):
            raise Exo2DError(f"ActivityConfig.ankle_ranges[{activity!r}]: the stops must be (low, high) degrees with "
                             f"-90 <= low < 0 < high <= 90 (standing inside them), got {(low, high)!r}")
        return (activity, (low, high))

    @staticmethod
    def _checked_leg(entry: Any) -> Tuple[str, str, Tuple[float, float]]:
        """One of ``run_up_legs`` as (activity, policy, (low, high)), or an error naming what is wrong with it."""
        expected = "(activity, policy, (low, high) seconds)"
        try:
            activity, policy, (low, high) = entry
            low, high = float(low), float(high)
        except (TypeError, ValueError):
            raise Exo2DError(f"ActivityConfig.run_up_legs: each leg is {expected}, got {entry!r}") from None
        if activity not in ACTIVITIES:
            raise Exo2DError(f"ActivityConfig.run_up_legs: unknown activity {activity!r} in {entry!r}: expected one "
                             f"of {', '.join(ACTIVITIES)}")
        if not (isinstance(policy, str) and policy.strip()):
            raise Exo2DError(f"ActivityConfig.run_up_legs: the policy of a leg must be a bundled name or a training "
                             f"folder, got {policy!r} in {entry!r}")
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high <= 60):
            raise Exo2DError(f"ActivityConfig.run_up_legs: a leg's seconds must be (low, high) with 0 < low <= high "
                             f"<= 60, got {(low, high)!r} in {entry!r}")
        return (activity, policy, (low, high))

    @property
    def enabled(self) -> bool:
        """Whether the env has activities at all."""
        return self.activity is not None

    @property
    def one_hot(self) -> bool:
        """Whether the observation carries the activity one-hot."""
        return self.enabled and self.in_observation

    def emphasis_of(self, activity: str) -> Emphasis:
        """The ``Emphasis`` of ``activity``."""
        return dict(self.emphasis)[activity]

    def ankle_range_of(self, activity: Optional[str], body_range: Tuple[float, float]) -> Tuple[float, float]:
        """The ankle's stops (degrees) the label ``activity`` selects: its ``ankle_ranges`` entry, else
        ``body_range``."""
        return dict(self.ankle_ranges).get(activity, tuple(body_range)) if activity is not None else tuple(body_range)

    def gait_changes_of(self, activity: Optional[str]) -> Tuple[Tuple[str, float], ...]:
        """The reference-gait changes the label ``activity`` selects (none for an activity not in ``gaits``)."""
        return dict(self.gaits).get(activity, ()) if activity is not None else ()
