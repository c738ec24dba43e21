"""Still poses: put the biped in a posture, score it with the case report's reward, draw it.

For the reward gallery (the case report's Figures 2-3) and for students who want
to ask "what does the reward say about *this* posture?" without running physics.
"""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np
import pymunk

from .body import ACTION_NAMES, LEGS, Biped, BodyConfig, Pose
from .errors import Exo2DError
from .reward import RewardConfig, RewardTerms, reward_terms
from .terrain import Terrain


def posed_biped(joint_angles: Sequence[float], body: BodyConfig = BodyConfig()) -> Tuple[Biped, Terrain]:
    """A biped at ``joint_angles`` (rad, action order), its lowest sole point on level ground, at rest."""
    angles = np.asarray(joint_angles, dtype=float)
    if angles.shape != (6,) or not np.isfinite(angles).all():
        raise Exo2DError(f"joint_angles must be 6 finite numbers {list(ACTION_NAMES)}, got {joint_angles!r}")
    terrain = Terrain()
    space = pymunk.Space()
    course = terrain.course()
    course.add_to(space)
    return Biped(space, body, angles, course.height_at), terrain


def pose_terms(joint_angles: Sequence[float], moving_leg: str = "right", body: BodyConfig = BodyConfig(),
               reward: RewardConfig = RewardConfig()) -> Tuple[RewardTerms, Pose]:
    """The case report's six terms for a still posture (R_forward is 0: nothing moved), and the pose to draw."""
    if moving_leg not in LEGS:
        raise Exo2DError(f"moving_leg must be 'left' or 'right', got {moving_leg!r}")
    biped, _ = posed_biped(joint_angles, body)
    state = biped.state()
    points, (hip_left, hip_right) = biped.reward_frame(state, 0.0)
    leg = points[LEGS.index(moving_leg)]
    terms = reward_terms(leg[0], leg[1], leg[2], leg[0][0], hip_left, hip_right, reward)
    return terms, biped.pose()


def draw_pose(joint_angles: Sequence[float], moving_leg: str = "right", caption: Optional[str] = None,
              body: BodyConfig = BodyConfig(), reward: RewardConfig = RewardConfig()) -> np.ndarray:
    """A frame (H x W x 3 uint8) of the posture with its reward terms."""
    from .render import BipedRenderer

    terms, pose = pose_terms(joint_angles, moving_leg, body, reward)
    renderer = BipedRenderer()
    try:
        text = caption if caption is not None else f"moving leg: {moving_leg}   R = {terms.total:+.1f}"
        return renderer.draw(pose, Terrain(), terms=terms, caption=text)
    finally:
        renderer.close()
