"""The case report's biomechanical reward, eq. (3), as pure functions.

    R = R_hip + R_knee + R_foot + R_forward + R_posture + R_inclination

Every term is a small function of joint coordinates, named as in the paper, with
its equation in the docstring. Nothing here touches the physics: a student can
check each value with a pencil.

Coordinates are metres in the *reward frame*: x forward, y up, and y = 0 at the
nominal standing hip height, so with 0.4 m thigh and shank the standing ankle is
at y = GROUND_POS = -0.8 m. Points are ``(x, y)`` pairs. The terms are
evaluated on the hip ``h``, knee ``k`` and foot (ankle) ``f`` of the *moving*
leg, the leg whose torques were applied in the step (case report 2.2).

Errata (the paper is the source, not gospel):

* The printed R_foot divides ``|h_y - h*|`` by 0.2, although its name, its
  description ("keeping the feet close to the ground") and the constant
  ``f* = GROUND_POS`` are all about the foot; the authors' code uses the foot
  height. We use ``|f_y - f*|`` by default; ``RewardConfig(foot_term_uses_hip=True)``
  gives the printed form.
* ``h_x^prev`` is the *same* hip's previous x. Comparing the two different hips
  (0.2 m apart) would pay ``C_fwd * 0.2 = +4`` every other step for nothing.
* The two ``-2`` posture cases are printed as one case list; a pose can be in
  both (knee above hip *and* foot above knee), so the penalties add up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple

from .checks import Finite, Positive, Switch, validate
from .errors import Exo2DError

Point = Tuple[float, float]

#: Foot target height f* (m): the standing ankle height in the reward frame,
#: -(thigh + shank) with the case report's 0.4 m segments.
GROUND_POS = -0.8


@dataclass(frozen=True)
class RewardConfig:
    """Constants of the case report's reward (section 3.2); defaults are the paper's."""

    hip_target: Finite = 0.0
    """h*: hip target height (m), eq. R_hip."""
    knee_target: Finite = -0.4
    """k*: knee target height (m), eq. R_knee."""
    foot_target: Finite = GROUND_POS
    """f* = GROUND_POS: foot target height (m), eq. R_foot."""
    c_hip: Finite = 2.0
    """C_hip: weight of R_hip."""
    c_knee: Finite = 1.5
    """C_knee: weight of R_knee."""
    c_foot: Finite = 1.0
    """C_foot: weight of R_foot."""
    foot_tolerance: Positive = 0.2
    """The 0.2 m divisor of R_foot: the height error at which R_foot reaches 0."""
    c_forward: Finite = 20.0
    """C_fwd: reward per metre of forward hip motion in one step, eq. R_forward."""
    knee_above_hip_penalty: Finite = -2.0
    """R_posture when k_y > h_y."""
    foot_above_knee_penalty: Finite = -2.0
    """R_posture when f_y > k_y."""
    foot_ahead_knee_behind_hip_penalty: Finite = -100.0
    """R_posture addition when f_x > k_x and k_x < h_x."""
    foot_ahead_of_knee_penalty: Finite = -10.0
    """R_posture addition when f_x > k_x."""
    c_inclination: Finite = 2.0
    """Weight of R_inclination."""
    inclination_limit_deg: Positive = 45.0
    """Hip inclination (degrees) at which R_inclination reaches 0."""
    hips_aligned_penalty: Finite = -1.0
    """R_inclination when the two hips' x coincide (theta undefined)."""
    foot_term_uses_hip: Switch = False
    """True gives R_foot as printed, with the hip height (see the module's errata)."""
    forward_signed: Switch = False
    """False (the paper): moving backwards pays 0. True: R_forward is negative for backward motion."""
    forward_per_second: Switch = False
    """False (the paper): C_fwd per metre in one step. True: C_fwd per m/s (the step's dx / dt)."""

    def __post_init__(self) -> None:
        validate(self)

    def for_legs(self, thigh_length: float, shank_length: float) -> "RewardConfig":
        """These constants with the height targets of another body: k* = -thigh, f* = -(thigh + shank).

        The paper's k* = -0.4 and f* = GROUND_POS = -0.8 are the knee and ankle
        heights of a straight leg with 0.4 m segments, below the hip; a body with
        other segments needs its own (``exo2d.body.BodyConfig`` holds them).
        """
        from dataclasses import replace

        if not (thigh_length > 0 and shank_length > 0):
            raise Exo2DError(f"segment lengths must be > 0, got {thigh_length!r} and {shank_length!r}")
        return replace(self, knee_target=-float(thigh_length), foot_target=-float(thigh_length + shank_length))


