"""The Pymunk model of the six-joint lower-limb exoskeleton, in the sagittal plane.

Seven rigid bodies: a pelvis, and per leg a thigh, a shank and a foot, joined by
pivot joints at hip, knee and ankle. An upper body (``BodyConfig.trunk_mass``, off
by default) is a second shape on the pelvis, braced to it. The case report's two hip points sit
``hip_spacing`` apart on the pelvis, so its hip inclination angle is the pelvis
tilt. By default they are the hip joints themselves (left behind, right ahead):
then the body is not mirror-symmetric, and swapping the legs is not a symmetry
of the model. With ``hips_on_one_axis=True`` both hip joints share the pelvis
centre, as in Walker2d and BipedalWalker, and the two hip points are markers on
the pelvis (``Biped.hip_points``). SI units; x forward, y up, angles
counter-clockwise positive.

A joint angle is ``child.angle - parent.angle`` (0 = standing straight):

* hip: positive = flexion (thigh swings forward), range -30 to +120 degrees;
* knee: negative = flexion (foot goes behind the thigh's line); it cannot
  hyperextend, range -140 to 0 degrees;
* ankle: positive = dorsiflexion (toes up), range -50 to +20 degrees.

A motor at each joint applies a torque between the two bodies it joins, up to
the joint's maximum torque and while the joint turns slower than the actuator's
speed limit (without that limit, bang-bang torques on the light feet spun them
at over 100 rad/s, and Pymunk's joint limits, which act only once violated,
were overrun by up to 30 degrees in a substep). A joint can also be *held* by a damped rotary spring (the
exoskeleton's brake), which Pymunk solves with no Python cost per substep.
"""

from __future__ import annotations

import math
import signal
from dataclasses import dataclass, replace
from functools import partial
from typing import Annotated, Callable, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np
import pymunk

from .checks import Interval, NonNegative, Positive, Switch, validate
from .errors import Exo2DError

LEGS = ("left", "right")
PERSON_HEIGHT_M = (0.8, 2.4)
"""Heights ``BodyConfig.for_person`` accepts (m): a child to the tallest adults."""
PERSON_MASS_KG = (10.0, 250.0)
"""Body masses ``BodyConfig.for_person`` accepts (kg)."""
"""Leg names, in the action's order."""
JOINTS = ("hip", "knee", "ankle")
"""Joint names per leg, in the action's order (the paper calls the ankle torque ``foot``)."""
ACTION_NAMES = ("l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot")
"""The case report's action vector, eq. (2)."""

_BODY_GROUP = 1  # shapes sharing a ShapeFilter group never collide: no self-collision


DEFAULT_HEIGHT_M = 1.63
"""Height of the person the default body is (the 0.4 m thigh is 0.245 of it, Winter's proportion)."""
DEFAULT_MASS_KG = 65.0
"""Body mass of the person the default body is (kg)."""


StandingRange = Interval(contains=0.0)
"""A joint range (low, high) in degrees, low < high, containing 0 (the standing pose)."""


