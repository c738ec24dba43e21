"""Fast paths into the Chipmunk library under Pymunk, for the env's inner loop.

Pymunk wraps every Chipmunk call in Python (a property setter, a ``Space.step``
that also runs bookkeeping, an ``Arbiter`` object per contact). An env step
makes dozens of such calls, and their wrapping cost more than the physics
itself. Each reader, setter and stepper here calls Chipmunk directly through
Pymunk's own cffi ``lib`` and gives exactly the numbers the public API gives.

``exo2d.body.Biped`` is written against Pymunk's public API; ``FastBiped``
here is the same body with its read-outs and setters replaced by these. They
use Pymunk internals (the ``_space``, ``_body`` and ``_constraint`` pointers,
the experimental ``pymunk.batch`` module), so each one checks at construction
that it can, and otherwise falls back to the public API with the same result.
``exo2d.chipmunk.FAST = False`` before an env's ``reset`` makes it use the plain
``Biped`` and Pymunk's own ``Space.step`` (the tests compare the two, bit for
bit).
"""

from __future__ import annotations

from functools import lru_cache, partial
from typing import Any, Callable, List, Optional, Sequence, Tuple

import numpy as np
import pymunk

try:
    from pymunk._chipmunk import ffi as _ffi, lib as _lib
except ImportError:  # a Pymunk without its cffi module where we expect it: public API only
    _ffi = _lib = None

from .body import Biped, contact_speeds

FAST = True
"""Whether the env's body (``FastBiped``) and stepper call Chipmunk directly where they can."""


class BodyReader:
    """Reads x, y, angle, vx, vy and angular velocity of some bodies of a space as a (n, 6) array.

    Pymunk's ``pymunk.batch`` module reads every body of a space in one call
    (about 1 us against 50 us property by property). Where it is missing or
    reads something else than the properties, the reader uses the properties.
    """

    _verified: Optional[bool] = None  # whether pymunk.batch reads what the properties read (checked once)

    def __init__(self, space: pymunk.Space, bodies: Sequence[pymunk.Body]) -> None:
        self.space = space
        self.bodies = list(bodies)
        # set by _setup_batch: one Chipmunk call filling the batch buffer
        self._iterate: Optional[Callable[[], None]] = None
        if _lib is not None and BodyReader._verified is not False:
            try:
                self._setup_batch()
                batched = self._read_batch()
            except Exception:  # an interface we do not know: use the properties
                self._iterate = None
                BodyReader._verified = False
            else:
                if BodyReader._verified is None:
                    BodyReader._verified = bool(np.array_equal(batched, self._read_properties()))
                if not BodyReader._verified:
                    self._iterate = None

    @staticmethod
    @lru_cache(maxsize=None)
    def _layout() -> Tuple[Any, int, int, int, np.ndarray]:
        """pymunk.batch's flags for our fields, the float and int strides, the id's column, our six float columns."""
        import pymunk.batch as pb

        fields = pb.BodyFields
        flags = fields.BODY_ID | fields.POSITION | fields.ANGLE | fields.VELOCITY | fields.ANGULAR_VELOCITY
        layout = pb.get_body_layout(flags)
        columns = np.array([layout[fields.POSITION][0], layout[fields.POSITION][0] + 1, layout[fields.ANGLE][0],
                            layout[fields.VELOCITY][0], layout[fields.VELOCITY][0] + 1,
                            layout[fields.ANGULAR_VELOCITY][0]])
        return flags, layout.float_stride, layout.int_stride, layout[fields.BODY_ID][0], columns

    def _setup_batch(self) -> None:
        import pymunk.batch as pb

        flags, float_stride, int_stride, id_column, columns = self._layout()
        buffer = pb.Buffer()
        pb.get_space_bodies(self.space, flags, buffer)
        ids = np.frombuffer(buffer.int_buf(), dtype=np.uintp).reshape(-1, int_stride)[:, id_column]
        rows = {body_id: row for row, body_id in enumerate(ids.tolist())}
        # Flat positions of our bodies' six values in the float buffer (bodies added later come after
        # ours; none is removed).
        starts = np.array([rows[body.id] * float_stride for body in self.bodies])
        self._index = starts[:, None] + columns[None, :]
        # The argument block pb.get_space_bodies makes per call, made once.
        data = _ffi.new("pmBatchedData *")
        data.fields = flags.value
        data.floatArray = buffer._float_arr
        data.intArray = buffer._int_arr
        self._buffer, self._data = buffer, data  # kept alive here
        self._floats, self._ints = buffer._float_arr, buffer._int_arr
        self._iterate = partial(_lib.cpSpaceEachBody, self.space._space,
                                _ffi.addressof(_lib, "pmSpaceBodyGetIteratorFuncBatched"), data)
        self._view_of: Any = None  # the C array self._view shows

    def _read_batch(self) -> np.ndarray:
        floats = self._floats
        floats.num = self._ints.num = 0  # empty the buffers, as pymunk.batch.Buffer.clear() does
        self._iterate()
        if floats.arr != self._view_of:  # first read, or Chipmunk grew its array (bodies were added)
            self._view = np.frombuffer(_ffi.buffer(floats.arr, floats.max * _ffi.sizeof("cpFloat")), dtype=np.float64)
            self._view_of = floats.arr
        return self._view.take(self._index)

    def _read_properties(self) -> np.ndarray:
        return np.array([(*b.position, b.angle, *b.velocity, b.angular_velocity) for b in self.bodies])

    @property
    def fast(self) -> bool:
        """Whether the ``pymunk.batch`` path is in use."""
        return self._iterate is not None

    def read(self) -> np.ndarray:
        """The bodies' x, y, angle, vx, vy and angular velocity, shape (n, 6)."""
        return self._read_batch() if self._iterate is not None else self._read_properties()


