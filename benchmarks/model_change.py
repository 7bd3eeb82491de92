"""How the gaits change between two physics presets: the same random CPGs under both.

    python -m benchmarks.model_change                     # fast against paper, 20 robots
    python -m benchmarks.model_change --paper-from benchmarks/results/paper_cpg_displacements.json

For every robot, ``--controllers`` random CPGs (N(0, 1) weights, the generator seeded by
the robot's index in the suite) are evaluated for 30 s under ``--preset`` and under
``--baseline``, each in one batched call. Prints per robot the Spearman rank correlation
of the displacements, the ratio of the median displacements and both mean speeds (cm/s):
how much a change of model (armature, torque limit) and integration moves a gait.
``--paper-from`` takes the baseline's displacements from an earlier run's JSON (a
``{"robots": {name: {"reference": [...]}}}`` file made with the same seeds) instead of
simulating them again: ``benchmarks/results/paper_cpg_displacements.json`` holds the
paper preset's displacements of these 30 CPGs per robot, as the project's first preset
search measured them (the same controllers, seeds and model as this script's).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from baselines.controllers import CpgController
from baselines.evaluation import BatchEvaluator
from modbot_gym import EPISODE_SECONDS, PHYSICS_PRESETS, SUITE, SUITE_SPECS, ModBotEnv, speed_cm_s
from modbot_gym.cli import Parser, add_robots, command
from modbot_gym.files import write_file


def displacements(name: str, physics: str, count: int) -> np.ndarray:
    env = ModBotEnv(SUITE_SPECS[name], physics=physics)
    controller = CpgController.from_body(env.body)
    params = controller.sample_initial_population(np.random.default_rng(SUITE.index(name)), count)
    return BatchEvaluator(env).evaluate(controller, params).fitness


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.model_change", description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="fast", choices=list(PHYSICS_PRESETS))
    parser.add_argument("--baseline", default="paper", choices=list(PHYSICS_PRESETS))
    add_robots(parser)
    parser.add_argument("--controllers", type=int, default=30)
    parser.add_argument("--paper-from", type=Path, help="the baseline's displacements, stored")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/model_change.json"))
    args = parser.parse_args(argv)
    stored = json.loads(args.paper_from.read_text())["robots"] if args.paper_from else None

    print(f"{args.controllers} random CPGs per robot, {args.preset} against {args.baseline}")
    print(f"{'robot':<11}{'spearman':>9}{'median ratio':>14}{args.preset:>10}{args.baseline:>10}")
    rows = {}
    for name in args.robots:
        moved = displacements(name, args.preset, args.controllers)
        if stored is not None:
            base = np.asarray(stored[name]["reference"][: args.controllers])
        else:
            base = displacements(name, args.baseline, args.controllers)
        rows[name] = {
            "spearman": float(spearmanr(moved, base).statistic),
            "median_ratio": float(np.median(moved) / np.median(base)),
            "mean_speed_cm_s": [
                float(speed_cm_s(d.mean(), EPISODE_SECONDS)) for d in (moved, base)
            ],
        }
        row = rows[name]
        print(
            f"{name:<11}{row['spearman']:9.2f}{row['median_ratio']:14.2f}"
            f"{row['mean_speed_cm_s'][0]:10.2f}{row['mean_speed_cm_s'][1]:10.2f}",
            flush=True,
        )
    rho = [row["spearman"] for row in rows.values()]
    ratio = [row["median_ratio"] for row in rows.values()]
    print(
        f"spearman median {np.median(rho):.2f} (range {min(rho):.2f}-{max(rho):.2f}); "
        f"median ratio range {min(ratio):.2f}-{max(ratio):.2f}"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_file(
        args.out, json.dumps({"preset": args.preset, "baseline": args.baseline, "robots": rows})
    )
    return rows


if __name__ == "__main__":
    main()