TERM_NAMES = ("hip", "knee", "foot", "forward", "posture", "inclination")


@dataclass(frozen=True)
class RewardTerms:
    """The six terms of eq. (3) for one step; ``total`` is their sum."""

    hip: float
    knee: float
    foot: float
    forward: float
    posture: float
    inclination: float

    @property
    def total(self) -> float:
        """R = R_hip + R_knee + R_foot + R_forward + R_posture + R_inclination."""
        return self.hip + self.knee + self.foot + self.forward + self.posture + self.inclination

    def as_dict(self) -> Dict[str, float]:
        """The six terms by name (without the total)."""
        return {"hip": self.hip, "knee": self.knee, "foot": self.foot, "forward": self.forward,
                "posture": self.posture, "inclination": self.inclination}


def r_hip(h_y: float, config: RewardConfig = RewardConfig()) -> float:
    """R_hip = C_hip * max(0, 1 - |h_y - h*|): keep the hip at standing height."""
    return config.c_hip * max(0.0, 1.0 - abs(h_y - config.hip_target))


def r_knee(k_y: float, config: RewardConfig = RewardConfig()) -> float:
    """R_knee = C_knee * max(0, 1 - |k_y - k*|): keep the knee at standing height."""
    return config.c_knee * max(0.0, 1.0 - abs(k_y - config.knee_target))


def r_foot(f_y: float, h_y: float, config: RewardConfig = RewardConfig()) -> float:
    """R_foot = C_foot * max(0, 1 - |f_y - f*| / 0.2): keep the foot near the ground.

    With ``config.foot_term_uses_hip`` the printed form ``max(0, 1 - |h_y - h*| / 0.2)``
    is used instead (an erratum: see the module docstring).
    """
    if config.foot_term_uses_hip:
        error = abs(h_y - config.hip_target)
    else:
        error = abs(f_y - config.foot_target)
    return config.c_foot * max(0.0, 1.0 - error / config.foot_tolerance)


def r_forward(h_x_curr: float, h_x_prev: float, config: RewardConfig = RewardConfig(), dt: float = 1.0,
              cap_mps: Optional[float] = None, over_cap_cost: float = 0.0) -> float:
    """R_forward = C_fwd * (h_x^curr - h_x^prev) if h_x^curr > h_x^prev, else 0.

    Variants beyond the paper: ``config.forward_signed`` keeps the sign of the
    motion (backwards costs), ``config.forward_per_second`` divides by the step's
    duration ``dt`` (s), so R_forward = C_fwd * hip speed. ``cap_mps`` (an
    activity's ``Emphasis.speed_cap_mps``): motion faster than this earns no more,
    min(h_x^curr - h_x^prev, cap_mps * dt); ``over_cap_cost`` (``Emphasis.over_cap_cost``)
    also takes that many times the motion beyond the cap away, so with 1 the term
    peaks at the cap: min(dx, cap_mps * dt) - over_cap_cost * max(0, dx - cap_mps * dt).
    """
    dx = h_x_curr - h_x_prev
    if cap_mps is not None:
        dx = min(dx, cap_mps * dt) - over_cap_cost * max(0.0, dx - cap_mps * dt)
    if config.forward_per_second:
        dx /= dt
    if config.forward_signed or dx > 0.0:
        return config.c_forward * dx
    return 0.0


