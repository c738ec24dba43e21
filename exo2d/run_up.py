"""Training starts at walking speed: a trained walking policy walks each episode in, then hands over.

An expert trained from a standing start on its own terrain meets its stairs
at its own slow pace. In a wearer's errand the stairs come at walking speed,
straight after a walk (the transition course of ``exo2d compare``). ``RunUp``
gives training those starts: at every reset the ``lead`` policy walks on
flat ground, told "walk", for a time drawn from ``seconds``; then the
episode's activity begins (its ground laid ``ActivityConfig.terrain_lead_m``
ahead) and the policy in training takes over from that state, told the
activity at once or, with a label delay, told "walk" a little longer, as a
streaming HAR label arrives after the change. With ``walk_on_s`` the lead itself
walks on into the new ground for a while, told "walk", before the handover: what
a controller that follows a late label does (the walk acts until the label
comes), so the policy in training takes over where that leaves the walker. The
run-up's steps are not the episode's: their rewards and their length are left
out, but they count towards the episode's time limit and its distance.

``ActivityConfig.run_up_policy`` and ``run_up_s`` ask training for it
(``exo2d.train.make_vec_env`` wraps each env); evaluation starts at rest as
before (``EnvConfig.for_evaluation`` drops it).
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Sequence, Tuple

import gymnasium as gym
import numpy as np

from .activity import ACTIVITIES
from .errors import Exo2DError

RUN_UP_TRIES = 20
"""Run-ups in a row that may end early (the lead fell) before ``reset`` gives up with an error."""


class RunUp(gym.Wrapper):
    """Walk ``lead`` for a drawn time on flat ground at every reset, then start the episode's activity.

    Args:
        env: an ``Exo2DEnv`` (or a wrapper of one) made with activities (``ActivityConfig(activity=...)``);
            with "random", each episode's activity is drawn from its ``choices`` when the run-up ends.
        lead: the walking policy, observation -> action (``adapted_lead`` makes one act in this env).
        seconds: (low, high) s of the run-up, drawn uniformly with the env's generator.
        label_delay_s: (low, high) s drawn each episode for which, after the activity begins, the policy is
            still told "walk" (the last leg's activity with ``legs``; its mode stays that one's too): the HAR
            label's delay. (0, 0): told at once.
        share: the fraction of episodes walked in (drawn each reset); the others start at rest as without it.
        legs: more of the way after the walk, before the handover: (activity, policy, (low, high) s) legs, each
            walked by its policy on its activity's ground (laid as ``set_activity`` lays it), told that activity.
            With ``("stairs_up", climber, (3, 6))`` and the episode's activity "walk", the policy in training
            starts on the landing after a climb, as the course's third section does.
        walk_on_s: (low, high) s drawn each episode for which, after the activity begins (its ground laid), the
            run-up's last walker (the lead, or the last leg's policy) goes on, still told what it was told, before the
            handover: the late label spent by the controller it selects. (0, 0): the handover at the change.
    """

    def __init__(self, env: gym.Env, lead: Callable[[np.ndarray], np.ndarray],
                 seconds: Tuple[float, float] = (1.5, 4.0), label_delay_s: Tuple[float, float] = (0.0, 0.0),
                 share: float = 1.0,
                 legs: Sequence[Tuple[str, Callable[[np.ndarray], np.ndarray], Tuple[float, float]]] = (),
                 walk_on_s: Tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__(env)
        base = env.unwrapped
        activity = base.config.activity
        if not activity.enabled:
            raise Exo2DError("RunUp needs an env made with activities (ActivityConfig(activity=...))")
        low, high = seconds
        if not 0 < low <= high:
            raise Exo2DError(f"RunUp seconds must be (low, high) with 0 < low <= high, got {seconds!r}")
        for name, _, (leg_low, leg_high) in legs:
            if name not in ACTIVITIES:
                raise Exo2DError(f"RunUp legs: unknown activity {name!r}: expected one of {', '.join(ACTIVITIES)}")
            if not 0 < leg_low <= leg_high:
                raise Exo2DError(f"RunUp legs: a leg's seconds must be (low, high) with 0 < low <= high, got "
                                 f"{(leg_low, leg_high)!r} for {name!r}")
        if not 0 <= walk_on_s[0] <= walk_on_s[1]:
            raise Exo2DError(f"RunUp walk_on_s must be (low, high) with 0 <= low <= high, got {walk_on_s!r}")
        longest = high + sum(leg_high for _, _, (_, leg_high) in legs) + walk_on_s[1]
        if longest >= base.config.max_episode_seconds:
            raise Exo2DError(f"RunUp seconds ({longest:g} s at most, its legs included) must end before the "
                             f"episode's {base.config.max_episode_seconds} s")
        if not 0 <= label_delay_s[0] <= label_delay_s[1]:
            raise Exo2DError(f"RunUp label_delay_s must be (low, high) with 0 <= low <= high, got {label_delay_s!r}")
        if not 0.0 <= share <= 1.0:
            raise Exo2DError(f"RunUp share must be a fraction (0-1) of the episodes, got {share!r}")
        self.lead = lead
        self.share = float(share)
        self.seconds = (float(low), float(high))
        self.legs = tuple((name, policy, (float(a), float(b))) for name, policy, (a, b) in legs)
        self.label_delay_s = (float(label_delay_s[0]), float(label_delay_s[1]))
        self.walk_on_s = (float(walk_on_s[0]), float(walk_on_s[1]))
        self.run_up_s = 0.0
        """The last reset's run-up (s)."""
        self.run_up_m = 0.0
        """The distance the last reset's run-up walked (m, the env's ``distance`` at the handover)."""

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
              ) -> Tuple[np.ndarray, Dict[str, Any]]:
        base = self.env.unwrapped
        options = dict(options or {})
        activity = options.pop("activity", None) or base.config.activity.activity
        if options.get("label") is not None:
            raise Exo2DError("RunUp tells the label itself (walk, then the activity): leave out options['label']")
        if self.share < 1.0:
            self.env.reset(seed=seed)  # seeds the generator that draws whether this one is walked in
            seed = None
            if base.np_random.uniform() >= self.share:
                self.run_up_s, self.run_up_m = 0.0, 0.0
                start = {**options, "activity": activity} if activity != "random" else options
                return self.env.reset(options=start or None)
        for _ in range(RUN_UP_TRIES):
            obs, info = self.env.reset(seed=seed, options={**options, "activity": "walk"})
            seed = None  # a retry goes on with the generator seeded once
            obs, info, ended = self._follow(self.lead, obs, info, self.seconds)
            for name, policy, seconds in self.legs:
                if ended:
                    break
                base.set_activity(name)
                obs, info, ended = self._follow(policy, base.observation(), info, seconds)
            if ended:
                continue
            episode = activity
            if episode == "random":
                choices = base.config.activity.choices
                episode = choices[int(base.np_random.integers(len(choices)))]
            told = self.legs[-1][0] if self.legs else "walk"
            if self.walk_on_s[1] > 0:  # the last walker goes on into the new ground, told what it was told
                base.set_activity(episode, label=told)
                walker = self.legs[-1][1] if self.legs else self.lead
                obs, info, ended = self._follow(walker, base.observation(), info, self.walk_on_s)
            if not ended:
                self.run_up_s, self.run_up_m = base.time, base.distance
                delay = float(base.np_random.uniform(*self.label_delay_s)) if self.label_delay_s[1] > 0 else 0.0
                if delay > 0:  # the label still says what the run-up did last
                    base.set_activity(episode, label=told)
                    base.tell_label_at(base.time + delay, episode)
                else:
                    base.set_activity(episode)
                return base.observation(), info
        raise Exo2DError(f"RunUp: the run-up ended early (a fall) {RUN_UP_TRIES} times in a row: the lead policy"
                         f"{' or a leg' if self.legs else ''} does not walk in this env")

    def _follow(self, policy: Callable[[np.ndarray], np.ndarray], obs: np.ndarray, info: Dict[str, Any],
                seconds: Tuple[float, float]) -> Tuple[np.ndarray, Dict[str, Any], bool]:
        """``policy`` walks on for a time drawn from ``seconds``: the last observation and info, and whether the
        episode ended on the way (a fall)."""
        base = self.env.unwrapped
        until = base.time + float(base.np_random.uniform(*seconds))
        while base.time < until - 1e-9:
            obs, _, terminated, truncated, info = self.env.step(policy(obs))
            if terminated or truncated:
                return obs, info, True
        return obs, info, False


