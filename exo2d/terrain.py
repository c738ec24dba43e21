"""Ground the biped walks on, kept apart from the env so new terrains slot in.

``Terrain`` is the configuration (a frozen dataclass, saved with a policy);
``Course`` is the ground of one episode built from it: sections of terrain
kinds laid end to end, to which a new section can be appended while the
walker is on its way (an activity change, HAR paper 3.2-3.3).

The kinds are the HAR paper's terrains: level ground ("flat"), stairs up,
stairs down and a slope (5 degrees, paper 3.2). Stairs and slopes begin
``feature_start_m`` after the point where they are laid, so the walker
reaches them walking, and run for ``feature_length_m``, then level off. A
section laid by ``Course.switch`` starts its stairs or slope right where it is
laid (the env lays it ``ActivityConfig.terrain_lead_m`` ahead of the front foot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Annotated, List, Optional, Tuple

import numpy as np
import pymunk

from .checks import Finite, Interval, NonNegative, Number, OneOf, Positive, validate
from .errors import Exo2DError

GROUND_COLLISION_TYPE = 1
"""Pymunk collision type of every ground shape (the body's shapes keep Pymunk's default, 0)."""

TERRAIN_KINDS = ("flat", "stairs_up", "stairs_down", "slope")
"""The ground kinds: level, stairs up, stairs down, an uphill slope."""


STAIRS_TO_STAY = 4
"""The adaptive stair curriculum (``Terrain.step_rise_increment_m``) lowers the stairs after an episode that ended
early having gained less than this many stairs of height."""

RISE_RANGE = Interval(closed=True, within=(0.0, 1.0), optional=True)
"""A curriculum of stair heights: None, or (low, high) m with 0 <= low <= high <= 1."""

RUN_RANGE = Interval(closed=True, within=(0.05, 5.0), optional=True)
"""A range of tread depths: None, or (low, high) m with 0.05 <= low <= high <= 5."""

SLOPE_RANGE = Interval(closed=True, within=(-44.0, 44.0), optional=True)
"""A range of slopes: None, or (low, high) degrees with -44 <= low <= high <= 44."""


@dataclass(frozen=True)
class Terrain:
    """The ground: its kind, friction and geometry. The default is level ground."""

    height: Finite = 0.0
    """Height of the ground where the walker starts (m, world frame)."""
    friction: NonNegative = 1.0
    """Friction coefficient of the ground (multiplied with the foot's by Pymunk)."""
    x_min: Finite = -50.0
    """Left end of the ground (m)."""
    x_max: Finite = 2000.0
    """Right end of the ground (m)."""
    kind: Annotated[str, OneOf(TERRAIN_KINDS)] = "flat"
    """One of ``TERRAIN_KINDS``."""
    feature_start_m: NonNegative = 1.0
    """Level run between the start (or an activity change) and the first stair or the slope (m)."""
    feature_length_m: Positive = 25.0
    """Length of a flight of stairs or a slope before the ground levels off (m)."""
    step_rise_m: NonNegative = 0.05
    """Height of one stair (m); low stairs, since the 2D biped has no arms or handrail."""
    step_run_m: Positive = 0.40
    """Depth of one stair's tread (m), about a stride's half at a slow walk."""
    slope_deg: Annotated[float, Number(gt=-45, lt=45)] = 5.0
    """Incline of the slope (degrees; the HAR paper's 5 degree slopes)."""
    step_rise_range_m: Annotated[Optional[Tuple[float, float]], RISE_RANGE] = None
    """Training curriculum: draw each episode's stair height uniformly from (low, high) m; None: always
    ``step_rise_m``."""
    step_rise_increment_m: Annotated[Optional[float], Number(gt=0, le=0.2, optional=True, unit="m")] = None
    """With ``step_rise_range_m``: instead of drawing the height, each env starts at the range's low end and moves
    its next stairs up by this much after an episode that ended only at its time limit, and down after one that
    ended early without gaining ``STAIRS_TO_STAY`` stairs of height (Rudin et al. 2021's game-inspired
    curriculum); None: drawn uniformly."""
    slope_range_deg: Annotated[Optional[Tuple[float, float]], SLOPE_RANGE] = None
    """Training: draw each episode's incline uniformly from (low, high) degrees, e.g. (-10, 10) for slopes up and
    down under the one "slope" activity; None: always ``slope_deg``."""
    step_run_range_m: Annotated[Optional[Tuple[float, float]], RUN_RANGE] = None
    """Training: draw each episode's tread depth uniformly from (low, high) m, as Siekmann et al. 2021 randomise
    their stairs, so that a blind policy cannot walk them by one rhythm; None: always ``step_run_m``."""

    def __post_init__(self) -> None:
        validate(self)
        if not self.x_min < self.x_max:
            raise Exo2DError(f"Terrain needs x_min < x_max, got {self.x_min!r} and {self.x_max!r}")
        if self.step_rise_increment_m is not None and self.step_rise_range_m is None:
            raise Exo2DError("Terrain.step_rise_increment_m moves the stair height within step_rise_range_m: "
                             "set that range too")

    def course(self, rng: Optional[np.random.Generator] = None, rise_m: Optional[float] = None) -> "Course":
        """A new ``Course`` of this terrain (one per episode); ``rng`` draws the stair height of a curriculum, or
        ``rise_m`` (an adaptive curriculum's height) sets it; ``rng`` also draws the incline of a slope range and
        the tread of a tread range."""
        terrain = self
        if rise_m is not None:
            terrain = replace(terrain, step_rise_m=float(rise_m), step_rise_range_m=None, step_rise_increment_m=None)
        elif self.step_rise_range_m is not None and rng is not None:
            low, high = self.step_rise_range_m
            terrain = replace(terrain, step_rise_m=float(rng.uniform(low, high)), step_rise_range_m=None)
        if self.slope_range_deg is not None and rng is not None:
            low, high = self.slope_range_deg
            terrain = replace(terrain, slope_deg=float(rng.uniform(low, high)), slope_range_deg=None)
        if self.step_run_range_m is not None and rng is not None:  # drawn last: the other draws stay as they were
            low, high = self.step_run_range_m
            terrain = replace(terrain, step_run_m=float(rng.uniform(low, high)), step_run_range_m=None)
        return Course(terrain)

    # A Terrain also answers like the course it starts, for code that only draws or measures.
    def height_at(self, x: float) -> float:
        """Surface height (m) under the point ``x`` of a course of this terrain."""
        return self.course().height_at(x)

    def profile(self, x_min: float, x_max: float) -> np.ndarray:
        """Surface polyline between ``x_min`` and ``x_max`` of a course of this terrain, for drawing."""
        return self.course().profile(x_min, x_max)


@dataclass(frozen=True)
class Section:
    """A stretch of ground of one kind, from ``x0`` (where its surface is at ``y0``) to the next section."""

    x0: float
    """Where the section begins (m)."""
    y0: float
    """Surface height at ``x0`` (m)."""
    kind: str
    """One of ``TERRAIN_KINDS``."""
    lead: float = 0.0
    """Level run from ``x0`` before its stairs or slope begin (m)."""

    def height_at(self, x: float, terrain: Terrain) -> float:
        """Surface height at ``x`` (x >= x0)."""
        d = min(x - self.x0 - self.lead, terrain.feature_length_m)
        if self.kind == "flat" or d < 0.0:
            return self.y0
        if self.kind == "slope":
            return self.y0 + d * math.tan(math.radians(terrain.slope_deg))
        stairs = min(math.floor(d / terrain.step_run_m + 1e-9) + 1,
                     math.ceil(terrain.feature_length_m / terrain.step_run_m - 1e-9))
        sign = 1.0 if self.kind == "stairs_up" else -1.0
        return self.y0 + sign * terrain.step_rise_m * stairs

    def corners(self, x1: float, terrain: Terrain) -> List[Tuple[float, float]]:
        """The surface polyline from ``x0`` to ``x1`` (vertical risers included)."""
        points = [(self.x0, self.y0)]
        start = self.x0 + self.lead
        end = min(x1, start + terrain.feature_length_m)
        if self.kind == "slope" and start < x1:
            points += [(start, self.y0), (end, self.height_at(end, terrain))]
        elif self.kind in ("stairs_up", "stairs_down") and start < x1:
            sign = 1.0 if self.kind == "stairs_up" else -1.0
            k = 0
            while start + k * terrain.step_run_m < end - 1e-9:
                x = start + k * terrain.step_run_m
                points += [(x, self.y0 + sign * terrain.step_rise_m * k),
                           (x, self.y0 + sign * terrain.step_rise_m * (k + 1))]
                k += 1
        points.append((x1, self.height_at(x1, terrain)))
        return points


class Course:
    """The ground of one episode: ``Section``s laid end to end, from ``terrain.x_min`` to ``terrain.x_max``.

    ``add_to(space)`` puts its static segments into a Pymunk space;
    ``switch(kind, x, space)`` ends the last section at ``x`` and starts a new
    one there, at the height the ground has at ``x``, so the surface stays
    continuous.
    """

    def __init__(self, terrain: Terrain) -> None:
        self.terrain = terrain
        self.sections: List[Section] = [Section(terrain.x_min, terrain.height, "flat")]
        if terrain.kind != "flat":
            self.sections.append(Section(0.0, terrain.height, terrain.kind, terrain.feature_start_m))
        self._shapes: List[List[pymunk.Shape]] = []
        self._space: pymunk.Space | None = None

    @property
    def kind(self) -> str:
        """Kind of the last section (the one ahead of the walker)."""
        return self.sections[-1].kind

    def _section_at(self, x: float) -> Section:
        for section in reversed(self.sections):
            if x >= section.x0:
                return section
        return self.sections[0]

    def height_at(self, x: float) -> float:
        """Surface height (m) under the point ``x``."""
        section = self._section_at(x)
        return section.y0 if section.kind == "flat" else section.height_at(x, self.terrain)

    def _ends(self) -> List[float]:
        return [s.x0 for s in self.sections[1:]] + [self.terrain.x_max]

    def profile(self, x_min: float, x_max: float) -> np.ndarray:
        """Surface polyline between ``x_min`` and ``x_max`` as an (n, 2) array, for drawing."""
        points: List[Tuple[float, float]] = [(x_min, self.height_at(x_min))]
        for section, end in zip(self.sections, self._ends()):
            if end < x_min or section.x0 > x_max:
                continue
            points += [p for p in section.corners(min(end, x_max), self.terrain) if x_min < p[0] < x_max]
        points.append((x_max, self.height_at(x_max)))
        return np.array(points)

    def _segments(self, index: int) -> List[pymunk.Shape]:
        section, end = self.sections[index], self._ends()[index]
        corners = section.corners(end, self.terrain)
        shapes = []
        for a, b in zip(corners[:-1], corners[1:]):
            if a == b:
                continue
            shape = pymunk.Segment(self._space.static_body, a, b, 0.0)
            shape.friction = self.terrain.friction
            shape.collision_type = GROUND_COLLISION_TYPE
            shapes.append(shape)
        self._space.add(*shapes)
        return shapes

    def add_to(self, space: pymunk.Space) -> None:
        """Add the ground's static shapes to ``space``."""
        self._space = space
        self._shapes = [self._segments(i) for i in range(len(self.sections))]

    def switch(self, kind: str, x: float) -> None:
        """Lay ground of ``kind`` from ``x`` on (its first stair, or the slope, right there)."""
        if kind not in TERRAIN_KINDS:
            raise Exo2DError(f"terrain kind must be one of {', '.join(TERRAIN_KINDS)}, got {kind!r}")
        if not self.sections[-1].x0 < x < self.terrain.x_max:
            raise Exo2DError(f"a new section must start after the last one ({self.sections[-1].x0} m), got x = {x}")
        section = Section(float(x), self.height_at(x), kind)
        self.sections.append(section)
        if self._space is not None:
            self._space.remove(*self._shapes[-1])
            self._shapes[-1] = self._segments(len(self.sections) - 2)
            self._shapes.append(self._segments(len(self.sections) - 1))
