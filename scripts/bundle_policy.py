"""Copy a trained policy into the package as a bundled policy, with how it was made and how it does.

Run from the repository root after training, e.g.::

    exo2d train --preset walk --seed 0 --out runs/walk
    python scripts/bundle_policy.py runs/walk walk
    python scripts/bundle_policy.py - walk --refresh     # re-measure a bundle after the gait measures change

A student of ``exo2d distill`` (``stairs``, ``stairs-blind``) records the distillation's command, which its folder
does not hold (its experts' folders, as they were named where it was made): give it with ``--command``, e.g. the
one benchmarks/experts/README.md lists for ``benchmarks/experts/seed0/student``::

    python scripts/bundle_policy.py benchmarks/experts/seed0/student stairs --command "exo2d distill --walk ..."

The bundle holds policy.zip, normalize.json and preset.json (the env and PPO settings), and
evaluation.json: what ``exo2d evaluate`` measured on it (5 episodes, seed 0).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from exo2d import gait
from exo2d.policies import BUNDLED, MODEL_FILE, NORMALIZE_FILE, PRESET_FILE, bundled_dir, load_policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="training folder ('-' with --refresh: the bundle as it is)")
    parser.add_argument("name", choices=BUNDLED)
    parser.add_argument("--refresh", action="store_true",
                        help="only re-measure the bundled policy (after a change to the gait measures)")
    parser.add_argument("--command", help="a distilled student's `exo2d distill ...` command (kept with --refresh)")
    args = parser.parse_args()

    target = bundled_dir(args.name)
    policy = load_policy(target if args.refresh else args.run)
    result = gait.evaluate(policy, policy.make_env(), episodes=5, seed=0)
    if not args.refresh:
        target.mkdir(parents=True, exist_ok=True)
        for name in (MODEL_FILE, NORMALIZE_FILE, PRESET_FILE):
            shutil.copyfile(args.run / name, target / name)
    info = json.loads((target / PRESET_FILE).read_text())
    if "distillation" in info:
        command = args.command
        if command is None and args.refresh:
            command = json.loads((target / "evaluation.json").read_text())["command"]
        if not (command or "").startswith("exo2d distill "):
            parser.error(f"{args.name}: a distilled student needs --command 'exo2d distill ...' (how it was made)")
    else:
        from exo2d.presets import get_preset

        steps = info["total_timesteps"]
        steps_option = "" if steps == get_preset(info["preset"]).total_timesteps else f" --steps {steps}"
        command = f"exo2d train --preset {info['preset']} --seed {info['seed']}{steps_option}"
    record = {
        "command": command,
        "steps": policy.steps,
        "evaluate": f"exo2d evaluate {args.name} --episodes 5 --seed 0 --json",
        "result": result,
    }
    (target / "evaluation.json").write_text(json.dumps(record, indent=2) + "\n")
    size = sum(p.stat().st_size for p in target.iterdir())
    print(f"bundled {args.run} as {args.name!r} ({size / 1e3:.0f} kB): {json.dumps(result)}", file=sys.stderr)


if __name__ == "__main__":
    main()
