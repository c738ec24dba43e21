"""The HAR paper's reward, eq. (10), and the measures it is made of, as pure functions.

    R = w1 * v_forward - w2 * E_metabolic + w3 * S_stability,   (w1, w2, w3) = (1.0, 0.5, 0.8)

The paper names the quantities but not how it computed them; these are the
documented stand-ins (nothing here touches the physics; the env feeds in the
numbers, ``exo2d.body.Biped`` measures them):

* ``v_forward`` (m/s): the pelvis' forward speed over the step.
* ``E_metabolic``: a metabolic *proxy*, the actuators' absolute mechanical
  power per kilogram of body, ``sum_j |tau_j * omega_j| / m`` (W/kg, i.e. J/kg
  each second; the paper prints J/kg with no time base). Muscles spend energy on
  negative work too, hence the absolute value; the efficiency factor (about
  0.25) is left out because it only rescales the term.
* ``S_stability`` (cm): the zero-moment point's margin inside the support base,
  the distance from the ZMP to the nearer edge of the soles on the ground
  (negative outside, ``-clip`` with no foot down), clipped to +-``stability_clip_cm``.
  With ``ground_support`` a sole counts only where there is ground under it
  (``grounded_span``): a toe over a stair's edge holds nothing.
  The ZMP is computed from every segment's mass, centre of mass, linear and
  angular acceleration (``zero_moment_point``); while it lies inside the
  support base it coincides with the centre of pressure.

The paper also "adjusts the reward by the detected activity"; the env
multiplies the speed and stability terms by the activity's
``exo2d.activity.Emphasis``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from .checks import NonNegative, Switch, validate
from .constants import GRAVITY

HAR_TERM_NAMES = ("v_forward", "metabolic", "stability")
"""Names of eq. (10)'s three terms in ``info["reward_terms"]``."""



@dataclass(frozen=True)
class HARRewardConfig:
    """Weights of eq. (10); the defaults are the paper's "(e.g. 1.0, 0.5, 0.8)"."""

    w_speed: NonNegative = 1.0
    """w1: reward per m/s of forward speed."""
    w_metabolic: NonNegative = 0.5
    """w2: cost per W/kg of the metabolic proxy."""
    w_stability: NonNegative = 0.8
    """w3: reward per cm of ZMP stability margin."""
    stability_clip_cm: NonNegative = 3.0
    """S_stability is clipped to +-this (cm), and is -this with no foot on the ground."""
    ground_support: Switch = False
    """The support base counts only the part of each sole with ground under it (``grounded_span``), so a ZMP
    over a toe that juts out past a stair's edge is outside it; False: every sole on the ground counts whole, edge
    or no edge (earlier releases; where a flat foot stands wholly on the ground the two agree)."""

    def __post_init__(self) -> None:
        validate(self)


def metabolic_proxy(joint_work_j: float, body_mass_kg: float, dt: float) -> float:
    """E_metabolic = (sum_j integral |tau_j * omega_j| dt) / (m * dt): mean absolute joint power per kg (W/kg)."""
    return joint_work_j / (body_mass_kg * dt)


def zero_moment_point(positions: np.ndarray, accelerations: np.ndarray, masses: np.ndarray,
                      inertias: np.ndarray, angular_accelerations: np.ndarray, ground_y: float) -> float:
    """x of the zero-moment point on the ground line y = ``ground_y`` (m).

        x_zmp = (sum_i m_i [(a_iy + g) x_i - a_ix (y_i - y_g)] - sum_i I_i alpha_i) / sum_i m_i (a_iy + g)

    ``positions`` and ``accelerations`` are (n, 2) centres of mass and their
    accelerations, ``masses``, ``inertias`` (about each centre of mass) and
    ``angular_accelerations`` are (n,). Returns NaN when the vertical ground
    force would be zero or negative (the body in free fall).
    """
    x, y = positions[:, 0], positions[:, 1]
    ax, ay = accelerations[:, 0], accelerations[:, 1]
    vertical = masses * (ay + GRAVITY)
    denominator = float(vertical.sum())
    if denominator <= 1e-9:
        return math.nan
    numerator = float((vertical * x - masses * ax * (y - ground_y)).sum() - (inertias * angular_accelerations).sum())
    return numerator / denominator


def support_base(sole_x: Sequence[Tuple[float, float]]) -> Tuple[float, float]:
    """(rear, front) x of the support base: the span of the soles on the ground, each given as (heel x, toe x)."""
    if not sole_x:
        return math.nan, math.nan
    return min(min(s) for s in sole_x), max(max(s) for s in sole_x)


GROUND_TOLERANCE_M = 0.02
"""A point of a sole is on the ground when the ground is at most this far below it (m)."""
SOLE_SAMPLES = 12
"""Points along each sole at which ``grounded_span`` looks for ground (about 2 cm apart on the 22 cm foot)."""