@dataclass(frozen=True)
class BodyConfig:
    """Body parameters of the exoskeleton and its wearer (edit these to fit another person).

    The defaults are the lower body of a 65 kg adult (segment masses from
    Winter's anthropometric fractions: thigh 10 %, shank 4.65 %, foot 1.45 % of
    body mass) with the exoskeleton's frame and hip actuators on the pelvis, and
    the case report's 0.4 m thigh and shank. The upper body is not modelled, as
    in the case report's simulation.
    """

    thigh_length: Positive = 0.4
    """Hip-to-knee distance (m); case report Figure 1."""
    shank_length: Positive = 0.4
    """Knee-to-ankle distance (m); case report Figure 1."""
    hip_spacing: Positive = 0.2
    """Distance between the two hip points on the pelvis (m); left behind, right ahead."""
    hips_on_one_axis: Switch = False
    """True: both hip joints at the pelvis centre (a mirror-symmetric body), the hip points markers; False: the
    hip points are the joints (the case report's drawing, where every policy learned a step-to limp)."""
    pelvis_width: Positive = 0.24
    """Width of the pelvis box (m)."""
    pelvis_height: Positive = 0.08
    """Height of the pelvis box (m)."""
    ankle_height: Positive = 0.06
    """Height of the ankle joint above the sole (m)."""
    heel_length: Positive = 0.05
    """Sole length behind the ankle (m)."""
    toe_length: Positive = 0.17
    """Sole length ahead of the ankle (m)."""
    limb_radius: Positive = 0.03
    """Radius of the thigh and shank capsules (m)."""
    pelvis_mass: Positive = 15.0
    """Pelvis plus the exoskeleton's hip frame and actuators (kg)."""
    thigh_mass: Positive = 6.0
    """Mass of one thigh with its exoskeleton link (kg)."""
    shank_mass: Positive = 3.0
    """Mass of one shank with its exoskeleton link (kg)."""
    foot_mass: Positive = 1.0
    """Mass of one foot with its footplate (kg)."""
    max_hip_torque: Positive = 80.0
    """Hip actuator limit (N m): the torque of action 1.0."""
    max_knee_torque: Positive = 80.0
    """Knee actuator limit (N m)."""
    max_ankle_torque: Positive = 30.0
    """Ankle actuator limit (N m)."""
    max_hip_speed: Positive = 12.0
    """Hip actuator speed limit (rad/s): the commanded torque acts while the joint turns slower."""
    max_knee_speed: Positive = 12.0
    """Knee actuator speed limit (rad/s)."""
    max_ankle_speed: Positive = 12.0
    """Ankle actuator speed limit (rad/s)."""
    hip_range_deg: Annotated[Tuple[float, float], StandingRange] = (-30.0, 120.0)
    """Hip extension and flexion limits (degrees)."""
    knee_range_deg: Annotated[Tuple[float, float], StandingRange] = (-140.0, 0.0)
    """Knee limits (degrees); the upper limit 0 forbids hyperextension."""
    ankle_range_deg: Annotated[Tuple[float, float], StandingRange] = (-50.0, 20.0)
    """Ankle plantarflexion and dorsiflexion limits (degrees)."""
    foot_friction: Positive = 1.0
    """Friction coefficient of the soles."""
    trunk_mass: NonNegative = 0.0
    """Mass of an upper body braced rigidly to the pelvis (kg), spread along ``trunk_length`` above it; 0 (the
    default, as in the case report): no upper body, so the pelvis's 0.08 kg m^2 is all that resists the hips'
    torques."""
    trunk_length: Positive = 0.5
    """Height of that upper body above the hip axis (m)."""

    def __post_init__(self) -> None:
        validate(self)

    @classmethod
    def for_person(cls, height_m: float, mass_kg: float, base: Optional["BodyConfig"] = None,
                   **overrides: float) -> "BodyConfig":
        """The defaults (or ``base``, a body of the default 1.63 m, 65 kg person) scaled to ``height_m``, ``mass_kg``.

        Lengths scale with height (the default 0.4 m thigh is Winter's 0.245 of
        1.63 m), segment masses with body mass; the actuators' torque and speed
        limits stay: they are the exoskeleton's motors, and so does the rest of
        ``base`` (its hips on one axis or apart, say: pass a policy's own body,
        ``policy.env_config.body``, to scale the body it was trained in).
        ``overrides`` set any field afterwards.
        """
        for name, value, low, high in (("height_m", height_m, *PERSON_HEIGHT_M), ("mass_kg", mass_kg, *PERSON_MASS_KG)):
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value)
                                               and low <= value <= high):
                raise Exo2DError(f"{name} must be a person's, {low:g} to {high:g}, got {value!r}")
        base = base if base is not None else cls()
        k_length, k_mass = height_m / DEFAULT_HEIGHT_M, mass_kg / DEFAULT_MASS_KG
        lengths = ("thigh_length", "shank_length", "hip_spacing", "pelvis_width", "pelvis_height", "ankle_height",
                   "heel_length", "toe_length", "limb_radius", "trunk_length")
        masses = ("pelvis_mass", "thigh_mass", "shank_mass", "foot_mass", "trunk_mass")
        values = {name: getattr(base, name) * k_length for name in lengths}
        values.update({name: getattr(base, name) * k_mass for name in masses})
        values.update(overrides)
        return replace(base, **values)

    @property
    def standing_hip_height(self) -> float:
        """Height of the hips above the ground when standing straight (m)."""
        return self.ankle_height + self.shank_length + self.thigh_length

    @property
    def max_torques(self) -> np.ndarray:
        """Torque limits in the action's order (N m), shape (6,)."""
        per_leg = [self.max_hip_torque, self.max_knee_torque, self.max_ankle_torque]
        return np.array(per_leg * 2, dtype=np.float64)

    @property
    def max_speeds(self) -> np.ndarray:
        """Actuator speed limits in the action's order (rad/s), shape (6,)."""
        return np.array([self.max_hip_speed, self.max_knee_speed, self.max_ankle_speed] * 2, dtype=np.float64)

    @property
    def joint_ranges(self) -> np.ndarray:
        """Joint limits in the action's order (rad), shape (6, 2)."""
        per_leg = [self.hip_range_deg, self.knee_range_deg, self.ankle_range_deg]
        return np.radians(np.array(per_leg * 2, dtype=np.float64))

    @property
    def total_mass(self) -> float:
        """Mass of the whole body (kg)."""
        return self.pelvis_mass + self.trunk_mass + 2 * (self.thigh_mass + self.shank_mass + self.foot_mass)

    def foot_outline(self) -> List[Tuple[float, float]]:
        """The foot's polygon in its own frame (origin at the ankle): heel, toe, toe top, ankle, heel top (m)."""
        sole = -self.ankle_height
        return [(-self.heel_length, sole), (self.toe_length, sole), (self.toe_length, sole + 0.03), (0.0, 0.0),
                (-self.heel_length, sole + 0.04)]