class ContactReader:
    """Per body: whether it touches anything, and the mean horizontal speed of its surface at the contact points.

    The contacts are the body's arbiters of the last physics step (Pymunk's
    ``Body.each_arbiter``). The fast path iterates them with one cffi callback
    for the whole process, instead of a Pymunk ``Arbiter`` and
    ``ContactPointSet`` per contact.
    """

    def __init__(self, bodies: Sequence[pymunk.Body]) -> None:
        self.bodies = list(bodies)
        self._speeds: List[float] = []
        self._callback = _contact_callback() if _lib is not None else None
        if self._callback is not None:
            self._pointers = [body._body for body in self.bodies]
            self._handle = _ffi.new_handle(self._speeds)  # the callback's way back to our list

    @property
    def fast(self) -> bool:
        """Whether the direct Chipmunk path is in use."""
        return self._callback is not None

    def read(self) -> Tuple[List[float], List[float]]:
        """Per body: 1.0 where it touches something (else 0.0), and the mean slip speed there (m/s)."""
        contacts = [0.0] * len(self.bodies)
        slip = [0.0] * len(self.bodies)
        for i, body in enumerate(self.bodies):
            if self._callback is not None:
                speeds = self._speeds  # the list the callback fills
                speeds.clear()
                _lib.cpBodyEachArbiter(self._pointers[i], self._callback, self._handle)
                if _callback_errors:  # raised in the callback, kept by _keep_error
                    raise _callback_errors.pop()
            else:  # Pymunk's Body.each_arbiter
                speeds = contact_speeds(body)
            if speeds:
                contacts[i] = 1.0
                slip[i] = sum(speeds) / len(speeds)
        return contacts, slip


_callback_errors: List[BaseException] = []


def _collect_slip_speeds(body: Any, arbiter: Any, data: Any) -> None:
    """Chipmunk's per-arbiter callback: append the body's horizontal speed at each contact point to ``data``'s list."""
    points = _lib.cpArbiterGetContactPointSet(arbiter)  # point A lies on ``body``
    speeds = _ffi.from_handle(data)
    for i in range(points.count):
        speeds.append(abs(_lib.cpBodyGetVelocityAtWorldPoint(body, points.points[i].pointA).x))


def _keep_error(kind: type, value: BaseException, traceback: Any) -> None:
    """An exception in a callback from C (a Ctrl-C's KeyboardInterrupt) would be printed and dropped: keep it."""
    _callback_errors.append(value)


@lru_cache(maxsize=None)
def _contact_callback() -> Optional[Any]:
    """The cffi callback for ``cpBodyEachArbiter``, made once; None where cffi cannot make callbacks."""
    try:
        return _ffi.callback("void(cpBody *, cpArbiter *, void *)", _collect_slip_speeds, onerror=_keep_error)
    except Exception:  # no cffi callbacks on this platform (or another Pymunk): the public API
        return None


