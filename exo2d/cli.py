"""The ``exo2d`` command: a thin layer over the library's functions.

Every subcommand imports what it needs when it runs, so ``exo2d --help`` stays
fast and never imports torch, Stable-Baselines3 or scikit-learn. A problem with
the user's input ends with a one-line message on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import List, Optional

from . import __version__
from .errors import Exo2DError


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _seconds_or_zero(text: str) -> float:
    """An argparse type: 0 (off) or a number of seconds > 0."""
    return 0.0 if text.strip() in ("0", "0.0") else _positive_float(text)


def _cmd_render(args: argparse.Namespace) -> int:
    from .outputs import check_file
    from .rollout import render_gif

    check_file(args.out)
    model, config = args.model, None
    if args.on is not None:  # one row of the comparison: its stairs or slope, the activity told as there
        from pathlib import Path

        from .compare import CompareConfig, row_config
        from .policies import BUNDLED, load_policy

        if not Path(args.model).exists() and args.model not in BUNDLED:
            raise Exo2DError(f"--on needs a trained policy (a training folder or one of {', '.join(BUNDLED)}), "
                             f"got {args.model!r}")
        model = load_policy(args.model, trust=args.trust)
        terrain = CompareConfig(stair_rise_m=args.stair_rise, stair_run_m=args.stair_run, slope_deg=args.slope)
        config = row_config(model, args.on, args.seconds, terrain)
    episode = render_gif(model, args.out, seconds=args.seconds, seed=args.seed, config=config, trust=args.trust)
    end = "fell" if episode.terminated else "did not fall"
    seconds = episode.infos[-1]["time"] if episode.infos else 0.0
    print(f"wrote {args.out}: {len(episode.frames)} frames, {seconds:.1f} s, "
          f"distance {episode.distance:+.2f} m, return {episode.total_reward:.1f}, {end}")
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from .outputs import check_file
    from .plots import gait_figure, reward_figure
    from .rollout import roll_out

    check_file(args.out)
    episode = roll_out(args.model, seconds=args.seconds, seed=args.seed, trust=args.trust)
    seconds = episode.infos[-1]["time"] if episode.infos else 0.0
    end = "fell" if episode.terminated else "did not fall"
    draw = gait_figure if args.kind == "gait" else reward_figure
    draw(episode.infos, args.out, title=f"{args.model}: {seconds:.1f} s from seed {args.seed}, {end}")
    print(f"wrote {args.out}: the {args.kind} of {seconds:.1f} s, distance {episode.distance:+.2f} m, {end}")
    return 0


def _whole_number(minimum: int, what: str = ""):
    """An argparse type: a whole number >= ``minimum``, refused with one line naming it."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {minimum}{what}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected a whole number >= {minimum}{what}, got {text!r}")
        return value

    return parse


_seed = _whole_number(0, " (a seed)")
_positive_int = _whole_number(1)