def r_posture(hip: Point, knee: Point, foot: Point, config: RewardConfig = RewardConfig()) -> float:
    """R_posture: penalties for unrealistic leg configurations.

    -2 if k_y > h_y (knee above hip); -2 if f_y > k_y (foot above knee);
    additionally -100 if f_x > k_x and k_x < h_x (foot ahead of the knee while the
    knee is behind the hip) and -10 if f_x > k_x (foot ahead of the knee).
    All the penalties that apply add up.
    """
    h_x, h_y = hip
    k_x, k_y = knee
    f_x, f_y = foot
    total = 0.0
    if k_y > h_y:
        total += config.knee_above_hip_penalty
    if f_y > k_y:
        total += config.foot_above_knee_penalty
    if f_x > k_x and k_x < h_x:
        total += config.foot_ahead_knee_behind_hip_penalty
    if f_x > k_x:
        total += config.foot_ahead_of_knee_penalty
    return total


def hip_inclination_deg(hip_left: Point, hip_right: Point) -> float:
    """theta = arctan((h2_y - h1_y) / (h2_x - h1_x)) * 180 / pi, with h1 left, h2 right.

    Raises ``ZeroDivisionError`` when the hips' x coincide (theta is undefined).
    """
    dx = hip_right[0] - hip_left[0]
    dy = hip_right[1] - hip_left[1]
    if dx == 0.0:
        raise ZeroDivisionError("the two hips have the same x: the inclination is undefined")
    return math.degrees(math.atan(dy / dx))


def r_inclination(hip_left: Point, hip_right: Point, config: RewardConfig = RewardConfig()) -> float:
    """R_inclination = 2 * max(0, 1 - |theta| / 45) if h2_x != h1_x, else -1."""
    if hip_right[0] == hip_left[0]:
        return config.hips_aligned_penalty
    theta = hip_inclination_deg(hip_left, hip_right)
    return config.c_inclination * max(0.0, 1.0 - abs(theta) / config.inclination_limit_deg)


def reward_terms(
    hip: Sequence[float],
    knee: Sequence[float],
    foot: Sequence[float],
    hip_prev_x: float,
    hip_left: Sequence[float],
    hip_right: Sequence[float],
    config: RewardConfig = RewardConfig(),
    dt: float = 1.0,
    forward_cap_mps: Optional[float] = None,
    over_cap_cost: float = 0.0,
) -> RewardTerms:
    """All six terms of eq. (3) for the moving leg's ``hip``, ``knee`` and ``foot``.

    Args:
        hip, knee, foot: (x, y) of the moving leg's joints in the reward frame.
        hip_prev_x: the same hip's x at the previous step.
        hip_left, hip_right: (x, y) of both hips, for the inclination term.
        config: the constants; the defaults are the paper's.
        dt: the step's duration (s), used with ``config.forward_per_second`` and ``forward_cap_mps``.
        forward_cap_mps: the hip speed above which R_forward earns no more (None: no cap; see ``r_forward``).
        over_cap_cost: what each m/s above ``forward_cap_mps`` costs, as a multiple of what one below it earns.
    """
    h = (float(hip[0]), float(hip[1]))
    k = (float(knee[0]), float(knee[1]))
    f = (float(foot[0]), float(foot[1]))
    return RewardTerms(
        hip=r_hip(h[1], config),
        knee=r_knee(k[1], config),
        foot=r_foot(f[1], h[1], config),
        forward=r_forward(h[0], float(hip_prev_x), config, dt, forward_cap_mps, over_cap_cost),
        posture=r_posture(h, k, f, config),
        inclination=r_inclination(
            (float(hip_left[0]), float(hip_left[1])), (float(hip_right[0]), float(hip_right[1])), config
        ),
    )