_SETTERS = {
    (pymunk.SimpleMotor, "rate"): "cpSimpleMotorSetRate",
    (pymunk.DampedRotarySpring, "rest_angle"): "cpDampedRotarySpringSetRestAngle",
    (pymunk.DampedRotarySpring, "stiffness"): "cpDampedRotarySpringSetStiffness",
    (pymunk.DampedRotarySpring, "damping"): "cpDampedRotarySpringSetDamping",
}


def float_setter(constraint: pymunk.Constraint, name: str) -> Callable[[float], None]:
    """A function setting ``constraint.<name>`` (a float property), calling Chipmunk directly where it can."""
    function = _setter_function(type(constraint), name) if _lib is not None else None
    pointer = getattr(constraint, "_constraint", None)
    if function is not None and pointer is not None:
        return partial(function, pointer)
    return partial(setattr, constraint, name)


@lru_cache(maxsize=None)
def _setter_function(kind: type, name: str) -> Optional[Callable[..., None]]:
    function = "cpConstraintSetMaxForce" if name == "max_force" else _SETTERS.get((kind, name))
    return getattr(_lib, function, None) if function is not None else None


class FastBiped(Biped):
    """``exo2d.body.Biped`` with its body read-out, contact read-out and setters calling Chipmunk directly.

    The same bodies, joints and numbers (the tests compare the two bit for bit);
    about 1.6x faster per env step. Each direct path falls back to the public
    API where the installed Pymunk does not offer it.
    """

    def __init__(self, space: pymunk.Space, *args: Any, **kwargs: Any) -> None:
        super().__init__(space, *args, **kwargs)
        self._reader = BodyReader(space, self._bodies)
        self._contact_reader = ContactReader(self.feet)

    def _setters(self, constraints: Sequence[pymunk.Constraint], name: str) -> List[Callable[[float], None]]:
        return [float_setter(constraint, name) for constraint in constraints]

    def _read_bodies(self) -> np.ndarray:
        return self._reader.read()

    def foot_contacts(self) -> Tuple[List[float], List[float]]:
        return self._contact_reader.read()


def biped_class() -> type:
    """The body the env builds: ``FastBiped``, or the plain ``Biped`` when ``FAST`` is False or Pymunk has no cffi
    lib."""
    return FastBiped if FAST and _lib is not None else Biped


class SpaceStepper:
    """Steps a Pymunk space by ``dt``, ``n`` times: ``Space.step`` with its Python bookkeeping done once per call.

    The first step goes through ``Space.step`` (it checks the bodies' masses),
    the rest straight to Chipmunk's ``cpSpaceStep``, with the space locked as
    ``Space.step`` locks it, so that what a collision callback adds or removes
    waits. Pymunk's bookkeeping (those additions and removals, post-step
    callbacks) then runs once after the ``n`` steps instead of after each.
    """

    def __init__(self, space: pymunk.Space) -> None:
        self.space = space
        self._raw = None
        internals = all(hasattr(space, name) for name in ("_space", "_locked", "_add_later", "_remove_later",
                                                         "_post_step_callbacks"))
        if FAST and _lib is not None and internals and hasattr(_lib, "cpSpaceStep"):
            self._raw = partial(_lib.cpSpaceStep, space._space)
        self._checked = False

    @property
    def fast(self) -> bool:
        """Whether steps after the first go straight to Chipmunk."""
        return self._raw is not None

    def step(self, dt: float, n: int = 1) -> None:
        """Advance the space ``n`` steps of ``dt`` seconds."""
        space = self.space
        if not self._checked or self._raw is None:  # Pymunk's own step the first time, or always
            space.step(dt)
            self._checked = True
            n -= 1
            if self._raw is None:
                for _ in range(n):
                    space.step(dt)
                return
        raw = self._raw
        space._locked = True
        try:
            for _ in range(n):
                raw(dt)
        finally:
            space._locked = False
        if space._add_later or space._remove_later or space._post_step_callbacks:
            space.step(0.0)  # Chipmunk does nothing for dt = 0; Pymunk then does what waited