class Pose(NamedTuple):
    """Where everything is, in world coordinates: what the renderer draws."""

    joints: np.ndarray
    """(2, 3, 2): per leg (left, right), per joint (hip, knee, ankle), (x, y)."""
    feet: np.ndarray
    """(2, n, 2): each foot's outline."""
    pelvis: np.ndarray
    """(4, 2): the pelvis box outline."""
    trunk: Optional[np.ndarray] = None
    """(2, 2): the upper body's base and top (``BodyConfig.trunk_mass``), None without one."""


class BodyState(NamedTuple):
    """One read of the whole body's kinematics (world frame, SI units).

    The values are plain Python floats in (nested) lists, the numbers Pymunk
    holds: the env's step works on a few dozen of them, where numpy's per-call
    cost would outweigh the arithmetic. ``np.asarray(state.joints)`` gives the
    (2, 3, 2) array; ``bodies`` is an array already.
    """

    joints: List[List[List[float]]]
    """2 x 3 x 2: hip, knee and ankle (x, y) per leg."""
    joint_angles: List[float]
    """6: joint angles (rad), action order."""
    joint_velocities: List[float]
    """6: joint angular velocities (rad/s), action order."""
    pelvis_position: List[float]
    """2: pelvis centre (x, y)."""
    pelvis_angle: float
    """Pelvis angle (rad), wrapped to [-pi, pi)."""
    pelvis_velocity: List[float]
    """2: pelvis centre velocity (m/s)."""
    pelvis_angular_velocity: float
    """Pelvis angular velocity (rad/s)."""
    finite: bool
    """False when any body's state is NaN or infinite."""
    max_angular_speed: float
    """Angular speed of the fastest-spinning body (rad/s)."""
    foot_angles: List[float]
    """2: absolute angle of each foot (rad)."""
    bodies: np.ndarray
    """(7, 6): x, y (origin), angle, vx, vy (centre of mass) and angular velocity of every segment."""


def _rotate(v: Tuple[float, float], angle: float) -> pymunk.Vec2d:
    return pymunk.Vec2d(*v).rotated(angle)


