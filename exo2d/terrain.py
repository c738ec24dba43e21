"""Ground the biped walks on, kept apart from the env so new terrains slot in."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List

import numpy as np
import pymunk

#: Pymunk collision type of every ground shape (used to tell foot contacts).
GROUND_COLLISION_TYPE = 1


@dataclass(frozen=True)
class FlatTerrain:
    """Level ground at height ``height`` (m) with Coulomb ``friction``."""

    height: float = 0.0
    """Ground surface height (m, world frame)."""
    friction: float = 1.0
    """Friction coefficient of the ground (multiplied with the foot's by Pymunk)."""
    x_min: float = -50.0
    """Left end of the ground (m)."""
    x_max: float = 2000.0
    """Right end of the ground (m)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise ValueError(f"FlatTerrain.friction must be a finite number >= 0, got {self.friction!r}")
        if not self.x_min < self.x_max:
            raise ValueError(f"FlatTerrain needs x_min < x_max, got {self.x_min!r} and {self.x_max!r}")

    def height_at(self, x: float) -> float:
        """Surface height (m) under the point ``x``."""
        return self.height

    def add_to(self, space: pymunk.Space) -> List[pymunk.Shape]:
        """Add the ground's static shapes to ``space`` and return them."""
        ground = pymunk.Segment(space.static_body, (self.x_min, self.height), (self.x_max, self.height), 0.0)
        ground.friction = self.friction
        ground.collision_type = GROUND_COLLISION_TYPE
        space.add(ground)
        return [ground]

    def profile(self, x_min: float, x_max: float) -> np.ndarray:
        """Surface polyline between ``x_min`` and ``x_max`` as an (n, 2) array, for drawing."""
        return np.array([[x_min, self.height], [x_max, self.height]])
