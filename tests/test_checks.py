"""Every config field declares what it accepts (``exo2d.checks``), and a bad value is refused by name."""

import dataclasses
import math
import re

import pytest

from exo2d.activity import ActivityConfig, Emphasis
from exo2d.baseline import PDConfig
from exo2d.body import BodyConfig
from exo2d.checks import checks_of
from exo2d.compare import CompareConfig
from exo2d.env import EnvConfig
from exo2d.errors import Exo2DError
from exo2d.har import WindowConfig
from exo2d.har_reward import HARRewardConfig
from exo2d.har_stream import StreamConfig
from exo2d.presets import PPOConfig
from exo2d.reward import RewardConfig
from exo2d.shaping import GaitConfig
from exo2d.terrain import Terrain

CONFIGS = (ActivityConfig, Emphasis, PDConfig, BodyConfig, CompareConfig, EnvConfig, WindowConfig, HARRewardConfig,
           StreamConfig, PPOConfig, RewardConfig, GaitConfig, Terrain)
CHECKED_IN_POST_INIT = {("ActivityConfig", "emphasis"), ("ActivityConfig", "gaits"),
                        ("ActivityConfig", "run_up_policy"), ("ActivityConfig", "run_up_legs"),
                        ("ActivityConfig", "ankle_ranges"),
                        ("PDConfig", "modes"), ("EnvConfig", "max_speed_mps"),
                        ("CompareConfig", "adaptation_schedule"), ("CompareConfig", "course")}
"""Fields whose rule ties them to a table or another config (checked in ``__post_init__`` instead)."""
IN_THE_USERS_WORDS = (WindowConfig, CompareConfig, PPOConfig)
"""Settings typed at the command line: named without the class (``--window``: "the window (samples)")."""


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_field_declares_its_check(cls):
    checked = {name for name, _, _ in checks_of(cls)}
    in_post_init = {n for c, n in CHECKED_IN_POST_INIT if c == cls.__name__}
    unchecked = {f.name for f in dataclasses.fields(cls)} - checked - in_post_init
    assert not unchecked


@pytest.mark.parametrize("cls, name", [(cls, name) for cls in CONFIGS for name, _, _ in checks_of(cls)],
                         ids=lambda x: getattr(x, "__name__", x))
@pytest.mark.parametrize("bad", [math.nan, math.inf, "a", True], ids=["nan", "inf", "text", "bool"])
def test_a_bad_value_is_refused_naming_the_field(cls, name, bad):
    default = getattr(cls(), name)
    if isinstance(default, bool) and bad is True:
        pytest.skip("True is a good value for a switch")
    with pytest.raises(Exo2DError, match=rf" must be .*, got {re.escape(repr(bad))}$") as caught:
        cls(**{name: bad})
    named = f"{cls.__name__}.{name}" in str(caught.value) or cls in IN_THE_USERS_WORDS
    assert named, str(caught.value)


@pytest.mark.parametrize("kwargs", [
    {"residual_range_rad": math.nan}, {"servo_gain": math.inf}, {"min_speed_mps": math.inf},
    {"min_speed_grace_s": math.nan}, {"min_speed_grace_s": -5}, {"max_episode_seconds": 1e12},
    {"terrain": Terrain(kind="stairs_up"), "control_hz": -30.0},
])
def test_values_that_used_to_pass_are_refused(kwargs):
    with pytest.raises(Exo2DError, match="EnvConfig"):
        EnvConfig(**kwargs)


def test_terrain_refuses_text_and_nan_with_our_error():
    with pytest.raises(Exo2DError, match="Terrain.friction must be a finite number >= 0, got 'a'"):
        Terrain(friction="a")
    with pytest.raises(Exo2DError, match="Terrain.height"):
        Terrain(height=math.nan)


def test_command_line_settings_are_named_in_the_users_words():
    with pytest.raises(Exo2DError, match=r"^the window \(samples\) must be a whole number >= 2, got 1$"):
        WindowConfig(window=1)
    with pytest.raises(Exo2DError, match=r"^episodes must be a whole number >= 1, got 0$"):
        CompareConfig(episodes=0)


def test_good_values_of_other_number_types_are_accepted():
    import numpy as np

    assert WindowConfig(window=np.int64(64)).window == 64
    assert BodyConfig(thigh_length=np.float32(0.45)).thigh_length == pytest.approx(0.45)
    assert Terrain(step_rise_range_m=[0.0, 0.1]).step_rise_range_m == [0.0, 0.1]