class Biped:
    """The seven bodies and their joints, built standing on the ground in a Pymunk space.

    Args:
        space: the space to add the bodies to.
        config: body parameters.
        joint_angles: initial joint angles (rad) in the action's order.
        ground_height: the ground height under a point x, used to put the lowest
            point of the soles on the ground.
        x: initial pelvis x (m).

    Written against Pymunk's public API. ``exo2d.chipmunk.FastBiped`` is the
    same body with its read-outs and setters calling Chipmunk directly (the
    same numbers, faster); the env uses it unless ``exo2d.chipmunk.FAST`` is
    False.
    """

    def __init__(
        self,
        space: pymunk.Space,
        config: BodyConfig,
        joint_angles: Sequence[float],
        ground_height: Callable[[float], float],
        x: float = 0.0,
    ) -> None:
        self.config = config
        c = config
        shape_filter = pymunk.ShapeFilter(group=_BODY_GROUP)

        def new_body(shape_factory: Callable[[pymunk.Body], pymunk.Shape], mass: float) -> pymunk.Body:
            body = pymunk.Body()
            shape = shape_factory(body)
            shape.mass = mass
            shape.filter = shape_filter
            shape.friction = c.foot_friction
            self._shapes.append(shape)
            self._bodies.append(body)
            return body

        self._shapes: List[pymunk.Shape] = []
        self._bodies: List[pymunk.Body] = []
        self.pelvis = new_body(lambda b: pymunk.Poly.create_box(b, (c.pelvis_width, c.pelvis_height)), c.pelvis_mass)
        self.pelvis.position = (x, ground_height(x) + c.standing_hip_height)
        self.trunk_ends = ((0.0, c.pelvis_height / 2), (0.0, c.trunk_length))
        """The upper body's segment on the pelvis (pelvis coordinates), base then top; drawn only with a trunk mass."""
        if c.trunk_mass > 0:  # a second shape on the pelvis body: Pymunk adds its mass, moment and centre of mass
            trunk = pymunk.Segment(self.pelvis, *self.trunk_ends, c.pelvis_height / 2)
            trunk.mass, trunk.filter, trunk.friction = c.trunk_mass, shape_filter, c.foot_friction
            self._shapes.append(trunk)
        self.hip_markers = ((-c.hip_spacing / 2, 0.0), (c.hip_spacing / 2, 0.0))
        """The case report's two hip points on the pelvis (pelvis coordinates), left and right."""
        self.hip_anchors = ((0.0, 0.0), (0.0, 0.0)) if c.hips_on_one_axis else self.hip_markers
        """Where the hip joints sit on the pelvis (pelvis coordinates), left and right."""
        self.thighs: List[pymunk.Body] = []
        self.shanks: List[pymunk.Body] = []
        self.feet: List[pymunk.Body] = []
        self.foot_shapes: List[pymunk.Poly] = []
        foot_outline = c.foot_outline()
        self._foot_outline = np.array(foot_outline)
        self._foot_vertices = [(float(x), float(y)) for x, y in foot_outline]
        angles = [float(a) for a in joint_angles]
        for leg in range(2):
            hip_angle, knee_angle, ankle_angle = angles[3 * leg: 3 * leg + 3]
            thigh = new_body(lambda b: pymunk.Segment(b, (0, 0), (0, -c.thigh_length), c.limb_radius), c.thigh_mass)
            thigh.angle = hip_angle
            thigh.position = self.pelvis.local_to_world(self.hip_anchors[leg])
            shank = new_body(lambda b: pymunk.Segment(b, (0, 0), (0, -c.shank_length), c.limb_radius), c.shank_mass)
            shank.angle = thigh.angle + knee_angle
            shank.position = thigh.position + _rotate((0, -c.thigh_length), thigh.angle)
            foot = new_body(lambda b: pymunk.Poly(b, foot_outline), c.foot_mass)
            foot.angle = shank.angle + ankle_angle
            foot.position = shank.position + _rotate((0, -c.shank_length), shank.angle)
            self.thighs.append(thigh)
            self.shanks.append(shank)
            self.feet.append(foot)
            self.foot_shapes.append(self._shapes[-1])

        # Lower (or raise) the whole body rigidly so that the lowest sole point
        # is 1 mm above the ground.
        clearance = min(
            v.y - ground_height(v.x)
            for shape in self.foot_shapes
            for v in (shape.body.local_to_world(p) for p in shape.get_vertices())
        )
        for body in self._bodies:
            body.position += (0.0, 0.001 - clearance)

        # Per joint, in the action's order: a pivot, its range of motion, a motor and a brake spring.
        self._joints: List[Tuple[pymunk.Body, pymunk.Body]] = []
        self.motors: List[pymunk.SimpleMotor] = []
        self.springs: List[pymunk.DampedRotarySpring] = []
        self._limits: List[pymunk.RotaryLimitJoint] = []
        constraints: List[pymunk.Constraint] = []
        ranges = c.joint_ranges
        for leg in range(2):
            links = [
                (self.pelvis, self.thighs[leg], self.hip_anchors[leg]),
                (self.thighs[leg], self.shanks[leg], (0, -c.thigh_length)),
                (self.shanks[leg], self.feet[leg], (0, -c.shank_length)),
            ]
            for j, (parent, child, anchor) in enumerate(links):
                low, high = ranges[3 * leg + j]
                motor = pymunk.SimpleMotor(parent, child, -float(c.max_speeds[3 * leg + j]))
                motor.max_force = 0.0
                spring = pymunk.DampedRotarySpring(parent, child, 0.0, 0.0, 0.0)
                limit = pymunk.RotaryLimitJoint(parent, child, low, high)
                constraints += [pymunk.PivotJoint(parent, child, anchor, (0, 0)), limit, motor, spring]
                self._limits.append(limit)
                self.motors.append(motor)
                self.springs.append(spring)
                self._joints.append((parent, child))
        self._torques = [0.0] * 6  # what set_torques last commanded (NaN: set_servos drove the motor since)
        self._max_forces = [0.0] * 6  # each motor's max_force now
        self._speeds = c.max_speeds.tolist()
        # Per joint, the rows of its parent and child segments in the bodies' state (the order of self._bodies).
        self._links = [(self._bodies.index(parent), self._bodies.index(child)) for parent, child in self._joints]
        self._foot_rows = [self._bodies.index(foot) for foot in self.feet]
        space.add(*self._bodies, *self._shapes, *constraints)
        self.space = space
        # Per joint, a function setting one property of its motor or spring (motor.max_force = value, ...).
        self._set_max_force = self._setters(self.motors, "max_force")
        self._set_rate = self._setters(self.motors, "rate")
        self._set_rest_angle = self._setters(self.springs, "rest_angle")
        self._set_stiffness = self._setters(self.springs, "stiffness")
        self._set_damping = self._setters(self.springs, "damping")
        self.masses = np.array([b.mass for b in self._bodies])
        self.moments = np.array([b.moment for b in self._bodies])
        self._centres = np.array([tuple(b.center_of_gravity) for b in self._bodies])

    def _setters(self, constraints: Sequence[pymunk.Constraint], name: str) -> List[Callable[[float], None]]:
        """Per constraint, a function setting its float property ``name`` (Pymunk's public API)."""
        return [partial(setattr, constraint, name) for constraint in constraints]

    # -- actuation ---------------------------------------------------------------------------

    def set_torques(self, torques: Sequence[float]) -> None:
        """Make each joint's motor push with torque ``t`` (N m, action order) until changed.

        ``t`` acts +t on the child segment and -t on its parent. Each motor is a
        Pymunk ``SimpleMotor`` driving the joint towards its speed limit in the
        direction of ``t`` with at most ``|t|``: a torque source up to the
        actuator's speed, as BipedalWalker's motors are. The torque holds through
        every physics substep with no Python in the loop.
        """
        cache = self._torques
        for j, torque in enumerate(torques):
            previous = cache[j]
            if torque != previous:
                self._set_max_force[j](abs(torque))
                self._max_forces[j] = abs(torque)
                if (torque >= 0) != (previous >= 0):
                    # SimpleMotor drives child.w - parent.w towards -rate.
                    self._set_rate[j](-self._speeds[j] if torque >= 0 else self._speeds[j])
                cache[j] = torque

    def set_servos(self, rates: Sequence[float], max_torques: Sequence[float]) -> None:
        """Drive each joint at angular velocity ``rates`` (rad/s, action order) with at most ``max_torques`` (N m).

        The position-controlled actuator of ``action_mode="position"``: the env
        sets the rate from the angle error every control step.
        """
        for j, (rate, limit) in enumerate(zip(rates, max_torques)):
            self._set_rate[j](-float(rate))  # SimpleMotor drives child.w - parent.w towards -rate
            if limit != self._max_forces[j]:
                self._set_max_force[j](float(limit))
                self._max_forces[j] = limit
            self._torques[j] = math.nan  # the torque cache no longer describes the motor

    def push(self, speed_mps: float) -> None:
        """Change every segment's forward speed by ``speed_mps`` (m/s): a shove of the whole body, its joints' speeds
        kept (as legged_gym's pushes set a robot's base velocity)."""
        for body in self._bodies:
            vx, vy = body.velocity
            body.velocity = (vx + speed_mps, vy)

    def hold(self, leg: int, angles: Sequence[float], stiffness: Sequence[float], damping: Sequence[float]) -> None:
        """Hold leg ``leg`` (0 left, 1 right) at joint ``angles`` (hip, knee, ankle; rad) with springs.

        ``stiffness`` (N m/rad) and ``damping`` (N m s/rad) are given per joint.
        """
        for j in range(3):  # cffi takes any number with __float__ (numpy's too)
            k = 3 * leg + j
            self._set_rest_angle[k](angles[j])
            self._set_stiffness[k](stiffness[j])
            self._set_damping[k](damping[j])

    def release(self, leg: int) -> None:
        """Stop holding leg ``leg``: its joints move only under their motors."""
        for k in range(3 * leg, 3 * leg + 3):
            self._set_stiffness[k](0.0)
            self._set_damping[k](0.0)

    # -- read-outs ---------------------------------------------------------------------------

    def state(self) -> BodyState:
        """Read every body once and derive the joints' positions, angles and velocities."""
        raw = self._read_bodies()  # (7, 6): x, y, angle, vx, vy, angular velocity
        rows = raw.tolist()
        finite = math.isfinite(sum(map(sum, rows))) or bool(np.isfinite(raw).all())  # a finite sum has no NaN or inf
        pelvis = rows[0]
        # Thigh, shank and foot origins are at the hip, the knee and the ankle.
        left = [row[0:2] for row in rows[1:4]]
        right = [row[0:2] for row in rows[4:7]]
        return BodyState(
            joints=[left, right],
            joint_angles=[rows[child][2] - rows[parent][2] for parent, child in self._links],
            joint_velocities=[rows[child][5] - rows[parent][5] for parent, child in self._links],
            pelvis_position=pelvis[0:2],
            pelvis_angle=(pelvis[2] + math.pi) % (2 * math.pi) - math.pi,
            pelvis_velocity=pelvis[3:5],
            pelvis_angular_velocity=pelvis[5],
            finite=finite,
            max_angular_speed=max([abs(row[5]) for row in rows]) if finite else math.inf,
            foot_angles=[rows[row][2] for row in self._foot_rows],
            bodies=raw,
        )

    def _read_bodies(self) -> np.ndarray:
        """x, y (origin), angle, vx, vy (centre of mass) and angular velocity of every body, shape (7, 6)."""
        return np.array([(*b.position, b.angle, *b.velocity, b.angular_velocity) for b in self._bodies])

    def hip_points(self, state: BodyState) -> List[List[float]]:
        """World (x, y) of the case report's two hip points in ``state``, left and right.

        With the hips apart these are the hip joints; on one axis, the markers
        ``hip_spacing`` apart on the pelvis (the joints would give no angle).
        """
        if not self.config.hips_on_one_axis:
            return [state.joints[0][0], state.joints[1][0]]
        x, y = state.pelvis_position
        angle = state.pelvis_angle
        cos, sin = math.cos(angle), math.sin(angle)
        return [[x + cos * dx - sin * dy, y + sin * dx + cos * dy] for dx, dy in self.hip_markers]

    def reward_frame(self, state: BodyState, ground_y: float) -> Tuple[List[List[List[float]]], List[List[float]]]:
        """The joints (per leg: hip, knee, ankle) and the case report's two hip points of ``state``, as [x, y] in the
        reward's frame: y = 0 at the standing hip height above ground at ``ground_y`` (so a standing ankle is at
        -(thigh + shank))."""
        offset = ground_y + self.config.standing_hip_height
        points = [[[x, y - offset] for x, y in leg] for leg in state.joints]
        if self.config.hips_on_one_axis:
            return points, [[x, y - offset] for x, y in self.hip_points(state)]
        return points, [points[0][0], points[1][0]]  # the hip points are the hip joints

    def sole_heights(self, state: BodyState) -> List[float]:
        """World height of each foot's lowest point (m) in ``state``, left and right."""
        heights = []
        for leg, angle in zip(state.joints, state.foot_angles):
            sin, cos = math.sin(angle), math.cos(angle)
            heights.append(leg[2][1] + min([sin * x + cos * y for x, y in self._foot_vertices]))
        return heights

    def centres_of_mass(self, state: BodyState) -> np.ndarray:
        """World centre of mass of every segment in ``state``, shape (7, 2)."""
        angle = state.bodies[:, 2]
        sin, cos = np.sin(angle), np.cos(angle)
        cx, cy = self._centres[:, 0], self._centres[:, 1]
        return state.bodies[:, 0:2] + np.stack([cos * cx - sin * cy, sin * cx + cos * cy], axis=1)

    def sole_spans(self, state: BodyState) -> np.ndarray:
        """World (heel x, toe x) of each foot's sole in ``state``, shape (2, 2)."""
        return self.sole_ends(state)[:, :, 0]

    def sole_ends(self, state: BodyState) -> np.ndarray:
        """World (x, y) of each foot's heel and toe on its sole in ``state``, shape (2, 2, 2): foot, (heel, toe),
        (x, y)."""
        ends = self._foot_outline[:2]
        sin, cos = np.sin(state.foot_angles)[:, None], np.cos(state.foot_angles)[:, None]
        ankles = np.asarray(state.joints)[:, 2]
        x = ankles[:, 0:1] + cos * ends[:, 0] - sin * ends[:, 1]
        y = ankles[:, 1:2] + sin * ends[:, 0] + cos * ends[:, 1]
        return np.stack([x, y], axis=2)

    def motor_impulses(self) -> List[float]:
        """The impulse (N m s) each joint's actuator applied in the last physics step, action order."""
        return [motor.impulse for motor in self.motors]

    def set_ankle_stops(self, low: float, high: float) -> Tuple[float, float]:
        """Move both ankles' stops towards (``low``, ``high``) (rad), as far as each ankle allows now: a stop never
        closes past where its joint is (that would kick it), so a narrower range takes hold as each ankle comes back
        inside it. Returns the range the two ankles' stops now span (the lower low, the higher high), for the caller
        to call again until it is the asked one."""
        held = []
        for leg in range(2):
            limit = self._limits[3 * leg + 2]
            parent, child = self._joints[3 * leg + 2]
            angle = child.angle - parent.angle
            limit.min, limit.max = min(low, angle), max(high, angle)
            held.append((limit.min, limit.max))
        return min(h[0] for h in held), max(h[1] for h in held)

    def ankle_stops(self) -> Tuple[Tuple[float, float], Tuple[float, float]]:
        """Each ankle's stops (low, high) now (rad), left then right."""
        return tuple((self._limits[3 * leg + 2].min, self._limits[3 * leg + 2].max) for leg in range(2))

    def joint_angles(self) -> np.ndarray:
        """Joint angles (rad) in the action's order, shape (6,)."""
        return np.array([child.angle - parent.angle for parent, child in self._joints])

    def foot_contacts(self) -> Tuple[List[float], List[float]]:
        """Per foot (left, right): 1.0 where it touches the ground (else 0.0), and its slip speed (m/s).

        The slip speed is the mean horizontal speed of the sole at its contact
        points: rolling over the heel or the toe does not slip, sliding does.
        """
        contacts, slip = [0.0, 0.0], [0.0, 0.0]
        for i, foot in enumerate(self.feet):
            speeds = contact_speeds(foot)
            if speeds:
                contacts[i] = 1.0
                slip[i] = sum(speeds) / len(speeds)
        return contacts, slip

    def pose(self) -> Pose:
        """The world outline of every segment, for drawing."""
        feet = np.array([[shape.body.local_to_world(v) for v in shape.get_vertices()] for shape in self.foot_shapes])
        pelvis = np.array([self.pelvis.local_to_world(v) for v in self._shapes[0].get_vertices()])
        trunk = (np.array([self.pelvis.local_to_world(v) for v in self.trunk_ends]) if self.config.trunk_mass > 0
                 else None)
        return Pose(np.asarray(self.state().joints), feet, pelvis, trunk)


