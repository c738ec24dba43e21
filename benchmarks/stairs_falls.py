"""Why a policy falls on stairs: its stance ankle, its centre of mass and its motors, step by step.

    python benchmarks/stairs_falls.py MODEL [--row stairs_up|stairs_down] [--rise 0.08] [--run 0.30]
        [--episodes 5] [--last 0.6]

Each MODEL walks ``--episodes`` episodes of up to 10 s (env seeds 1000 on) of the stairs-up (or ``--row``)
row in the env ``exo2d compare`` uses, told the true activity (as ``benchmarks/stairs.py``). Per episode
it prints, over the single-support steps, how often the stance ankle was at its dorsiflexion limit
and each motor at its torque limit (the torque read from the motor's impulse in the control
step's last physics substep), and over the whole episode how often each joint's action is at the
end of its range (a residual policy there asks for the whole ``residual_range_rad``). For an
episode that fell it prints the last ``--last`` seconds: the stance foot's pitch (toes up
positive), the centre of mass of the whole body ahead of the stance ankle (the sole reaches from
``-heel_length`` to ``toe_length``), the pelvis's speed and tilt. At the end it prints the policy's
mean offset from the reference over all the episodes, per joint and leg role, as the
``GaitConfig`` ``*_half_*`` offsets that would move the reference there (with ``mirror_phase``,
the policy's first three actions are always for the leg in the first half of its stride). The
stairs findings in docs/reference/training.md were measured with it.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from exo2d.compare import CompareConfig, _evaluation_config, policy_controller
from exo2d.env import Exo2DEnv
from exo2d.policies import load_policy

AT_LIMIT = 0.95
"""A motor counts as at its limit from this fraction of its maximum torque."""
AT_CLIP = 0.98
"""An action counts as at the end of its range (-1 to 1) from this magnitude."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", metavar="MODEL")
    parser.add_argument("--row", choices=("stairs_up", "stairs_down"), default="stairs_up")
    parser.add_argument("--rise", type=float, default=0.08, help="stair rise (m; default 0.08)")
    parser.add_argument("--run", type=float, default=0.30, help="stair tread (m; default 0.30)")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--last", type=float, default=0.6, help="seconds before a fall to print (default 0.6)")
    args = parser.parse_args()
    controller = policy_controller(args.model, load_policy(args.model))
    config = CompareConfig(stair_rise_m=args.rise, stair_run_m=args.run)
    env = Exo2DEnv(config=_evaluation_config(controller.env_values, args.row, controller.told, 10.0, config))
    body = env.config.body
    dorsiflexion_limit = body.ankle_range_deg[1]
    limits = body.max_torques
    substep = 1.0 / env.config.physics_hz
    print(f"{args.model}: {args.rise:g} m {args.row.replace('_', ' ')}; ankle dorsiflexion limit "
          f"{dorsiflexion_limit:g} deg, "
          f"motors {limits[:3].tolist()} N m (hip, knee, ankle), sole {-body.heel_length:+.2f} to "
          f"{body.toe_length:+.2f} m of the ankle")
    emitted = []
    for k in range(args.episodes):
        obs, _ = env.reset(seed=config.seed + k)
        rows, actions = [], []
        while True:
            action = np.asarray(controller.policy(obs))
            actions.append(np.abs(action) >= AT_CLIP)
            emitted.append(np.clip(action, -1.0, 1.0))
            obs, _, terminated, truncated, info = env.step(action)
            b = env.biped
            com_x = float(b.masses @ b.centres_of_mass(b.state())[:, 0] / b.masses.sum())
            contacts = np.asarray(info["foot_contacts"]) > 0
            stance = 0 if contacts[0] else 1
            torque = np.abs([m.impulse / substep for m in b.motors]) / limits
            rows.append({
                "time": info["time"], "single": bool(contacts[0] != contacts[1]), "stance": stance,
                "ankle_deg": math.degrees(info["joint_angles"][3 * stance + 2]),
                "foot_pitch_deg": math.degrees(b.feet[stance].angle),
                "com_ahead_m": com_x - float(info["ankles"][stance][0]),
                "torque": torque[3 * stance: 3 * stance + 3], "swing_hip": torque[3 * (1 - stance)],
                "vx": b.pelvis.velocity.x, "tilt_deg": math.degrees(b.pelvis.angle),
            })
            if terminated or truncated:
                break
        single = [r for r in rows if r["single"]] or rows
        at_limit = np.mean([r["ankle_deg"] >= dorsiflexion_limit - 1.0 for r in single])
        saturated = np.mean([r["torque"] >= AT_LIMIT for r in single], axis=0)
        swing_hip = np.mean([r["swing_hip"] >= AT_LIMIT for r in single])
        clipped = np.mean(actions, axis=0)[:6].reshape(2, 3).mean(axis=0)  # per joint, both legs (not a clock rate)
        print(f"episode {k} (seed {config.seed + k}): {info['time']:.1f} s, {info['distance']:.2f} m, "
              f"{'fell' if info['fell'] else 'stayed up'}; in single support the stance ankle at its dorsiflexion "
              f"limit {at_limit:.0%} of the time, at the torque limit: stance hip {saturated[0]:.0%}, knee "
              f"{saturated[1]:.0%}, ankle {saturated[2]:.0%}, swing hip {swing_hip:.0%}; the action at the end of its "
              f"range: hips {clipped[0]:.0%}, knees {clipped[1]:.0%}, ankles {clipped[2]:.0%}")
        if info["fell"]:
            for r in rows[-int(round(args.last * env.config.control_hz)):: 3]:
                print(f"    t {r['time']:5.2f} s  stance {'LR'[r['stance']]}  ankle {r['ankle_deg']:+5.1f} deg  "
                      f"foot pitch {r['foot_pitch_deg']:+5.1f} deg  centre of mass {r['com_ahead_m']:+.2f} m ahead  "
                      f"pelvis {r['vx']:+.2f} m/s, tilt {r['tilt_deg']:+5.1f} deg")

    if env.config.action_mode == "residual" and env.config.mirror_phase:
        offsets = np.degrees(np.mean(emitted, axis=0)[:6] * env.config.residual_range_rad)
        offsets[[1, 4]] *= -1  # a knee's joint angle is negative in flexion; the offsets count flexion positive
        names = [f"{half}_half_{joint}_deg" for half in ("first", "second") for joint in ("hip", "knee", "ankle")]
        print("the policy's mean offset from the reference, as the reference's half-stride offsets (degrees): "
              + ", ".join(f"{n} {v:+.1f}" for n, v in zip(names, offsets)))


if __name__ == "__main__":
    main()