def _cmd_train(args: argparse.Namespace) -> int:
    import json

    from . import fast_path
    from .presets import get_preset, with_ppo_settings, with_settings

    preset = get_preset(args.preset)
    if args.set or args.ppo:
        if args.resume:
            raise Exo2DError("a resumed run keeps its own settings: leave out " + ("--set" if args.set else "--ppo"))
        preset = with_settings(preset, args.set or [])  # a bad setting is refused before torch is even imported
        preset = with_ppo_settings(preset, args.ppo or [])
    from .train import bundled_stand_in, check_out_folder, copy_bundled_result, resume_point, train
    out = args.out or f"runs/{preset.name}"
    steps = args.steps if args.steps is not None else preset.total_timesteps
    what = "resuming" if args.resume else "training"
    body = None
    if args.height is not None or args.mass is not None:
        from .body import DEFAULT_HEIGHT_M, DEFAULT_MASS_KG, BodyConfig

        body = BodyConfig.for_person(args.height or DEFAULT_HEIGHT_M, args.mass or DEFAULT_MASS_KG,
                                     base=preset.env_config().body)
        what += f" a {body.thigh_length + body.shank_length:.2f} m leg, {body.total_mass:.1f} kg body:"
    check_out_folder(out, args.resume)  # before announcing the run
    if fast_path.enabled() and not args.resume:  # EXO2D_FAST=1: a bundled result, or a few thousand steps
        source = bundled_stand_in(preset, seed=args.seed, body=body, init_from=args.init_from)
        if source is not None:
            copy_bundled_result(source, out)
            made = json.loads((source / "preset.json").read_text())
            print(f"{fast_path.VARIABLE}=1: copied the bundled {made['preset']!r} policy ({made['total_timesteps']:,} "
                  f"steps on this env, seed {made['seed']}) into {out} instead of training {steps:,} steps; unset "
                  f"{fast_path.VARIABLE} to train it yourself")
            return 0
        print(f"{fast_path.VARIABLE}=1: no bundled policy is this training's result; training "
              f"{fast_path.STEPS:,} of its {steps:,} steps (a quick check, not a walker)")
        steps = min(steps, fast_path.STEPS)
    print(f"{what} preset {preset.name!r} for {steps:,} steps into {out} (Ctrl-C saves and stops)")
    point = resume_point(out) if args.resume else None
    if point is not None and point != Path(out):
        print(f"  from its last checkpoint, {point.name}: the run was stopped before it could save")
    result = train(preset, out, steps=steps, seed=args.seed, n_envs=args.n_envs, resume=args.resume,
                   progress_bar=not args.no_progress, body=body, init_from=args.init_from,
                   checkpoints=args.checkpoints)
    state = "interrupted at" if result.interrupted else "trained"
    print(f"{state} {result.steps:,} steps in {result.wall_s:.0f} s; wrote {out}/policy.zip, progress.csv, "
          f"learning_curve.png, training.gif and checkpoints/")
    if result.checkpoints:  # short deterministic rollouts, not the learning curve's training episodes
        print("  checkpoints (one deterministic rollout each; the learning curve averages training episodes):")
    for c in result.checkpoints:
        end = " (fell)" if c.get("fell") else ""
        speed = c["distance_m"] / c["seconds"] if c.get("seconds") else float("nan")
        print(f"  {c['steps']:>9,} steps: {c['distance_m']:+6.2f} m in {c.get('seconds', 0):.1f} s, "
              f"{speed:+.2f} m/s{end}  {c['gif']}")
    return 130 if result.interrupted else 0


def _low_high(text: str, option: str, example: str, unit: str = "s") -> tuple:
    """LOW,HIGH numbers from an option's text, or an error naming the option."""
    try:
        low, high = (float(x) for x in text.split(","))
    except ValueError:
        raise Exo2DError(f"{option}: expected LOW,HIGH in {unit} (e.g. {example}), got {text!r}") from None
    return low, high


def _cmd_distill(args: argparse.Namespace) -> int:
    from .distill import DistillConfig, distill, mixed_env

    experts = {"walk": args.walk, "stairs_up": args.stairs_up, "stairs_down": args.stairs_down, "slope": args.slope}
    low, high = _low_high(args.rise_range, "--rise-range", "0.12,0.18", unit="m")
    config = DistillConfig(iterations=args.iterations, steps_per_iteration=args.steps, epochs=args.epochs,
                           seed=args.seed, told=not args.no_label, blind_residual_range_rad=args.residual_range)
    delay = _low_high(args.label_delay, "--label-delay", "0.3,0.8")
    walk_first = _low_high(args.walk_first, "--walk-first", "0.7,4")
    env_config = mixed_env(experts, rise_range_m=(low, high), slope_deg=args.slope_deg, period_s=args.period,
                           mode_blend_s=args.mode_blend, first_label_s=args.first_label, ankle_modes=args.ankle_modes,
                           change_label_delay_s=delay, walk_first_s=walk_first,
                           walk_first_share=args.walk_first_share)
    print(f"distilling {', '.join(f'{k}: {v}' for k, v in experts.items())} into {args.out} "
          "(Ctrl-C writes the student so far)")
    result = distill(experts, env_config, args.out, start_from=args.start_from, config=config,
                     progress=lambda line: print("  " + line, flush=True))
    state = "interrupted after" if result.interrupted else "distilled in"
    print(f"{state} {len(result.iterations)} iterations; wrote {args.out}/policy.zip, normalize.json and preset.json")
    return 130 if result.interrupted else 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    import json

    from . import gait
    from .policies import load_policy

    policy = load_policy(args.model, trust=args.trust)
    overrides = {"max_episode_seconds": args.seconds} if args.seconds else {}
    env = policy.make_env(**overrides)
    if not args.json:  # the heading first, so a long evaluation shows it has started
        print(f"{args.model}: {args.episodes} episodes of up to {env.config.max_episode_seconds:g} s", flush=True)
    result = gait.evaluate(policy, env, episodes=args.episodes, seed=args.seed)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"  distance {result['mean_distance_m']:.2f} m, speed {result['mean_speed_mps']:.2f} m/s, fall rate "
          f"{result['fall_rate']:.0%}, episode {result['mean_episode_s']:.1f} s, return {result['mean_return']:.1f}")
    print(f"  steps {result['step_frequency_hz']:.2f}/s, foot slip {100 * result['foot_slip_m_per_step']:.1f} cm per "
          f"step, swing clearance {100 * result['swing_clearance_m']:.1f} cm")
    print("  " + gait.describe_symmetry(result))
    print("  mean reward terms per step: " + ", ".join(f"{k} {v:+.2f}" for k, v in result["reward_terms"].items()))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from .outputs import check_file
    from .rollout import render_gif

    check_file(args.out)
    episode = render_gif("walk", args.out, seconds=args.seconds, seed=args.seed)
    print(f"wrote {args.out}: the bundled 'walk' policy, {episode.infos[-1]['time']:.1f} s, "
          f"distance {episode.distance:+.2f} m")
    return 0


