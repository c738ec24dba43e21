"""Gait terms beyond the case report: a clock and a reference gait to imitate (DeepMimic-style).

Pure functions, like ``exo2d.reward``. None of this is in the case report; the
``walk`` preset adds it, and says why, because with the case report's reward
alone PPO finds standing (or a frozen split) and stays there.

The reference is a hand-made sagittal walking pattern at phase p in [0, 1) of
a stride (p = 0: heel strike of that leg), with textbook shapes: the hip flexed
about 25 degrees at heel strike and extended about 10 degrees at toe-off, the
knee flexed about 15 degrees in early stance and 60 degrees in mid-swing, the
ankle pushing off (plantarflexion) at the end of stance. The other leg runs half
a stride behind.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Annotated, Sequence, Tuple

import numpy as np

from .checks import Finite, NonNegative, Number, validate
from .errors import Exo2DError

if TYPE_CHECKING:  # pragma: no cover
    from .body import BodyConfig


@dataclass(frozen=True)
class GaitConfig:
    """A gait clock and an imitation term; all off by default (the case report has neither)."""

    clock_hz: Annotated[float, Number(ge=0, le=10)] = 0.0
    """Strides per second of the reference gait (two steps per stride); 0: no clock in the env."""
    imitation_weight: NonNegative = 0.0
    """Weight of R_imitation = w * exp(-k * sum of squared joint-angle errors) per step."""
    imitation_sharpness: NonNegative = 2.0
    """k of R_imitation (1/rad^2): how fast the term falls as the pose leaves the reference."""
    stance_fraction: Annotated[float, Number(ge=0.3, le=0.8)] = 0.6
    """Fraction of a stride a foot spends on the ground in the reference."""
    swing_knee_deg: NonNegative = 60.0
    """Knee flexion of the reference in mid-swing (degrees, on top of its 3 degree base)."""
    swing_knee_peak: Annotated[float, Number(ge=0, le=1)] = 0.35
    """Where in the swing the reference knee is most flexed (0 = toe-off, 1 = heel strike)."""
    swing_knee_width: Annotated[float, Number(ge=0.01, le=0.25)] = 0.09
    """Width of the reference's swing knee bend (fraction of a stride, a Gaussian's sigma)."""
    swing_ankle_deg: NonNegative = 0.0
    """Dorsiflexion (toes up) the reference adds in swing (degrees), peaking just after the knee."""
    hip_swing_deg: Annotated[float, Number(ge=0, le=45)] = 17.5
    """Amplitude of the reference hip's swing about its 7.5 degree mean (degrees): the length of its step
    (17.5 for the walk; a mode for stairs can ask for a shorter step, one tread long)."""
    swing_hip_deg: NonNegative = 0.0
    """Extra hip flexion the reference adds from late swing into early stance (degrees): a stair-climbing step."""
    landing_knee_deg: NonNegative = 0.0
    """Knee flexion the reference adds at heel strike, straightening over early stance (degrees): the leg that
    lands on a higher stair lands bent and lifts the body as it extends."""
    descent_knee_deg: NonNegative = 0.0
    """Knee flexion the reference adds over late stance, most as the other foot lands (degrees), with half of it
    at the hip, so the foot stays under the hip as it lowers: the trailing leg bends and lowers the body onto the
    tread below while the other leg reaches down to it (a stair descent)."""
    landing_plantar_deg: NonNegative = 0.0
    """Plantarflexion (toes down) the reference adds from late swing into the landing, gone by mid-stance (degrees):
    the foot reaches down toe first onto a lower tread, as people land going down stairs, and the ankle lowers the
    heel as it takes the weight."""
    descent_ankle_deg: NonNegative = 0.0
    """Dorsiflexion the reference adds with ``descent_knee_deg``, in the same late-stance bump (degrees): the shank
    leans over the flat foot. With the foot flat and the pelvis upright the hip is over the ankle only when the ankle
    dorsiflexes as much as the hip flexes, half the knee's bend; without it, a bent trailing knee puts the hip behind
    the heel (``STAIRS_DOWN_TREAD_GAIT``'s 80 degrees: 39 cm behind the ankle) and the body tips over backwards
    (``flat_foot_stance``)."""
    stance_ankle_deg: NonNegative = 0.0
    """Dorsiflexion the reference adds over early and mid stance (degrees): the shank leans further over the foot,
    which carries the hips over a foot planted on a higher stair while the knee is still bent."""
    cadence: Annotated[float, Number(ge=0.25, le=2)] = 1.0
    """The share of ``clock_hz`` this reference's clock runs at (a mode's cadence; with ``clock_rate_action`` the
    policy's rate is a share of it): below 1, a mode for stairs down can take its steps slower than the walk's."""
    clock_wait_mps: NonNegative = 0.0
    """The clock waits for the body: while the pelvis moves forward slower than this (m/s), the clock runs at
    that share of ``clock_hz`` (at least ``CLOCK_MIN_RATE``), so a stalled walker's swing leg is not carried on
    past it; 0: the clock always runs at ``clock_hz``."""
    first_half_hip_deg: Finite = 0.0
    """Added to the reference hip over the first half of each leg's stride, from its landing, while it carries the
    body (degrees, flexion positive). With the six ``*_half_*`` offsets a mode moves the centre of the residual's
    range to where a policy kept pushing it (``benchmarks/stairs_falls.py`` prints how often it is at the end)."""
    first_half_knee_deg: Finite = 0.0
    """Added to the reference knee over the first half of each leg's stride (degrees, flexion positive)."""
    first_half_ankle_deg: Finite = 0.0
    """Added to the reference ankle over the first half of each leg's stride (degrees, dorsiflexion positive)."""
    second_half_hip_deg: Finite = 0.0
    """Added to the reference hip over the second half of each leg's stride: push-off and swing (degrees)."""
    second_half_knee_deg: Finite = 0.0
    """Added to the reference knee over the second half of each leg's stride (degrees, flexion positive)."""
    second_half_ankle_deg: Finite = 0.0
    """Added to the reference ankle over the second half of each leg's stride (degrees, dorsiflexion positive)."""
    stair_pattern: Annotated[float, Number(ge=0, le=1)] = 0.0
    """How much of the stair-ascent pattern (``STAIR_ASCENT``) the reference is, 0 to 1, in place of the walking
    one: a step of one tread, the hip and knee flexed about 60 degrees at landing, the knee 95 in swing."""
    slip_weight: NonNegative = 0.0
    """Weight of R_slip = -w * sum over feet on the ground of the sole's slip speed (m/s) per step."""
    foothold_weight: NonNegative = 0.0
    """Weight of R_foothold = -w * the length of sole (m) held over a drop (a stair's edge), summed over the feet
    on the ground, per step (``har_reward.sole_over_drop_m``): a foot on stairs should stand on its tread."""
    start_ramp_s: Annotated[float, Number(ge=0, le=10)] = 0.0
    """Seconds over which the reference grows, at an episode's start, from standing (every joint at 0) to the whole
    gait (a person's gait initiation); 0: the whole gait from the first step."""

    def __post_init__(self) -> None:
        validate(self)
        if self.imitation_weight > 0 and self.clock_hz <= 0:
            raise Exo2DError("GaitConfig.imitation_weight needs clock_hz > 0 (the reference moves with the clock)")

    @property
    def enabled(self) -> bool:
        return self.clock_hz > 0


STAIRS_UP_GAIT: Tuple[Tuple[str, float], ...] = (("swing_hip_deg", 20.0), ("landing_knee_deg", 45.0),
                                                 ("swing_knee_deg", 75.0))
"""The stairs-up mode's reference (``ActivityConfig.gaits``): the hip flexed 45 degrees and the knee 51 at landing,
79 at most in swing (the walking reference: 25, 6 and 63), so the foot clears and lands on a higher tread. People
climbing stairs flex the hip about 60 and the knee about 90-100 degrees (Riener, Rabuffetti, Frigo 2002, Gait &
Posture 15)."""

STAIRS_UP_TREAD_GAIT: Tuple[Tuple[str, float], ...] = (("swing_hip_deg", 35.0), ("landing_knee_deg", 45.0),
                                                       ("swing_knee_deg", 90.0), ("hip_swing_deg", 10.0),
                                                       ("swing_knee_peak", 0.5))
"""A stairs-up mode of one tread a step, sized for 15 cm stairs of 30 cm tread: on the walk's final reference
(the ``har-walk`` env's gait), ``reference_step`` puts its landing foot 0.30 m ahead of the other and lifts it
about 9 cm higher than the walk lands it, and its swing foot stays about 11 cm higher than the walk's while
it passes the other. ``STAIRS_UP_GAIT`` with ``hip_swing_deg`` 10 steps one tread too (0.27 m) but lands
the foot barely higher than the walk (about 1 cm): a step for low stairs."""

STAIRS_DOWN_TREAD_GAIT: Tuple[Tuple[str, float], ...] = (("hip_swing_deg", 10.0), ("descent_knee_deg", 80.0))
"""A stairs-down mode of one tread a step, sized for 15 cm stairs of 30 cm tread: the trailing leg bends 80
degrees at the knee (40 at the hip) as the other foot lands. On the walk's final reference ``reference_step``
puts the landing foot 0.28 m ahead of the other and about 16 cm lower than the walk lands it."""

STAIR_ASCENT: Tuple[Tuple[float, float, float, float], ...] = (
    # (stride phase, hip, knee flexion, ankle dorsiflexion), degrees; phase 0 = the foot lands on the next stair
    (0.0, 58.0, 60.0, 5.0), (0.1, 50.0, 48.0, 12.0), (0.2, 38.0, 30.0, 15.0), (0.3, 25.0, 15.0, 12.0),
    (0.4, 14.0, 8.0, 8.0), (0.5, 7.0, 10.0, -5.0), (0.6, 8.0, 30.0, -15.0), (0.7, 30.0, 80.0, 5.0),
    (0.75, 42.0, 95.0, 8.0), (0.8, 55.0, 92.0, 10.0), (0.9, 64.0, 75.0, 5.0),
)
"""The stair-ascent pattern (``GaitConfig.stair_pattern``): key poses of one stride, shaped after the sagittal
joint angles of people climbing stairs (hip about 60 degrees flexed and knee about 60 at foot contact, the knee
about 95 in swing, a push-off at the end of stance; Riener, Rabuffetti, Frigo 2002, Gait & Posture 15). With the
pelvis upright and 0.4 m segments, the landing foot is then 0.30 m ahead of the other and 0.18 m above it: a
15 cm stair of 30 cm tread, with 3 cm to spare."""
STAIR_HARMONICS = 4
"""Fourier harmonics of the smooth periodic curve fitted through ``STAIR_ASCENT``'s key poses."""


def _fourier_fit(keys: Sequence[Tuple[float, ...]], harmonics: int) -> np.ndarray:
    """Least-squares Fourier coefficients (3, 2 * harmonics + 1) of the key poses, one row per joint."""
    keys = np.asarray(keys, dtype=np.float64)
    phase = 2 * math.pi * keys[:, 0]
    basis = [np.ones_like(phase)]
    for k in range(1, harmonics + 1):
        basis += [np.cos(k * phase), np.sin(k * phase)]
    basis = np.stack(basis, axis=1)
    return np.linalg.lstsq(basis, keys[:, 1:], rcond=None)[0].T


_STAIR_COEFFICIENTS = _fourier_fit(STAIR_ASCENT, STAIR_HARMONICS).tolist()


def stair_ascent_leg(p: float) -> Tuple[float, float, float]:
    """(hip, knee, ankle) joint angles (rad) of the stair-ascent pattern at stride phase ``p``."""
    angle = 2 * math.pi * (p % 1.0)
    waves = [1.0]
    for k in range(1, STAIR_HARMONICS + 1):
        waves += [math.cos(k * angle), math.sin(k * angle)]
    hip, knee, ankle = (sum(c * w for c, w in zip(row, waves)) for row in _STAIR_COEFFICIENTS)
    return math.radians(hip), -math.radians(knee), math.radians(ankle)


LANDING_CENTRE, LANDING_WIDTH = -0.02, 0.1
"""Where (stride phase, 0 = heel strike) and how wide the stair step's extra hip and knee flexion is."""


CLOCK_MIN_RATE = 0.25
"""The slowest a waiting gait clock runs (``GaitConfig.clock_wait_mps``), as a share of ``clock_hz``."""
DESCENT_KNEE_CENTRE, DESCENT_KNEE_WIDTH = 0.47, 0.08
"""Where (stride phase; the other foot lands at 0.5) and how wide the descent's stance knee flexion
(``GaitConfig.descent_knee_deg``) is."""
STANCE_ANKLE_CENTRE, STANCE_ANKLE_WIDTH = 0.1, 0.1
"""Where (stride phase) and how wide the stance's extra dorsiflexion (``GaitConfig.stance_ankle_deg``) is."""


def _bump(p: float, centre: float, width: float) -> float:
    """A smooth bump of height 1 at ``centre`` (cyclic in p), about ``width`` wide."""
    d = (p - centre + 0.5) % 1.0 - 0.5
    return math.exp(-0.5 * (d / width) ** 2)


def reference_leg(p: float, gait: GaitConfig = GaitConfig()) -> Tuple[float, float, float]:
    """(hip, knee, ankle) joint angles (rad) of one leg at stride phase ``p`` (0 = heel strike)."""
    p = p % 1.0
    # A mode's extra bumps are added only where it sets them (0 * bump adds nothing; the env asks this every step)
    hip = 7.5 + gait.hip_swing_deg * math.cos(2 * math.pi * (p - 0.05 * math.sin(2 * math.pi * p)))
    if gait.swing_hip_deg:
        hip += gait.swing_hip_deg * _bump(p, LANDING_CENTRE, LANDING_WIDTH)
    # the descent's late-stance bump, shared by its knee (half of it at the hip) and its ankle
    descending = gait.descent_knee_deg or gait.descent_ankle_deg
    descent_bump = _bump(p, DESCENT_KNEE_CENTRE, DESCENT_KNEE_WIDTH) if descending else 0.0
    descent = gait.descent_knee_deg * descent_bump
    if descent:
        hip += 0.5 * descent
    hip = math.radians(hip)
    swing_mid = gait.stance_fraction + (1 - gait.stance_fraction) * gait.swing_knee_peak
    knee = 15.0 * _bump(p, 0.15, 0.07) + gait.swing_knee_deg * _bump(p, swing_mid, gait.swing_knee_width) + 3.0
    if gait.landing_knee_deg:
        knee += gait.landing_knee_deg * _bump(p, LANDING_CENTRE + 0.02, LANDING_WIDTH)
    if descent:
        knee += descent
    knee = -math.radians(knee)
    ankle = math.radians(-15.0 * _bump(p, gait.stance_fraction - 0.02, 0.05) + 5.0 * _bump(p, 0.35, 0.12)
                         + gait.swing_ankle_deg * _bump(p, swing_mid + 0.05, 0.1))
    if gait.landing_plantar_deg:
        ankle -= math.radians(gait.landing_plantar_deg * _bump(p, LANDING_CENTRE, LANDING_WIDTH))
    if gait.descent_ankle_deg:
        ankle += math.radians(gait.descent_ankle_deg * descent_bump)
    if gait.stance_ankle_deg:
        ankle += math.radians(gait.stance_ankle_deg * _bump(p, STANCE_ANKLE_CENTRE, STANCE_ANKLE_WIDTH))
    w = gait.stair_pattern
    if w > 0:  # the stair-ascent pattern in place of the walking one (the mode's extra bumps stay on top)
        bumps = (math.radians(gait.swing_hip_deg * _bump(p, LANDING_CENTRE, LANDING_WIDTH)),
                 -math.radians(gait.landing_knee_deg * _bump(p, LANDING_CENTRE + 0.02, LANDING_WIDTH)))
        walking = (hip - bumps[0], knee - bumps[1], ankle)
        stair = stair_ascent_leg(p)
        hip, knee, ankle = ((1 - w) * a + w * b for a, b in zip(walking, stair))
        hip, knee = hip + bumps[0], knee + bumps[1]
    # The half-stride offsets: the halves are the mirrored policy's two leg roles (EnvConfig.mirror_phase)
    if p < 0.5:
        offsets = (gait.first_half_hip_deg, gait.first_half_knee_deg, gait.first_half_ankle_deg)
    else:
        offsets = (gait.second_half_hip_deg, gait.second_half_knee_deg, gait.second_half_ankle_deg)
    if any(offsets):  # a knee's angle is negative in flexion
        hip, knee, ankle = (hip + math.radians(offsets[0]), knee - math.radians(offsets[1]),
                            ankle + math.radians(offsets[2]))
    return hip, knee, ankle


def reference_pose(phase: float, gait: GaitConfig = GaitConfig()) -> Tuple[float, ...]:
    """The six reference joint angles (action order) at the left leg's stride phase; the right is half a stride on."""
    return reference_leg(phase, gait) + reference_leg(phase + 0.5, gait)


def reference_clearance(p: float, gait: GaitConfig, body: "BodyConfig") -> float:
    """Height (m) of the swing foot's lowest sole point above the stance foot's, both legs in the reference pose.

    Forward kinematics with the pelvis upright: at stride phase ``p`` of one
    leg, that leg's sole against the other leg's (half a stride on). Negative:
    the reference would push that foot into the ground.
    """
    outline = body.foot_outline()

    def lowest(hip: float, knee: float, ankle: float) -> float:
        shank, foot = hip + knee, hip + knee + ankle
        ankle_y = -math.cos(hip) * body.thigh_length - math.cos(shank) * body.shank_length
        return ankle_y + min(math.sin(foot) * x + math.cos(foot) * y for x, y in outline)

    return lowest(*reference_leg(p, gait)) - lowest(*reference_leg(p + 0.5, gait))


@dataclass(frozen=True)
class ReferenceStep:
    """What stair a reference gait's step fits (``reference_step``), with the pelvis upright."""

    length_m: float
    """How far ahead of the other foot the landing foot comes down (ankle to ankle, at heel strike)."""
    landing_height_m: float
    """The landing foot's lowest sole point above the other foot's at heel strike (``reference_clearance``)."""
    passing_clearance_m: float
    """The least height of the swing foot's lowest sole point above the other foot's while it is ahead of it in
    swing: what a stair's nosing ahead of the stance foot must stay below."""


def reference_step(gait: GaitConfig, body: "BodyConfig") -> ReferenceStep:
    """The step of the reference gait ``gait`` for ``body``: its length, the landing foot's height and the swing
    foot's clearance as it passes the other, by forward kinematics with the pelvis upright.

    A tool for sizing a stairs mode (``ActivityConfig.gaits``): compare a mode's figures with the walk's. They are
    the reference's, not the walker's: the policy's residual, its pelvis and its tracking errors move the feet.
    """
    def ankle_x(hip: float, knee: float, _ankle: float) -> float:
        return body.thigh_length * math.sin(hip) + body.shank_length * math.sin(hip + knee)

    def ahead(p: float) -> float:  # the leg at phase p's ankle ahead of the other's
        return ankle_x(*reference_leg(p, gait)) - ankle_x(*reference_leg(p + 0.5, gait))

    swing = np.linspace(gait.stance_fraction, 1.0, 201)
    passing = [reference_clearance(p, gait, body) for p in swing if ahead(p) >= 0.0]
    return ReferenceStep(length_m=ahead(0.0), landing_height_m=reference_clearance(0.0, gait, body),
                         passing_clearance_m=min(passing) if passing else reference_clearance(1.0, gait, body))


@dataclass(frozen=True)
class FlatFootStance:
    """A leg of the reference standing with its foot flat (``flat_foot_stance``): where its hip is, and the pelvis."""

    hip_ahead_m: float
    """How far the hip joint is ahead of the ankle: the body can stand over its sole between ``-heel_length`` and
    ``toe_length``; behind the heel it tips over backwards."""
    hip_height_m: float
    """The hip joint's height above the ankle (the standing leg's: thigh + shank)."""
    pelvis_back_deg: float
    """How far the pelvis is pitched back from upright to give the leg its hip angle (a fall is 45 either way)."""


def flat_foot_stance(p: float, gait: GaitConfig, body: "BodyConfig") -> FlatFootStance:
    """The leg at stride phase ``p`` in the reference pose of ``gait``, standing on ``body``'s foot laid flat.

    ``reference_step`` holds the pelvis upright and lets the foot tilt; a stance foot is flat on its tread, so here
    the foot is flat and the pelvis takes what is left. The shank leans forward by the ankle's dorsiflexion (held
    within the body's range), the thigh leans forward by the knee's bend less that. The hip is over the ankle only
    when the ankle dorsiflexes as much as the thigh leans, half the knee's bend: a tool to see whether a mode's
    stance can be stood in (``STAIRS_DOWN_TREAD_GAIT``'s trailing leg cannot).
    """
    hip, knee, ankle = reference_leg(p, gait)
    low, high = (math.radians(a) for a in body.ankle_range_deg)
    shank_lean = min(max(ankle, low), high)
    thigh_lean = -knee - shank_lean  # the knee ahead of the hip (a knee's angle is negative in flexion)
    return FlatFootStance(
        hip_ahead_m=body.shank_length * math.sin(shank_lean) - body.thigh_length * math.sin(thigh_lean),
        hip_height_m=body.shank_length * math.cos(shank_lean) + body.thigh_length * math.cos(thigh_lean),
        pelvis_back_deg=math.degrees(thigh_lean - hip))


def r_imitation(angles: Sequence[float], reference: Sequence[float], config: GaitConfig) -> float:
    """R_imitation = w * exp(-k * sum_j (q_j - q*_j)^2): close to the reference pose pays up to w."""
    error = float(np.sum((np.asarray(angles) - np.asarray(reference)) ** 2))
    return config.imitation_weight * math.exp(-config.imitation_sharpness * error)


def r_slip(slip_speeds: Sequence[float], contacts: Sequence[float], config: GaitConfig) -> float:
    """R_slip = -w * sum over feet on the ground of their slip speed (m/s): a planted foot should not slide."""
    return -config.slip_weight * float(sum(abs(v) for v, c in zip(slip_speeds, contacts) if c > 0))


GAIT_REWARD_FIELDS = ("imitation_weight", "imitation_sharpness", "slip_weight", "foothold_weight")
"""The ``GaitConfig`` fields that only weigh reward terms: what an action does, and what the policy sees, does
not depend on them."""


def gait_controls(gait: GaitConfig) -> GaitConfig:
    """``gait`` with its reward-only fields (``GAIT_REWARD_FIELDS``) at their defaults: two gaits whose actions
    mean the same compare equal."""
    return dataclasses.replace(gait, **{name: getattr(GaitConfig(), name) for name in GAIT_REWARD_FIELDS})


def r_foothold(overhangs_m: Sequence[float], contacts: Sequence[float], config: GaitConfig) -> float:
    """R_foothold = -w * sum over feet on the ground of the length of their sole over a drop (m): a foot whose toe
    juts out past a stair's edge stands on the edge, and tips over it."""
    return -config.foothold_weight * float(sum(o for o, c in zip(overhangs_m, contacts) if c > 0))


def swing_leg(phase: float, stance_fraction: float = 0.6) -> int:
    """0 when the reference has the left leg in swing, else 1 (the leg whose stance ended last)."""
    left_in_swing = (phase % 1.0) >= stance_fraction
    right_in_swing = ((phase + 0.5) % 1.0) >= stance_fraction
    if left_in_swing and not right_in_swing:
        return 0
    if right_in_swing and not left_in_swing:
        return 1
    return 0 if (phase % 1.0) >= 0.5 else 1  # double support: the leg about to swing
