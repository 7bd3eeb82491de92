"""CPG+RevDE under a fast physics preset against the paper's: is the best fitness the same?

    python -m benchmarks.fast_preset_revde --physics paper      # the reference runs
    python -m benchmarks.fast_preset_revde --physics euler:0.001 # the candidate's runs
    python -m benchmarks.fast_preset_revde --report             # compare both

Runs CPG+RevDE (``--evaluations`` per run, seeds ``--seeds``) on ``--robots`` under one
integrator/time-step setting and stores the final best speed of each run in
``--out`` (one JSON file for all settings, so the two halves can run at different
times; a run already stored there is not run again, so a killed invocation resumes).
The report re-evaluates nothing: it prints, per robot, the mean and standard deviation
over seeds under each setting, and whether the candidate's mean lies within
the reference's run-to-run spread (mean +- 2 SD of the reference's seeds, and the range
of its seeds).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import modbot_gym
from baselines import RevDE

ROBOTS = ["gecko", "spider", "snake"]


def physics_kwargs(setting: str) -> dict:
    """A preset name (``paper``) or ``integrator:timestep`` (``euler:0.001``) as env kwargs."""
    if ":" in setting:
        integrator, _, timestep = setting.partition(":")
        return {"integrator": integrator, "timestep": float(timestep)}
    return {"physics": setting}


def run(robot: str, physics: str, seed: int, evaluations: int) -> float:
    env = gym.make(modbot_gym.env_id(robot), **physics_kwargs(physics))
    model = RevDE("CpgPolicy", env, seed=seed)
    model.learn(evaluations * modbot_gym.MAX_EPISODE_STEPS)
    return float(model.speed_cm_s(model.best_fitness))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--physics", help="a preset, or integrator:timestep, to run (omit with --report)"
    )
    parser.add_argument("--robots", nargs="+", default=ROBOTS)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--evaluations", type=int, default=100)
    parser.add_argument("--reference", default="paper")
    parser.add_argument("--report", action="store_true")
    parser.add_argument(
        "--out", type=Path, default=Path("benchmarks/results/fast_preset_revde.json")
    )
    args = parser.parse_args(argv)
    stored = json.loads(args.out.read_text()) if args.out.exists() else {}

    if args.physics:
        key = f"{args.physics}/{args.evaluations}"
        for robot in args.robots:
            for seed in args.seeds:
                if str(seed) in stored.get(key, {}).get(robot, {}):
                    continue  # finished in an earlier invocation
                start = time.perf_counter()
                speed = run(robot, args.physics, seed, args.evaluations)
                stored.setdefault(key, {}).setdefault(robot, {})[str(seed)] = speed
                args.out.parent.mkdir(parents=True, exist_ok=True)
                args.out.write_text(json.dumps(stored, indent=1))  # nothing finished is lost
                took = time.perf_counter() - start
                print(f"{args.physics} {robot} seed {seed}: {speed:.3f} cm/s ({took:.0f} s)")

    if args.report:
        ref_key = f"{args.reference}/{args.evaluations}"
        for key in sorted(k for k in stored if k.endswith(f"/{args.evaluations}") and k != ref_key):
            print(f"\n{key.split('/')[0]} against {args.reference}, {args.evaluations} evaluations")
            print(
                f"{'robot':<9}{'reference':>18}{'candidate':>18}{'within 2 SD':>13}{'in range':>10}"
            )
            for robot, ref in stored.get(ref_key, {}).items():
                cand = stored[key].get(robot)
                if not cand:
                    continue
                r, c = np.array(list(ref.values())), np.array(list(cand.values()))
                within = abs(c.mean() - r.mean()) <= 2 * r.std(ddof=1)
                in_range = r.min() <= c.mean() <= r.max()
                print(f"{robot:<9}{r.mean():10.2f} +- {r.std(ddof=1):4.2f}{c.mean():10.2f} +- "
                      f"{c.std(ddof=1):4.2f}{'yes' if within else 'NO':>13}"
                      f"{'yes' if in_range else 'no':>10}")  # fmt: skip


if __name__ == "__main__":
    main()
