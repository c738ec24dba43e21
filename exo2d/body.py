"""The Pymunk model of the six-joint lower-limb exoskeleton, in the sagittal plane.

Seven rigid bodies: a pelvis carrying the two hips ``hip_spacing`` apart (so the
case report's hip inclination angle is the pelvis tilt), and per leg a thigh, a
shank and a foot, joined by pivot joints at hip, knee and ankle. SI units; x
forward, y up, angles counter-clockwise positive.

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
from dataclasses import asdict, dataclass, replace
from typing import Callable, List, NamedTuple, Sequence, Tuple

import numpy as np
import pymunk

LEGS = ("left", "right")
"""Leg names, in the action's order."""
JOINTS = ("hip", "knee", "ankle")
"""Joint names per leg, in the action's order (the paper calls the ankle torque ``foot``)."""
ACTION_NAMES = ("l_hip", "l_knee", "l_foot", "r_hip", "r_knee", "r_foot")
"""The case report's action vector, eq. (2)."""

_BODY_GROUP = 1  # shapes sharing a ShapeFilter group never collide: no self-collision
_CTRL_C = {signal.SIGINT}
_CAN_DEFER_SIGNALS = hasattr(signal, "pthread_sigmask")  # POSIX; Windows has no signal masks


DEFAULT_HEIGHT_M = 1.63
"""Height of the person the default body is (the 0.4 m thigh is 0.245 of it, Winter's proportion)."""
DEFAULT_MASS_KG = 65.0
"""Body mass of the person the default body is (kg)."""


@dataclass(frozen=True)
class BodyConfig:
    """Body parameters of the exoskeleton and its wearer (edit these to fit another person).

    The defaults are the lower body of a 65 kg adult (segment masses from
    Winter's anthropometric fractions: thigh 10 %, shank 4.65 %, foot 1.45 % of
    body mass) with the exoskeleton's frame and hip actuators on the pelvis, and
    the case report's 0.4 m thigh and shank. The upper body is not modelled, as
    in the case report's simulation.
    """

    thigh_length: float = 0.4
    """Hip-to-knee distance (m); case report Figure 1."""
    shank_length: float = 0.4
    """Knee-to-ankle distance (m); case report Figure 1."""
    hip_spacing: float = 0.2
    """Distance between the two hip joints on the pelvis (m); left hip behind, right hip ahead."""
    pelvis_width: float = 0.24
    """Width of the pelvis box (m)."""
    pelvis_height: float = 0.08
    """Height of the pelvis box (m)."""
    ankle_height: float = 0.06
    """Height of the ankle joint above the sole (m)."""
    heel_length: float = 0.05
    """Sole length behind the ankle (m)."""
    toe_length: float = 0.17
    """Sole length ahead of the ankle (m)."""
    limb_radius: float = 0.03
    """Radius of the thigh and shank capsules (m)."""
    pelvis_mass: float = 15.0
    """Pelvis plus the exoskeleton's hip frame and actuators (kg)."""
    thigh_mass: float = 6.0
    """Mass of one thigh with its exoskeleton link (kg)."""
    shank_mass: float = 3.0
    """Mass of one shank with its exoskeleton link (kg)."""
    foot_mass: float = 1.0
    """Mass of one foot with its footplate (kg)."""
    max_hip_torque: float = 80.0
    """Hip actuator limit (N m): the torque of action 1.0."""
    max_knee_torque: float = 80.0
    """Knee actuator limit (N m)."""
    max_ankle_torque: float = 30.0
    """Ankle actuator limit (N m)."""
    max_hip_speed: float = 12.0
    """Hip actuator speed limit (rad/s): the commanded torque acts while the joint turns slower."""
    max_knee_speed: float = 12.0
    """Knee actuator speed limit (rad/s)."""
    max_ankle_speed: float = 12.0
    """Ankle actuator speed limit (rad/s)."""
    hip_range_deg: Tuple[float, float] = (-30.0, 120.0)
    """Hip extension and flexion limits (degrees)."""
    knee_range_deg: Tuple[float, float] = (-140.0, 0.0)
    """Knee limits (degrees); the upper limit 0 forbids hyperextension."""
    ankle_range_deg: Tuple[float, float] = (-50.0, 20.0)
    """Ankle plantarflexion and dorsiflexion limits (degrees)."""
    foot_friction: float = 1.0
    """Friction coefficient of the soles."""

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if name.endswith("_range_deg"):
                ok = (
                    isinstance(value, (tuple, list))
                    and len(value) == 2
                    and all(isinstance(v, (int, float)) and math.isfinite(v) for v in value)
                    and value[0] < value[1]
                )
                if not ok:
                    raise ValueError(f"BodyConfig.{name} must be (low, high) degrees with low < high, got {value!r}")
                if not value[0] <= 0.0 <= value[1]:
                    raise ValueError(f"BodyConfig.{name} must contain 0 (the standing pose), got {value!r}")
            elif isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
                raise ValueError(f"BodyConfig.{name} must be a finite number > 0, got {value!r}")

    @classmethod
    def for_person(cls, height_m: float, mass_kg: float, **overrides: float) -> "BodyConfig":
        """The defaults scaled to a person of ``height_m`` and ``mass_kg`` (the defaults are 1.63 m, 65 kg).

        Lengths scale with height (the default 0.4 m thigh is Winter's 0.245 of
        1.63 m), segment masses with body mass; the actuators' torque and speed
        limits stay: they are the exoskeleton's motors. ``overrides`` set any
        field afterwards.
        """
        for name, value in (("height_m", height_m), ("mass_kg", mass_kg)):
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a number > 0, got {value!r}")
        base = cls()
        k_length, k_mass = height_m / DEFAULT_HEIGHT_M, mass_kg / DEFAULT_MASS_KG
        lengths = ("thigh_length", "shank_length", "hip_spacing", "pelvis_width", "pelvis_height", "ankle_height",
                   "heel_length", "toe_length", "limb_radius")
        masses = ("pelvis_mass", "thigh_mass", "shank_mass", "foot_mass")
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
        return self.pelvis_mass + 2 * (self.thigh_mass + self.shank_mass + self.foot_mass)