def _window_sizes(text: str) -> List[int]:
    try:
        sizes = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected window sizes like 64,128,256, got {text!r}") from None
    if not sizes or min(sizes) < 2:
        raise argparse.ArgumentTypeError(f"expected window sizes of at least 2 samples, got {text!r}")
    return sizes


def _cmd_har_make_data(args: argparse.Namespace) -> int:
    from .imu import make_dataset
    from .outputs import check_folder

    check_folder(args.out_dir)
    paths = make_dataset(args.out_dir, subjects=args.subjects, seed=args.seed, seconds=args.seconds)
    print(f"wrote {len(paths)} CSV files to {args.out_dir} ({args.seconds:g} s of each of 5 "
          "activities per subject, 50 Hz)")
    return 0


def _cmd_har_train(args: argparse.Namespace) -> int:
    from . import har
    from .outputs import check_file, check_folder

    check_file(args.out)
    if args.report:
        check_folder(args.report)
    recordings = har.load_recordings(args.data, rate_hz=args.rate)
    windows = har.segment(recordings, har.WindowConfig(args.rate, args.window, args.overlap))
    print(f"{len(recordings)} files, {len(windows)} windows of {args.window} samples "
          f"({windows.config.seconds:.2f} s, {args.overlap:.0%} overlap)")
    held_out_model, result = har.evaluate(windows, args.classifier, args.split, seed=args.seed)
    print(result.summary())
    model = har.train_model(windows, args.classifier, args.split, seed=args.seed)
    model.save(args.out)
    print(f"wrote {args.out}: {args.classifier} refitted on all {len(windows)} windows "
          f"(the scores above are from the held-out {args.split} split)")
    if args.report:
        written = har.write_report(args.report, windows, model, result, args.split, seed=args.seed)
        print(f"wrote the report to {args.report}: {', '.join(p.name for p in written)}")
    return 0


def _cmd_har_evaluate(args: argparse.Namespace) -> int:
    import json

    from . import har

    model = har.HARModel.load(args.model, trust=args.trust)
    recordings = har.load_recordings(args.data, rate_hz=model.windows.rate_hz)
    result = har.evaluate_model(model, recordings)
    print(json.dumps(result.to_dict(), indent=2) if args.json else result.summary())
    return 0


def _cmd_har_predict(args: argparse.Namespace) -> int:
    from . import har

    model = har.HARModel.load(args.model, trust=args.trust)
    recording = har.read_csv(args.file, rate_hz=model.windows.rate_hz, require_activity=False)
    print("start_s\tend_s\tactivity")
    for start, end, label in model.predict_recording(recording):
        print(f"{start:.2f}\t{end:.2f}\t{label}")
    return 0


def _cmd_har_sweep(args: argparse.Namespace) -> int:
    from . import har

    from .har_stream import StreamConfig

    recordings = har.load_recordings(args.data, rate_hz=args.rate)
    stream = None if args.hop == 0 else StreamConfig(hop_s=args.hop, votes=args.votes)
    rows = har.window_sweep(recordings, args.windows, args.classifier, args.split, seed=args.seed,
                            rate_hz=args.rate, overlap=args.overlap, stream=stream)
    print(har.sweep_table(rows))
    return 0


COMPARE_GROUND = {"stair_rise": ("stair_rise_m", "M", "rise of each stair"),
                  "stair_run": ("stair_run_m", "M", "tread of each stair"),
                  "slope": ("slope_deg", "DEG", "incline of the slope")}
"""The options of exo2d compare's ground (``--stair-rise`` ...): the ``CompareConfig`` field each sets (checked
there), its metavar and help."""
SHIPPED_SCHEDULES = {"sample": "har_schedule.csv", "transition": "har_transition.csv"}
"""The IMU schedules shipped in exo2d/data (``exo2d.imu.make_schedule`` of DEFAULT_ and TRANSITION_SCHEDULE)."""