ADAPTABLE_FIELDS = ("residual_range_rad", "clock_rate_action")
"""The action settings a run-up walker may have narrower than the env it walks in: its actions are rescaled."""


class AdaptedLead:
    """A walking policy acting in an env with more observation entries (a terrain scan, a longer memory) or a wider
    residual range or clock-rate action than its own: it reads its own entries, by name, and each action is
    rescaled to ask for the joint offsets (rad) and clock rate it asked for in its own env."""

    def __init__(self, policy: Any, env_config: Any) -> None:
        from .env import observation_names

        names = list(observation_names(env_config))
        own = list(policy.info["observation_names"])
        self.policy = policy
        self.index = None if own == names else [names.index(name) for name in own]
        trained = policy.env_config
        scale = [trained.residual_range_rad / env_config.residual_range_rad] * 6
        if env_config.clock_rate_action > 0:
            scale.append(trained.clock_rate_action / env_config.clock_rate_action)
        self.scale = None if all(k == 1.0 for k in scale) else np.array(scale)

    @property
    def folder(self) -> Any:
        """Where the walker was loaded from."""
        return self.policy.folder

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation)
        action = self.policy(obs if self.index is None else obs[self.index])
        return action if self.scale is None else np.clip(action, -1.0, 1.0) * self.scale