class Pose(NamedTuple):
    """Where everything is, in world coordinates: what the renderer draws."""

    joints: np.ndarray
    """(2, 3, 2): per leg (left, right), per joint (hip, knee, ankle), (x, y)."""
    feet: np.ndarray
    """(2, n, 2): each foot's outline."""
    pelvis: np.ndarray
    """(4, 2): the pelvis box outline."""


class BodyState(NamedTuple):
    """One read of the whole body's kinematics (world frame, SI units)."""

    joints: np.ndarray
    """(2, 3, 2): hip, knee and ankle (x, y) per leg."""
    joint_angles: np.ndarray
    """(6,): joint angles (rad), action order."""
    joint_velocities: np.ndarray
    """(6,): joint angular velocities (rad/s), action order."""
    pelvis_position: np.ndarray
    """(2,): pelvis centre (x, y)."""
    pelvis_angle: float
    """Pelvis angle (rad), wrapped to [-pi, pi)."""
    pelvis_velocity: np.ndarray
    """(2,): pelvis centre velocity (m/s)."""
    pelvis_angular_velocity: float
    """Pelvis angular velocity (rad/s)."""
    finite: bool
    """False when any body's state is NaN or infinite."""
    max_angular_speed: float
    """Angular speed of the fastest-spinning body (rad/s)."""
    foot_angles: np.ndarray
    """(2,): absolute angle of each foot (rad)."""
    bodies: np.ndarray
    """(7, 6): x, y (origin), angle, vx, vy (centre of mass) and angular velocity of every segment."""