def _cmd_har_walk(args: argparse.Namespace) -> int:
    from .har import HARModel
    from .har_loop import har_walk, load_schedule
    from .outputs import check_file
    from .policies import har_model_path, load_policy

    if args.gif:
        check_file(args.gif)
    compared = None
    if args.compared:  # the comparison's ground, checked before any work
        from .compare import CompareConfig

        compared = CompareConfig(**{field: getattr(args, option) for option, (field, _, _) in COMPARE_GROUND.items()
                                    if getattr(args, option) is not None})
    elif any(getattr(args, option) is not None for option in COMPARE_GROUND):
        raise Exo2DError("--stair-rise, --stair-run and --slope go with --compared")
    # The CSV first, the models (and torch with them) after: a bad CSV is reported in a second, not after 10.
    schedule = args.schedule
    if schedule in SHIPPED_SCHEDULES:
        from pathlib import Path

        schedule = Path(__file__).resolve().parent / "data" / SHIPPED_SCHEDULES[schedule]
    recording = load_schedule(schedule)  # at 50 Hz: the times of a file without a time column
    har_path = har_model_path(args.har or "svm")
    model = HARModel.load(har_path, trust=args.trust) if args.labels == "har" else None
    if model is not None and model.windows.rate_hz != 50.0:  # a model of another rate: those times at its rate
        recording = load_schedule(schedule, rate_hz=model.windows.rate_hz)
    policy = load_policy(args.policy, trust=args.trust)
    if not policy.env_config.activity.enabled:
        raise Exo2DError(f"{args.policy}: this policy was trained without activities; use one trained with "
                         f"'--preset har-walk' or 'terrains' (bundled: har-walk, terrains, stairs)")
    stream = None
    if args.hop:
        from .har_stream import StreamConfig

        stream = StreamConfig(hop_s=args.hop, votes=args.votes)
    result = har_walk(policy, recording, model, labels=args.labels, gif=args.gif, seed=args.seed, seconds=args.seconds,
                      frame_every=args.frame_every, stream=stream, compared=compared)
    print(f"{args.policy} through {schedule}: {result.summary()}")
    shown = result.events
    if stream is not None:  # a label every hop: show where it changes
        shown = [e for k, e in enumerate(result.events) if k == 0 or e.predicted != result.events[k - 1].predicted]
        print(f"  (streamed every {stream.hop_s:g} s, a vote of {stream.votes}; the {len(shown)} changes of label:)")
    for e in shown:
        mark = "" if e.predicted == e.true else "   <- wrong"
        print(f"  t = {e.time_s:5.2f} s  window {e.window_start_s:5.2f}-{e.time_s:5.2f} s  HAR: "
              f"{e.predicted:12s} true: {e.true}{mark}")
    if args.gif:
        print(f"wrote {args.gif}: {result.frames} frames")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    import json
    import math

    from . import fast_path
    from .compare import CompareConfig, compare, default_har_model, load_controllers, markdown_tables
    from .har import HARModel
    from .outputs import check_file, write_text
    from .policies import har_model_path

    if args.out:
        check_file(args.out)
    episodes = args.episodes
    if fast_path.enabled() and episodes > fast_path.EPISODES:
        print(f"{fast_path.VARIABLE}=1: {fast_path.EPISODES} episodes per controller and activity instead of "
              f"{episodes} (a quick check; unset {fast_path.VARIABLE} for the full comparison)", file=sys.stderr)
        episodes = fast_path.EPISODES
    config = CompareConfig(episodes=episodes, seconds=args.seconds, seed=args.seed, stair_rise_m=args.stair_rise,
                           stair_run_m=args.stair_run, slope_deg=args.slope, hop_s=args.hop or None,
                           votes=args.votes, terrain_lead_m=args.terrain_lead)
    controllers = load_controllers(args.rl, args.har_rl)
    har = args.har or default_har_model(config)
    model = HARModel.load(har_model_path(har))
    progress = None if args.json else (lambda line: print(line, file=sys.stderr))
    result = compare(controllers, config, har_model=model, progress=progress)
    result["models"] = {"rl": str(args.rl), "har-rl": str(args.har_rl), "har": str(har)}
    tables = markdown_tables(result)
    if args.out:
        write_text(args.out, tables + "\n")
    if args.json:
        def clean(value):
            return None if isinstance(value, float) and not math.isfinite(value) else value

        print(json.dumps({"rows": [{k: clean(v) for k, v in r.items()} for r in result["rows"]],
                          "adaptation": [{k: clean(v) for k, v in a.items()} for a in result["adaptation"]],
                          "course": [{k: clean(v) for k, v in c.items()} for c in result["course"]],
                          "config": result["config"], "models": result["models"]}, indent=2))
    else:
        print(tables)
    return 0