def adapted_lead(folder: str, env_config: Any, who: str = "the run-up policy", label: str = "walk") -> Any:
    """The walker in ``folder`` made to act in ``env_config``'s env (``AdaptedLead``), refused, naming the setting,
    where its actions would mean something else there: another body, control, gait or mode, an observation entry
    the env has not, or a residual range or clock-rate action wider than the env's."""
    from .distill import check_expert
    from .env import observation_names
    from .policies import load_policy

    policy = load_policy(folder)  # in its own env: its own observation layout
    trained, env_names = policy.env_config, set(observation_names(env_config))
    missing = [name for name in policy.info["observation_names"] if name not in env_names]
    if missing:
        raise Exo2DError(f"{who} ({policy.folder}) reads {missing[0]!r}, which this env's observation has not")
    if trained.action_mode != "residual" and trained.residual_range_rad != env_config.residual_range_rad:
        raise Exo2DError(f"{who} ({policy.folder}) was trained with another residual_range_rad than this env: "
                         f"{trained.residual_range_rad!r} there, {env_config.residual_range_rad!r} here")
    for name in ADAPTABLE_FIELDS:
        theirs, ours = getattr(trained, name), getattr(env_config, name)
        if theirs > ours or (theirs == 0) != (ours == 0):
            raise Exo2DError(f"{who} ({policy.folder}) was trained with a {name} this env cannot rescale to: "
                             f"{theirs!r} there, {ours!r} here (it may be wider here, not narrower, nor 0 on one side)")
    check_expert(label, policy, env_config, who=who, ignore=ADAPTABLE_FIELDS)
    return AdaptedLead(policy, env_config)


def load_lead(env_config: Any, lead: Optional[str] = None) -> Any:
    """``lead`` (default ``env_config.activity.run_up_policy``) made to act in that env (``adapted_lead``)."""
    return adapted_lead(lead or env_config.activity.run_up_policy, env_config)


def load_legs(env_config: Any, legs: Optional[Sequence[Tuple[str, str, Tuple[float, float]]]] = None
              ) -> Tuple[Tuple[str, Any, Tuple[float, float]], ...]:
    """``legs`` (default ``env_config.activity.run_up_legs``) with each leg's policy made to act in that env as the
    lead is."""
    return tuple((name, adapted_lead(folder, env_config, who=f"the run-up's {name} policy", label=name), seconds)
                 for name, folder, seconds in (env_config.activity.run_up_legs if legs is None else legs))


def run_up_env(env: gym.Env, env_config: Any) -> RunUp:
    """``env`` wrapped in the ``RunUp`` its config asks for (``ActivityConfig.run_up_policy``, ``run_up_s``,
    ``run_up_label_delay_s``, ``run_up_share``, ``run_up_legs``, ``run_up_walk_on_s``)."""
    a = env_config.activity
    return RunUp(env, load_lead(env_config), a.run_up_s, a.run_up_label_delay_s, a.run_up_share,
                 load_legs(env_config), a.run_up_walk_on_s)
