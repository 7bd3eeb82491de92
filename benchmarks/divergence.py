"""How often an integration diverges on random controllers, robot by robot.

    python -m benchmarks.divergence --model paper --settings euler:0.001 --recheck rk4:0.0005
    python -m benchmarks.divergence --model paper --settings euler:0.001 --report

For every robot, the random CPGs and ANNs of :mod:`benchmarks.convergence` (the same draws:
seeded by the robot's index in the suite) are evaluated for 30 s under each setting of
``--settings``. An evaluation diverges when the environment ends it as diverged (a NaN or
an Inf, a MuJoCo instability warning, or a core faster than 10 m/s); it then scores 0. Each
controller that diverged is evaluated again under ``--recheck``, which tells a gait the
integration loses from a gait that diverges anyway. It costs one convergence candidate:
30 evaluations per robot and setting, batched on every core.

Prints the diverged CPGs and ANNs per robot and setting, the totals, and each recheck's
speed. Results are stored per robot as they finish (``--out``, default
``benchmarks/results/divergence_<model>.json``), so an interrupted run resumes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from benchmarks.convergence import KINDS, evaluate, save
from modbot_gym import PHYSICS_PRESETS, SUITE, SUITE_SPECS, ModBotEnv, speed_cm_s
from modbot_gym.cli import Parser, add_robots, parse_integration
from modbot_gym.task import EPISODE_SECONDS


def run_robot(name: str, args, row: dict, save_all) -> None:
    """Fill ``row`` (one robot's stored results) with what is missing."""
    spec = SUITE_SPECS[name]
    body = ModBotEnv(spec, physics=args.model).body
    for kind, controller_class in KINDS.items():
        params = controller_class.from_body(body).sample_initial_population(
            np.random.default_rng(SUITE.index(name)), args.controllers
        )
        for setting in args.settings:
            key = f"{kind} {setting}"
            if key not in row:
                fitness, diverged, _ = evaluate(spec, args.model, kind, params, setting)
                row[key] = {"diverged": np.flatnonzero(diverged).tolist(), "rechecks": {}}
                save_all()
            found = row[key]
            if args.recheck and found["diverged"] and args.recheck not in found["rechecks"]:
                chosen = params[found["diverged"]]
                fitness, diverged, _ = evaluate(spec, args.model, kind, chosen, args.recheck)
                found["rechecks"][args.recheck] = {
                    "speed_cm_s": [speed_cm_s(d, EPISODE_SECONDS) for d in fitness],
                    "diverged": diverged.tolist(),
                }
                save_all()


def summarise(results: dict, names: list[str], settings: list[str]) -> list[str]:
    lines = [
        f"model {results['model']!r}, {results['controllers']} CPGs + "
        f"{results['controllers']} ANNs per robot: diverged evaluations, CPG | ANN"
    ]
    lines.append(f"{'robot':<11}" + "".join(f"{s:>22}" for s in settings))
    totals = {(k, s): 0 for k in KINDS for s in settings}
    robots = [n for n in names if n in results["robots"]]
    rechecks = []
    for name in robots:
        row = results["robots"][name]
        cells = []
        for setting in settings:
            counts = []
            for kind in KINDS:
                found = row.get(f"{kind} {setting}")
                if found is None:
                    counts.append("—")
                    continue
                totals[kind, setting] += len(found["diverged"])
                counts.append(str(len(found["diverged"])))
                for recheck, again in found["rechecks"].items():
                    for index, speed, lost in zip(
                        found["diverged"], again["speed_cm_s"], again["diverged"]
                    ):
                        rechecks.append(
                            f"  {name} {kind} #{index} ({setting}): under {recheck} "
                            + ("diverged too" if lost else f"{speed:.2f} cm/s")
                        )
            cells.append(" | ".join(counts))
        lines.append(f"{name:<11}" + "".join(f"{c:>22}" for c in cells))
    n = results["controllers"] * len(robots)
    lines.append(
        f"{'total':<11}"
        + "".join(
            f"{f'{totals[next(iter(KINDS)), s]} | {totals[list(KINDS)[1], s]} of {n}':>22}"
            for s in settings
        )
    )
    if rechecks:
        lines += ["", "the diverged controllers, evaluated again:", *rechecks]
    return lines


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.divergence", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--model",
        default="paper",
        choices=list(PHYSICS_PRESETS),
        help="the preset whose servo model is tested (default %(default)s)",
    )
    add_robots(parser)
    parser.add_argument("--controllers", type=int, default=15, help="per kind (CPG, ANN)")
    parser.add_argument(
        "--settings",
        nargs="+",
        required=True,
        metavar="INTEGRATOR:TIMESTEP[:KEY=VALUE,...]",
        help="the integrations to test, space-separated",
    )
    parser.add_argument(
        "--recheck", metavar="INTEGRATOR:TIMESTEP", help="evaluate diverged controllers again"
    )
    parser.add_argument("--out", help="default benchmarks/results/divergence_<model>.json")
    parser.add_argument("--report", action="store_true", help="print the stored results only")
    args = parser.parse_args(argv)
    if args.controllers < 1:
        parser.error(f"--controllers must be >= 1, got {args.controllers}")
    for flag, settings in (("--settings", args.settings), ("--recheck", [args.recheck])):
        for setting in settings:
            try:
                if setting is not None:
                    parse_integration(setting)
            except ValueError as error:
                parser.error(f"{flag}: {error}")
    out = Path(args.out or f"benchmarks/results/divergence_{args.model}.json")
    results = json.loads(out.read_text()) if out.exists() else None
    if results is None:
        results = {"model": args.model, "controllers": args.controllers, "robots": {}}
    elif (results["model"], results["controllers"]) != (args.model, args.controllers):
        parser.error(
            f"{out} holds model {results['model']!r} with {results['controllers']} "
            "controllers per kind: pass the same, or another --out"
        )
    if not args.report:
        for name in args.robots:
            print(f"{name}:", flush=True)
            row = results["robots"].setdefault(name, {})
            run_robot(name, args, row, save_all=lambda: save(out, results))
    print("\n".join(summarise(results, args.robots, args.settings)))
    return results


if __name__ == "__main__":
    main()
