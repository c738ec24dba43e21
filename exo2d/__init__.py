"""exo2d: learn biped / exoskeleton gait control with reinforcement learning.

``import exo2d`` registers the environment ``exo2d/Exo2D-v0`` with Gymnasium.
Heavy libraries (torch, Stable-Baselines3, scikit-learn, matplotlib) are imported
only by the modules that need them.
"""

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

ENV_ID = "exo2d/Exo2D-v0"
"""Gymnasium id of :class:`exo2d.env.Exo2DEnv`."""

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="exo2d.env:Exo2DEnv")

__all__ = ["ENV_ID", "__version__"]