class BodyReader:
    """Reads x, y, angle, vx, vy and angular velocity of some bodies of a space as a (n, 6) array.

    Pymunk's ``pymunk.batch`` module reads every body of a space in one call
    (about 6 us against 50 us property by property). It is marked experimental,
    so if it is missing or its interface changed, the reader falls back to the
    bodies' properties, with the same result. ``batch=False`` forces the fallback.
    """

    def __init__(self, space: pymunk.Space, bodies: Sequence[pymunk.Body], batch: bool = True) -> None:
        self.space = space
        self.bodies = list(bodies)
        self._batch = None
        if batch:
            try:
                self._setup_batch()
                batched = self._read_batch()
            except Exception:  # an interface we do not know: use the properties
                self._batch = None
            else:
                if not np.array_equal(batched, self._read_properties()):
                    self._batch = None

    def _setup_batch(self) -> None:
        import pymunk.batch as pb

        fields = pb.BodyFields
        flags = fields.BODY_ID | fields.POSITION | fields.ANGLE | fields.VELOCITY | fields.ANGULAR_VELOCITY
        layout = pb.get_body_layout(flags)
        buffer = pb.Buffer()
        pb.get_space_bodies(self.space, flags, buffer)
        ids = np.frombuffer(buffer.int_buf(), dtype=np.uintp).reshape(-1, layout.int_stride)[:, layout[fields.BODY_ID][0]]
        rows = {body_id: row for row, body_id in enumerate(ids.tolist())}
        columns = [layout[fields.POSITION][0], layout[fields.POSITION][0] + 1, layout[fields.ANGLE][0],
                   layout[fields.VELOCITY][0], layout[fields.VELOCITY][0] + 1, layout[fields.ANGULAR_VELOCITY][0]]
        # Flat positions of our bodies' six values in the float buffer (bodies are never added later).
        index = np.array([[rows[body.id] * layout.float_stride + col for col in columns] for body in self.bodies])
        self._batch = (pb, flags, buffer, index)

    def _read_batch(self) -> np.ndarray:
        pb, flags, buffer, index = self._batch
        buffer.clear()
        pb.get_space_bodies(self.space, flags, buffer)
        return np.frombuffer(buffer.float_buf(), dtype=np.float64).take(index)

    def _read_properties(self) -> np.ndarray:
        return np.array([(*b.position, b.angle, *b.velocity, b.angular_velocity) for b in self.bodies])

    @property
    def batched(self) -> bool:
        """Whether the fast ``pymunk.batch`` path is in use."""
        return self._batch is not None

    def read(self) -> np.ndarray:
        """The bodies' x, y, angle, vx, vy and angular velocity, shape (n, 6)."""
        return self._read_batch() if self._batch is not None else self._read_properties()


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
        self.hip_anchors = ((-c.hip_spacing / 2, 0.0), (c.hip_spacing / 2, 0.0))
        self.thighs: List[pymunk.Body] = []
        self.shanks: List[pymunk.Body] = []
        self.feet: List[pymunk.Body] = []
        self.foot_shapes: List[pymunk.Poly] = []
        sole = -c.ankle_height
        foot_outline = [(-c.heel_length, sole), (c.toe_length, sole), (c.toe_length, sole + 0.03), (0.0, 0.0), (-c.heel_length, sole + 0.04)]
        self._foot_outline = np.array(foot_outline)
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
                constraints += [pymunk.PivotJoint(parent, child, anchor, (0, 0)),
                                pymunk.RotaryLimitJoint(parent, child, low, high), motor, spring]
                self.motors.append(motor)
                self.springs.append(spring)
                self._joints.append((parent, child))
        self._torques = [0.0] * 6
        self._speeds = c.max_speeds.tolist()
        self._parents = np.array([self._bodies.index(p) for p, _ in self._joints])
        self._children = np.array([self._bodies.index(ch) for _, ch in self._joints])
        space.add(*self._bodies, *self._shapes, *constraints)
        self.space = space
        self._reader = BodyReader(space, self._bodies)
        self.masses = np.array([b.mass for b in self._bodies])
        self.moments = np.array([b.moment for b in self._bodies])
        self._centres = np.array([tuple(b.center_of_gravity) for b in self._bodies])

    # -- actuation ---------------------------------------------------------------------------

    def set_torques(self, torques: Sequence[float]) -> None:
        """Make each joint's motor push with torque ``t`` (N m, action order) until changed.

        ``t`` acts +t on the child segment and -t on its parent. Each motor is a
        Pymunk ``SimpleMotor`` driving the joint towards its speed limit in the
        direction of ``t`` with at most ``|t|``: a torque source up to the
        actuator's speed, as BipedalWalker's motors are. The torque holds through
        every physics substep with no Python in the loop.
        """
        for j, torque in enumerate(torques):
            previous = self._torques[j]
            if torque != previous:
                motor = self.motors[j]
                motor.max_force = abs(torque)
                if (torque >= 0) != (previous >= 0):
                    # SimpleMotor drives child.w - parent.w towards -rate.
                    motor.rate = -self._speeds[j] if torque >= 0 else self._speeds[j]
                self._torques[j] = torque

    def set_servos(self, rates: Sequence[float], max_torques: Sequence[float]) -> None:
        """Drive each joint at angular velocity ``rates`` (rad/s, action order) with at most ``max_torques`` (N m).

        The position-controlled actuator of ``action_mode="position"``: the env
        sets the rate from the angle error every control step.
        """
        for j, (rate, limit) in enumerate(zip(rates, max_torques)):
            motor = self.motors[j]
            motor.rate = -float(rate)  # SimpleMotor drives child.w - parent.w towards -rate
            motor.max_force = float(limit)
            self._torques[j] = math.nan  # the torque cache no longer describes the motor

    def hold(self, leg: int, angles: Sequence[float], stiffness: Sequence[float], damping: Sequence[float]) -> None:
        """Hold leg ``leg`` (0 left, 1 right) at joint ``angles`` (hip, knee, ankle; rad) with springs.

        ``stiffness`` (N m/rad) and ``damping`` (N m s/rad) are given per joint.
        """
        for j in range(3):
            spring = self.springs[3 * leg + j]
            spring.rest_angle = float(angles[j])
            spring.stiffness = float(stiffness[j])
            spring.damping = float(damping[j])

    def release(self, leg: int) -> None:
        """Stop holding leg ``leg``: its joints move only under their motors."""
        for j in range(3):
            spring = self.springs[3 * leg + j]
            spring.stiffness = 0.0
            spring.damping = 0.0

    # -- read-outs ---------------------------------------------------------------------------

    def state(self) -> BodyState:
        """Read every body once and derive the joints' positions, angles and velocities."""
        raw = self._reader.read()  # (7, 6): x, y, angle, vx, vy, angular velocity
        velocity = raw[0, 3:5]
        finite = bool(np.isfinite(raw).all())
        angle, angular_velocity = raw[:, 2], raw[:, 5]
        return BodyState(
            # Thigh, shank and foot origins are at the hip, the knee and the ankle.
            joints=raw[1:, 0:2].reshape(2, 3, 2),
            joint_angles=angle[self._children] - angle[self._parents],
            joint_velocities=angular_velocity[self._children] - angular_velocity[self._parents],
            pelvis_position=raw[0, 0:2],
            pelvis_angle=float((angle[0] + math.pi) % (2 * math.pi) - math.pi),
            pelvis_velocity=velocity,
            pelvis_angular_velocity=float(angular_velocity[0]),
            finite=finite,
            max_angular_speed=float(np.abs(angular_velocity).max()) if finite else math.inf,
            foot_angles=angle[[3, 6]],
            bodies=raw,
        )

    def sole_heights(self, state: BodyState) -> np.ndarray:
        """World height of each foot's lowest point (m) in ``state``, shape (2,)."""
        xs, ys = self._foot_outline[:, 0], self._foot_outline[:, 1]
        sin, cos = np.sin(state.foot_angles), np.cos(state.foot_angles)
        return state.joints[:, 2, 1] + (sin[:, None] * xs + cos[:, None] * ys).min(axis=1)

    def centres_of_mass(self, state: BodyState) -> np.ndarray:
        """World centre of mass of every segment in ``state``, shape (7, 2)."""
        angle = state.bodies[:, 2]
        sin, cos = np.sin(angle), np.cos(angle)
        cx, cy = self._centres[:, 0], self._centres[:, 1]
        return state.bodies[:, 0:2] + np.stack([cos * cx - sin * cy, sin * cx + cos * cy], axis=1)

    def sole_spans(self, state: BodyState) -> np.ndarray:
        """World (heel x, toe x) of each foot's sole in ``state``, shape (2, 2)."""
        heel, toe = self._foot_outline[0], self._foot_outline[1]
        sin, cos = np.sin(state.foot_angles), np.cos(state.foot_angles)
        ankle_x = state.joints[:, 2, 0]
        return np.stack([ankle_x + cos * heel[0] - sin * heel[1], ankle_x + cos * toe[0] - sin * toe[1]], axis=1)

    def motor_impulses(self) -> List[float]:
        """The impulse (N m s) each joint's actuator applied in the last physics step, action order."""
        return [motor.impulse for motor in self.motors]

    def joint_angles(self) -> np.ndarray:
        """Joint angles (rad) in the action's order, shape (6,)."""
        return np.array([child.angle - parent.angle for parent, child in self._joints])

    def foot_contacts(self) -> Tuple[np.ndarray, np.ndarray]:
        """Per foot (left, right): 1.0 where it touches the ground, and its slip speed (m/s).

        The slip speed is the mean horizontal speed of the sole at its contact
        points: rolling over the heel or the toe does not slip, sliding does.
        """
        contacts = np.zeros(2)
        slip = np.zeros(2)
        # Pymunk calls ``collect`` from C, where an exception (a Ctrl-C's KeyboardInterrupt)
        # would be printed and dropped: Ctrl-C waits until the readout is done.
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, _CTRL_C) if _CAN_DEFER_SIGNALS else None
        try:
            for leg, foot in enumerate(self.feet):
                speeds: List[float] = []

                def collect(arbiter: pymunk.Arbiter) -> None:
                    for point in arbiter.contact_point_set.points:
                        speeds.append(abs(foot.velocity_at_world_point(point.point_a).x))

                foot.each_arbiter(collect)
                if speeds:
                    contacts[leg] = 1.0
                    slip[leg] = sum(speeds) / len(speeds)
        finally:
            if mask is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        return contacts, slip

    def pose(self) -> Pose:
        """The world outline of every segment, for drawing."""
        feet = np.array([[shape.body.local_to_world(v) for v in shape.get_vertices()] for shape in self.foot_shapes])
        pelvis = np.array([self.pelvis.local_to_world(v) for v in self._shapes[0].get_vertices()])
        return Pose(self.state().joints, feet, pelvis)
