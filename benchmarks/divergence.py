"""How often an integration diverges on random controllers, robot by robot.

    python -m benchmarks.divergence --model paper --settings euler:0.001 --recheck rk4:0.0005
    python -m benchmarks.divergence --model paper --settings euler:0.001 --report

For every robot, the random CPGs and ANNs of :mod:`benchmarks.convergence` (the same draws:
seeded by the robot's index in the suite), and as many episodes of random targets (kind
``noise``: every control step a target per hinge drawn from N(0, 1) and clipped to the
action range, as PPO's first policy explores, its log-std 0), are evaluated for 30 s under
each setting of ``--settings``. An evaluation diverges when the environment ends it as
diverged (a NaN or an Inf, a MuJoCo instability warning, or a core faster than 10 m/s);
it then scores 0. Each
controller that diverged is evaluated again under ``--recheck``, which tells a gait the
integration loses from a gait that diverges anyway. It costs one convergence candidate:
30 evaluations per robot and setting, batched on every core.

Prints the diverged CPGs and ANNs per robot and setting, the totals, and each recheck's
speed. Results are stored per robot as they finish (``--out``, default
``benchmarks/results/divergence_<model>.json``), so an interrupted run resumes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.convergence import KINDS, evaluate, load_results, save
from modbot_gym import PHYSICS_PRESETS, SUITE, SUITE_SPECS, ModBotEnv, speed_cm_s
from modbot_gym.cli import Parser, add_robots, command, parse_integration
from modbot_gym.task import EPISODE_SECONDS, MAX_EPISODE_STEPS

ALL_KINDS = [*KINDS, "noise"]


def evaluate_noise(
    spec: str, model: str, setting: str, episodes: list[int], robot_index: int
) -> tuple[np.ndarray, np.ndarray]:
    """Displacements (m) and divergences of random-target episodes (module docstring);
    episode i draws its targets from ``default_rng([robot_index, i])``."""
    integrator, timestep, _ = parse_integration(setting)
    env = ModBotEnv(spec, physics=model, integrator=integrator, timestep=timestep)
    fitness, diverged = [], []
    for episode in episodes:
        rng = np.random.default_rng([robot_index, episode])
        env.reset(seed=episode)
        for _ in range(MAX_EPISODE_STEPS):  # the bare env has no time limit
            action = np.clip(rng.standard_normal(env.action_space.shape), -1.0, 1.0)
            _, _, terminated, _, info = env.step(action)
            if terminated:
                break
        fitness.append(info["distance_from_origin"])
        diverged.append(bool(info["diverged"]))
    env.close()
    return np.array(fitness), np.array(diverged)


def _evaluate(name: str, args, kind: str, chosen: list[int], setting: str):
    spec = SUITE_SPECS[name]
    if kind == "noise":
        return evaluate_noise(spec, args.model, setting, chosen, SUITE.index(name))
    body = ModBotEnv(spec, physics=args.model).body
    params = (
        KINDS[kind]
        .from_body(body)
        .sample_initial_population(np.random.default_rng(SUITE.index(name)), args.controllers)
    )
    fitness, diverged, _ = evaluate(spec, args.model, kind, params[chosen], setting)
    return fitness, diverged


def run_robot(name: str, args, row: dict, save_all) -> None:
    """Fill ``row`` (one robot's stored results) with what is missing."""
    everything = list(range(args.controllers))
    for kind in args.kinds:
        for setting in args.settings:
            key = f"{kind} {setting}"
            if key not in row:
                fitness, diverged = _evaluate(name, args, kind, everything, setting)
                row[key] = {"diverged": np.flatnonzero(diverged).tolist(), "rechecks": {}}
                save_all()
            found = row[key]
            if args.recheck and found["diverged"] and args.recheck not in found["rechecks"]:
                fitness, diverged = _evaluate(name, args, kind, found["diverged"], args.recheck)
                found["rechecks"][args.recheck] = {
                    "speed_cm_s": [speed_cm_s(d, EPISODE_SECONDS) for d in fitness],
                    "diverged": diverged.tolist(),
                }
                save_all()


def summarise(results: dict, names: list[str], settings: list[str]) -> list[str]:
    kinds = [k for k in ALL_KINDS if any(f"{k} {s}" in row for row in results["robots"].values()
                                         for s in settings)]  # fmt: skip
    lines = [
        f"model {results['model']!r}, {results['controllers']} of each kind per robot: "
        f"diverged evaluations, {' | '.join(kinds)}"
    ]
    lines.append(f"{'robot':<11}" + "".join(f"{s:>24}" for s in settings))
    totals = {(k, s): 0 for k in kinds for s in settings}
    robots = [n for n in names if n in results["robots"]]
    rechecks = []
    for name in robots:
        row = results["robots"][name]
        cells = []
        for setting in settings:
            counts = []
            for kind in kinds:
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
        lines.append(f"{name:<11}" + "".join(f"{c:>24}" for c in cells))
    n = results["controllers"] * len(robots)
    lines.append(
        f"{'total':<11}"
        + "".join(
            f"{' | '.join(str(totals[k, s]) for k in kinds) + f' of {n}':>24}" for s in settings
        )
    )
    if rechecks:
        lines += ["", "the diverged evaluations, run again:", *rechecks]
    return lines


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.divergence", description=__doc__.splitlines()[0])
    parser.add_argument(
        "--model",
        default="paper",
        choices=list(PHYSICS_PRESETS),
        help="the preset whose servo model is tested (default %(default)s)",
    )
    add_robots(parser)
    parser.add_argument(
        "--controllers", type=int, default=15, help="per kind (CPG, ANN, noise episodes)"
    )
    parser.add_argument(
        "--kinds",
        nargs="+",
        default=ALL_KINDS,
        choices=ALL_KINDS,
        help="what to evaluate (default: all three)",
    )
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
    results = load_results(out, args.model, args.controllers, parser)
    if not args.report:
        for name in args.robots:
            print(f"{name}:", flush=True)
            row = results["robots"].setdefault(name, {})
            run_robot(name, args, row, save_all=lambda: save(out, results))
    print("\n".join(summarise(results, args.robots, args.settings)))
    return results


if __name__ == "__main__":
    main()