def _add_compare_ground(parser: argparse.ArgumentParser, when: str = "", defaults: bool = True) -> None:
    """``--stair-rise``, ``--stair-run`` and ``--slope``: the ground of exo2d compare's rows, its defaults
    ``CompareConfig``'s. ``when`` starts each help (the flag they go with); ``defaults=False`` leaves them None
    (the caller's own ground unless given)."""
    from .compare import CompareConfig  # light: no physics, no torch

    ground = CompareConfig()
    for option, (field, metavar, what) in COMPARE_GROUND.items():
        flag, value = "--" + option.replace("_", "-"), getattr(ground, field)
        shown = f"{value:.2f}" if metavar == "M" else f"{value:g}"
        if not defaults:
            shown = f"exo2d compare's, {shown}"
        parser.add_argument(flag, type=float, default=value if defaults else None, metavar=metavar,
                            help=f"{when}{what} (default: {shown})")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``exo2d`` command."""
    parser = argparse.ArgumentParser(
        prog="exo2d",
        description="Teach biped / exoskeleton gait control with reinforcement learning.",
    )
    parser.add_argument("--version", action="version", version=f"exo2d {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    model_help = ("a training folder (or its policy.zip), a bundled policy (walk, case-report, har-walk, terrains, "
                  "stairs, stairs-blind), or random / zero")
    trust = ("Model files run no code when loaded; files saved by an older exo2d are pickles, which could, and "
             "load only with --trust.")

    train = sub.add_parser("train", help="train a PPO policy (gamma = 1) and draw its progress",
                           description="Train a PPO policy with a preset; Ctrl-C saves and stops, --resume continues.")
    train.add_argument("--preset", default="walk", help="case-report, walk, quick, har-walk "
                                                        "or terrains (default: walk)")
    train.add_argument("--steps", type=_positive_int, help="env steps in all (default: the preset's budget)")
    train.add_argument("--seed", type=_seed, help="seed of the run (default: 0; a resumed run keeps its own)")
    train.add_argument("--n-envs", type=_positive_int, help="envs stepped together (default: the preset's; the "
                                                            "minibatch shrinks to the rollout if it must)")
    train.add_argument("--out", metavar="DIR", help="training folder (default: runs/PRESET)")
    train.add_argument("--set", action="append", metavar="FIELD=VALUE",
                       help="change one env setting of the preset, e.g. reward.c_forward=20 or min_speed_mps=null "
                            "(repeat for more; each is recorded in preset.json)")
    train.add_argument("--ppo", action="append", metavar="FIELD=VALUE",
                       help="change one PPO setting of the preset, e.g. gamma=0.99 or learning_rate=1e-4 (repeat "
                            "for more; each is recorded in preset.json)")
    train.add_argument("--checkpoints", type=_positive_int, metavar="N",
                       help="checkpoints to save along the way, each with a GIF (default: the preset's)")
    train.add_argument("--resume", action="store_true", help="continue the policy in DIR up to --steps")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument("--init-from", metavar="MODEL",
                       help="start from this policy's weights (a training folder or bundled "
                            "policy) instead of random ones")
    train.add_argument("--height", type=_positive_float, metavar="M",
                       help="train for a person this tall (m; the default body is 1.63 m): lengths scale")
    train.add_argument("--mass", type=_positive_float, metavar="KG",
                       help="train for a person this heavy (kg; the default is 65 kg): segment masses scale")
    train.set_defaults(func=_cmd_train)

    distill = sub.add_parser("distill", help="one policy, told the label (or not), from an expert policy per activity",
                             description="Fit one student policy to an expert per activity (exo2d.distill: DAgger) "
                                         "in an env of every activity, the stairs experts' modes and ranges of "
                                         "stairs and slopes; Ctrl-C writes the student so far.")
    for name in ("walk", "stairs-up", "stairs-down", "slope"):
        distill.add_argument(f"--{name}", required=True, metavar="MODEL", help=f"the {name} expert (a training "
                                                                                 "folder or bundled policy)")
    distill.add_argument("--out", required=True, metavar="DIR", help="the student's training folder")
    distill.add_argument("--start-from", metavar="MODEL", help="the student's first weights (default: the walk "
                                                               "expert; DIR itself goes on from there)")
    distill.add_argument("--iterations", type=_positive_int, default=6, help="DAgger iterations (default: 6)")
    distill.add_argument("--steps", type=_positive_int, default=60_000, help="env steps per iteration "
                                                                             "(default: 60000)")
    distill.add_argument("--epochs", type=_positive_int, default=20, help="passes over the data per iteration "
                                                                          "(default: 20)")
    distill.add_argument("--seed", type=_seed, default=0, help="seed (default: 0)")
    distill.add_argument("--rise-range", default="0.12,0.18", metavar="LOW,HIGH",
                         help="stair heights drawn each episode (m; default: 0.12,0.18)")
    distill.add_argument("--slope-deg", type=_positive_float, default=10.0,
                         help="slopes drawn from -this to +this (degrees; default: 10)")
    distill.add_argument("--period", type=_seconds_or_zero, default=0.0, metavar="SECONDS",
                         help="a new activity every SECONDS within an episode (default: 0, one an episode)")
    distill.add_argument("--mode-blend", type=_seconds_or_zero, metavar="SECONDS",
                         help="how fast a new label's mode blends in (default: as the walk expert's env)")
    distill.add_argument("--first-label", type=_seconds_or_zero, default=0.0, metavar="SECONDS",
                         help="each episode starts told walk for SECONDS, as before a HAR model's first window "
                              "(default: 0)")
    distill.add_argument("--walk-first", default="0,0", metavar="LOW,HIGH",
                         help="each episode walks LOW-HIGH s first, then stairs up, stairs down or a slope begins "
                              "as a change does (default: 0,0, one activity from the start)")
    distill.add_argument("--walk-first-share", type=float, default=1.0, metavar="FRACTION",
                         help="with --walk-first: the fraction of episodes walked first, the others starting in "
                              "their activity (default: 1)")
    distill.add_argument("--label-delay", default="0,0", metavar="LOW,HIGH",
                         help="with --period or --walk-first: each change told a drawn LOW-HIGH s late, as a "
                              "streamed HAR label (default: 0,0, at once)")
    distill.add_argument("--no-label", action="store_true",
                         help="a student not told the activity (compare's rl): no label in its observation, no "
                              "gait mode; the same experts teach it")
    distill.add_argument("--ankle-modes", action="store_true",
                         help="an expert trained on another ankle range brings it as its label's ankle stops (an "
                              "exoskeleton's mode; ActivityConfig.ankle_ranges) instead of being refused")
    distill.add_argument("--residual-range", type=_positive_float, metavar="RAD",
                         help="with --no-label: the student's residual action range (rad; default: the env's)")
    distill.set_defaults(func=_cmd_distill)

    evaluate = sub.add_parser("evaluate", help="measure a policy's gait", description=trust)
    evaluate.add_argument("model", metavar="MODEL", help=model_help.replace(", or random / zero", ""))
    evaluate.add_argument("--episodes", type=_positive_int, default=5)
    evaluate.add_argument("--seconds", type=_positive_float, help="episode length (default: the training env's)")
    evaluate.add_argument("--seed", type=_seed, default=0, help="seed of the first episode (then seed + 1, ...)")
    evaluate.add_argument("--json", action="store_true", help="print the measures as JSON")
    evaluate.add_argument("--trust", action="store_true", help="allow an old pickled model file (it could run code)")
    evaluate.set_defaults(func=_cmd_evaluate)

    demo = sub.add_parser("demo", help="a GIF of the bundled walker, no training")
    demo.add_argument("--out", default="demo.gif")
    demo.add_argument("--seconds", type=_positive_float, default=10.0)
    demo.add_argument("--seed", type=_seed, default=0)
    demo.set_defaults(func=_cmd_demo)

    render = sub.add_parser("render", help="roll a policy out and write a GIF",
                            description="Roll a policy out in exo2d/Exo2D-v0 and write a GIF of it. " + trust)
    render.add_argument("model", metavar="MODEL", help=model_help)
    render.add_argument("--out", default="walk.gif", help="GIF to write (default: walk.gif)")
    render.add_argument("--seconds", type=_positive_float, default=10.0, help="simulated seconds (default: 10)")
    render.add_argument("--seed", type=_seed, default=0, help="seed of the reset and of the random policy (default: 0)")
    render.add_argument("--trust", action="store_true", help="allow an old pickled model file (it could run code)")
    from .compare import COMPARE_ACTIVITIES as COMPARE_ROWS  # light: no physics, no torch

    render.add_argument("--on", choices=COMPARE_ROWS, metavar="ROW",
                        help=f"draw it on a row of exo2d compare: {', '.join(COMPARE_ROWS)} (default: the env it "
                             "was trained in)")
    _add_compare_ground(render, "with --on: ")
    render.set_defaults(func=_cmd_render)

    plot = sub.add_parser("plot", help="draw a rollout's gait (against a normal band) or its reward terms",
                          description="Roll a policy out and draw it as a gait lab would: 'gait' gives the hip, knee "
                                      "and ankle angles over the gait cycle beside a normal band (Schwartz et al. "
                                      "2008), the footfalls, step lengths and pelvis speed; 'rewards' gives every "
                                      "reward term over the episode. " + trust)
    plot.add_argument("kind", choices=("gait", "rewards"), help="what to draw")
    plot.add_argument("model", metavar="MODEL", help=model_help)
    plot.add_argument("--out", required=True, metavar="FILE.png", help="PNG to write")
    plot.add_argument("--seconds", type=_positive_float, default=10.0, help="simulated seconds (default: 10)")
    plot.add_argument("--seed", type=_seed, default=0, help="seed of the reset (default: 0)")
    plot.add_argument("--trust", action="store_true", help="allow an old pickled model file (it could run code)")
    plot.set_defaults(func=_cmd_plot)

    har_walk = sub.add_parser("har-walk", help="walk through an IMU schedule with HAR in the loop and draw it",
                              description="Replay an IMU CSV beside the walker: each window is classified when it is "
                                          "complete and the label goes into the policy's observation; the terrain "
                                          "follows the CSV's activity column. " + trust)
    har_walk.add_argument("schedule", metavar="SCHEDULE.csv", nargs="?", default="sample",
                          help="IMU CSV with an activity column, or a shipped one: 'sample' (the default, 34 s: walk, "
                               "stairs down, walk, stairs up) or 'transition' (28 s: walk, stairs up, a landing, "
                               "stairs down, walk)")
    har_walk.add_argument("--policy", default="har-walk", metavar="MODEL",
                          help="a policy trained with activities (default: the bundled har-walk)")
    har_walk.add_argument("--har", metavar="MODEL", help="HAR model file, or a shipped one: 'svm' (the default, "
                                                          "2.56 s windows) or 'svm-stream' (0.64 s windows)")
    har_walk.add_argument("--labels", choices=("har", "truth", "none"), default="har",
                          help="what the policy is told: the HAR prediction, the true "
                               "activity, or nothing (default: har)")
    har_walk.add_argument("--gif", metavar="OUT.gif", help="GIF to write")
    har_walk.add_argument("--seconds", type=_positive_float, help="stop after this long (default: the whole schedule)")
    har_walk.add_argument("--frame-every", type=_positive_int, default=2, metavar="N",
                          help="draw every N-th step into the GIF (default: 2, i.e. 15 frames/s)")
    har_walk.add_argument("--hop", type=_seconds_or_zero, default=0.0,
                          help="stream: classify the latest window every HOP seconds (default 0: once per window step)")
    har_walk.add_argument("--votes", type=_positive_int, default=3, help="with --hop: majority of the last N labels")
    har_walk.add_argument("--seed", type=_seed, default=0)
    har_walk.add_argument("--compared", action="store_true",
                          help="lay the ground of exo2d compare (its stairs, slope and terrain lead; the 'transition' "
                               "schedule then walks its course) instead of the policy's own training terrain")
    _add_compare_ground(har_walk, "with --compared: ", defaults=False)
    har_walk.add_argument("--trust", action="store_true", help="allow an old pickled model file (it could run code)")
    har_walk.set_defaults(func=_cmd_har_walk)

    compare = sub.add_parser("compare", help="PD baseline against RL without and with HAR "
                                             "labels (HAR paper Tables 3-4)",
                             description="Speed, metabolic proxy, ZMP stability margin and falls per activity, and the "
                                         "adaptation time after an activity change, for pd, rl and har-rl. " + trust)
    compare.add_argument("--episodes", type=_positive_int, default=3, help="episodes per cell (default: 3)")
    compare.add_argument("--seconds", type=_positive_float, default=10.0, help="episode length (default: 10)")
    compare.add_argument("--seed", type=_seed, default=1000, help="seed of the first episode (default: 1000)")
    compare.add_argument("--rl", default="stairs-blind", metavar="MODEL",
                         help="the label-free policy (default: the bundled stairs-blind)")
    compare.add_argument("--har-rl", default="stairs", metavar="MODEL",
                         help="the activity-told policy (default: the bundled stairs)")
    compare.add_argument("--har", metavar="MODEL", help="HAR model file, or a shipped one: 'svm' (2.56 s windows) or "
                                                        "'svm-stream' (0.64 s; default: svm-stream, or svm with "
                                                        "--hop 0)")
    _add_compare_ground(compare)
    compare.add_argument("--hop", type=_seconds_or_zero, default=0.2,
                         help="stream the HAR label: classify the latest window every HOP seconds (default: 0.2; 0: "
                              "once per window step, as the paper)")
    compare.add_argument("--votes", type=_positive_int, default=3, help="with --hop: majority of the last N labels")
    compare.add_argument("--terrain-lead", type=float, default=0.3, metavar="M",
                         help="how far ahead of the front foot a change of activity lays its stairs or slope, in the "
                              "adaptation test and the course (default: 0.3)")
    compare.add_argument("--out", metavar="FILE.md", help="also write the Markdown tables here")
    compare.add_argument("--json", action="store_true", help="print the rows as JSON instead of tables")
    compare.set_defaults(func=_cmd_compare)

    har = sub.add_parser("har", help="human activity recognition from IMU CSV files",
                         description="Human activity recognition from IMU CSV files (HAR paper, section 2.1).")
    har_sub = har.add_subparsers(dest="har_command", metavar="HAR_COMMAND", required=True)
    make = har_sub.add_parser("make-data", help="write synthetic IMU recordings of the five activities")
    make.add_argument("out_dir", metavar="OUT_DIR")
    make.add_argument("--subjects", type=int, default=6, help="subjects, one CSV file each (default: 6)")
    make.add_argument("--seconds", type=_positive_float, default=30.0, help="seconds per activity (default: 30)")
    make.add_argument("--seed", type=_seed, default=0)
    make.set_defaults(func=_cmd_har_make_data)

    def data_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("data", metavar="DATA", nargs="+", help="CSV files or folders of them "
                                                               "('sample': the shipped data)")
        p.add_argument("--rate", type=_positive_float, default=50.0, help="sampling rate in Hz (default: 50)")
        p.add_argument("--overlap", type=float, default=0.5, help="window overlap in [0, 1) (default: 0.5)")
        p.add_argument("--classifier", choices=("svm", "rf"), default="svm", help="RBF SVM or "
                                                                                  "random forest (default: svm)")
        p.add_argument("--split", choices=("random", "subject"), default="random",
                       help="hold out random windows (the paper) or whole subjects (default: random)")
        p.add_argument("--seed", type=_seed, default=0)

    train = har_sub.add_parser("train", help="evaluate a classifier, then fit it on all the data and save it")
    data_options(train)
    train.add_argument("--window", type=int, default=128, help="samples per window (default: 128)")
    train.add_argument("--out", required=True, metavar="MODEL", help="model file to write")
    train.add_argument("--report", metavar="DIR", help="folder for the confusion matrix, tables and learning curve")
    train.set_defaults(func=_cmd_har_train)

    evaluate = har_sub.add_parser("evaluate", help="score a saved model on labelled data", description=trust)
    evaluate.add_argument("model", metavar="MODEL")
    evaluate.add_argument("data", metavar="DATA", nargs="+", help="CSV files or folders of them "
                                                                  "('sample': the shipped data)")
    evaluate.add_argument("--json", action="store_true", help="print the scores as JSON")
    evaluate.add_argument("--trust", action="store_true", help="allow an old pickled (joblib) "
                                                               "model (it could run code)")
    evaluate.set_defaults(func=_cmd_har_evaluate)

    predict = har_sub.add_parser("predict", help="label every window of a recording", description=trust)
    predict.add_argument("model", metavar="MODEL")
    predict.add_argument("file", metavar="FILE.csv")
    predict.add_argument("--trust", action="store_true", help="allow an old pickled (joblib) model (it could run code)")
    predict.set_defaults(func=_cmd_har_predict)

    sweep = har_sub.add_parser("sweep", help="accuracy and processing time against window size (paper Table 2)")
    data_options(sweep)
    sweep.add_argument("--windows", type=_window_sizes, default=[64, 128, 256], help="sizes (default: 64,128,256)")
    sweep.add_argument("--hop", type=_seconds_or_zero, default=0.2,
                       help="streaming: seconds between labels for the label-delay column "
                            "(default 0.2; 0: no streaming)")
    sweep.add_argument("--votes", type=_positive_int, default=3, help="streaming: majority of the "
                                                                      "last N labels (default 3)")
    sweep.set_defaults(func=_cmd_har_sweep)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run the ``exo2d`` command with ``argv`` (default: ``sys.argv[1:]``) and return the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 0
        from . import interrupt

        with interrupt.handled():
            return args.func(args)
    except KeyboardInterrupt:
        print("exo2d: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of our output went away (e.g. `| head`)
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (Exo2DError, OSError) as exc:  # our own error type only: a bug in your code keeps its traceback
        message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"exo2d: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