_CTRL_C = {signal.SIGINT}
_CAN_DEFER_SIGNALS = hasattr(signal, "pthread_sigmask")  # POSIX; Windows has no signal masks


def contact_speeds(body: pymunk.Body) -> List[float]:
    """The horizontal speed of ``body`` at each of its contact points of the last physics step (m/s)."""
    speeds: List[float] = []
    kept: List[BaseException] = []

    def collect(arbiter: pymunk.Arbiter) -> None:
        try:
            for point in arbiter.contact_point_set.points:
                speeds.append(abs(body.velocity_at_world_point(point.point_a).x))
        except BaseException as error:  # Pymunk would print and drop it: raised after the readout
            kept.append(error)

    # Pymunk calls ``collect`` from C, where a Ctrl-C's KeyboardInterrupt would be printed and
    # dropped: Ctrl-C waits until the readout is done. The mask holds it back in this thread; a
    # signal sent to the process can still be taken by another thread (numpy's or torch's) and
    # raised here, so anything raised inside ``collect`` is kept and raised after.
    # The mask is read before Ctrl-C is blocked: a KeyboardInterrupt raised as the block call
    # returns would otherwise leave Ctrl-C blocked for good (and in every process started after).
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, ()) if _CAN_DEFER_SIGNALS else None
    try:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_BLOCK, _CTRL_C)
        body.each_arbiter(collect)
    finally:
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    if kept:
        raise kept[0]
    return speeds