def _sole_over_ground(heel: Tuple[float, float], toe: Tuple[float, float], ground_height,
                      samples: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """At ``samples`` points from ``heel`` to ``toe``: their x, the ground's height under them, and their height
    above it."""
    xs = np.linspace(heel[0], toe[0], samples)
    ground = np.array([ground_height(float(x)) for x in xs])
    return xs, ground, np.linspace(heel[1], toe[1], samples) - ground


def grounded_span(heel: Tuple[float, float], toe: Tuple[float, float], ground_height,
                  tolerance_m: float = GROUND_TOLERANCE_M, samples: int = SOLE_SAMPLES) -> Tuple[float, float]:
    """(rear, front) x of the part of the sole from ``heel`` to ``toe`` (world (x, y)) that has ground under it:
    the points of the sole at most ``tolerance_m`` above ``ground_height(x)``, of ``samples`` along it. A foot
    whose toe juts out past a stair's edge is held from its heel to the edge only. With no such point (a sole
    touching only at a corner between two samples), the one point of the sole nearest the ground."""
    xs, _, gaps = _sole_over_ground(heel, toe, ground_height, samples)
    held = xs[gaps <= tolerance_m]
    if held.size == 0:
        nearest = float(xs[int(np.argmin(gaps))])
        return nearest, nearest
    return float(held.min()), float(held.max())


DROP_M = 0.05
"""Ground this much lower than the ground a sole stands on is a drop (a stair's riser, not a 10 degree slope,
which falls 3.9 cm along the 22 cm foot)."""


def sole_over_drop_m(heel: Tuple[float, float], toe: Tuple[float, float], ground_height,
                     drop_m: float = DROP_M, tolerance_m: float = GROUND_TOLERANCE_M,
                     samples: int = SOLE_SAMPLES) -> float:
    """How much of the sole from ``heel`` to ``toe`` (world (x, y), m of its length) lies over a drop: over ground
    more than ``drop_m`` lower than the highest ground the sole stands on (its points at most ``tolerance_m``
    above it, as ``grounded_span``), as the share of its ``samples`` points there: a toe out past a stair's edge
    going down, or a heel hanging off one. 0 on level ground or a slope, and for a heel lifted at push-off (the
    ground under it is where it was); 0 too for a sole that stands on no sampled point."""
    _, ground, gaps = _sole_over_ground(heel, toe, ground_height, samples)
    held = gaps <= tolerance_m
    if not held.any():
        return 0.0
    over = ground < ground[held].max() - drop_m
    length = float(np.hypot(toe[0] - heel[0], toe[1] - heel[1]))
    return length * float(over.mean())


def stability_margin_cm(zmp_x: float, base: Tuple[float, float], clip_cm: float = 3.0) -> float:
    """S_stability = min(x_zmp - rear, front - x_zmp) in cm, clipped to +-clip; -clip with no support or no ZMP."""
    rear, front = base
    if not (math.isfinite(zmp_x) and math.isfinite(rear)):
        return -clip_cm
    margin = 100.0 * min(zmp_x - rear, front - zmp_x)
    return max(-clip_cm, min(clip_cm, margin))


def r_speed(v_forward: float, config: HARRewardConfig = HARRewardConfig(), emphasis: float = 1.0,
            cap_mps: Optional[float] = None, over_cap_cost: float = 0.0) -> float:
    """w1 * v_forward (times the activity's speed emphasis); with ``cap_mps``,
    w1 * (min(v_forward, cap_mps) - over_cap_cost * max(0, v_forward - cap_mps))."""
    if cap_mps is not None:
        v_forward = min(v_forward, cap_mps) - over_cap_cost * max(0.0, v_forward - cap_mps)
    return config.w_speed * emphasis * v_forward


def r_metabolic(e_metabolic: float, config: HARRewardConfig = HARRewardConfig()) -> float:
    """-w2 * E_metabolic."""
    return -config.w_metabolic * e_metabolic


def r_stability(s_stability_cm: float, config: HARRewardConfig = HARRewardConfig(), emphasis: float = 1.0) -> float:
    """w3 * S_stability (times the activity's stability emphasis)."""
    return config.w_stability * emphasis * s_stability_cm


def har_reward_terms(v_forward: float, e_metabolic: float, s_stability_cm: float,
                     config: HARRewardConfig = HARRewardConfig(), speed_emphasis: float = 1.0,
                     stability_emphasis: float = 1.0, speed_cap_mps: Optional[float] = None,
                     over_cap_cost: float = 0.0) -> Dict[str, float]:
    """The three terms of eq. (10) by name (``HAR_TERM_NAMES``); their sum is R (``speed_cap_mps`` and
    ``over_cap_cost``: see ``r_speed``)."""
    return {
        "v_forward": r_speed(v_forward, config, speed_emphasis, speed_cap_mps, over_cap_cost),
        "metabolic": r_metabolic(e_metabolic, config),
        "stability": r_stability(s_stability_cm, config, stability_emphasis),
    }
