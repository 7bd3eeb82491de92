"""What MuJoCo's per-step options cost, measured side by side in one run.

    python -m benchmarks.solver_options                       # gecko and spider, Euler 0.5 ms
    python -m benchmarks.solver_options --robots queen --base rk4:0.0005 --rounds 7

The options that change the solver's work per step, not the model: ``iterations`` and
``tolerance`` of the constraint solver, the friction ``cone``, the ``solver``, warm
starts (``disable=warmstart``), and the contacts between the robot's own parts
(``self_collision=0``: only the floor's). Each is a setting of
:mod:`benchmarks.convergence` (``euler:0.0005:iterations=10``), so what it does to the
gaits is that benchmark's to judge against its reference
(``python -m benchmarks.convergence --model paper --candidates euler:0.0005:iterations=10``);
this one gives the cost alone, which a loaded machine blurs across separate runs.

Per robot, ``--controllers`` periodic gaits (the convergence benchmark's aggressive
family, seeded) are one batch of ``--seconds`` of simulated time on one thread under the
base integration and under each option, the settings interleaved round by round; the
fastest of ``--rounds`` rounds counts. Printed: core-seconds per 30 s evaluation and
the ratio to the base.
"""

from __future__ import annotations

import time

import numpy as np

from baselines.controllers import PeriodicController
from baselines.evaluation import BatchEvaluator
from benchmarks._machine import machine_line
from benchmarks.convergence import SELF_COLLISION, apply_options, with_option
from modbot_gym import SUITE_SPECS, ModBotEnv
from modbot_gym.cli import Parser, add_robots, command, parse_integration
from modbot_gym.task import CONTROL_PERIOD

OPTIONS = [
    "iterations=10",
    "tolerance=1e-5",
    "disable=warmstart",
    "cone=elliptic",
    "solver=cg",
    f"{SELF_COLLISION}=0",
]
EPISODE_SECONDS = 30.0


def evaluator(spec: str, model: str, setting: str, steps: int) -> BatchEvaluator:
    """A one-thread batch evaluator of ``spec`` under ``model`` at ``setting``."""
    integrator, timestep, options = parse_integration(setting)
    env = ModBotEnv(
        spec,
        physics=model,
        integrator=integrator,
        timestep=timestep,
        self_collision=options.get(SELF_COLLISION, "1") not in ("0", "false"),
    )
    apply_options(env, options)
    return BatchEvaluator(env, episode_steps=steps, nthread=1)


def measure(spec: str, model: str, settings: list[str], args) -> dict[str, dict]:
    """Fastest core-seconds per 30 s evaluation, per setting of one robot."""
    steps = max(1, round(args.seconds / CONTROL_PERIOD))
    evaluators = {s: evaluator(spec, model, s, steps) for s in settings}
    controller = PeriodicController.from_body(next(iter(evaluators.values())).env.body)
    params = controller.sample_initial_population(np.random.default_rng(0), args.controllers)
    best = dict.fromkeys(settings, np.inf)
    for _ in range(args.rounds):
        for setting, batch in evaluators.items():
            start = time.perf_counter()
            batch.evaluate(controller, params)
            best[setting] = min(best[setting], time.perf_counter() - start)
    scale = EPISODE_SECONDS / (steps * CONTROL_PERIOD) / args.controllers
    return {s: {"seconds": best[s] * scale} for s in settings}


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.solver_options", description=__doc__.splitlines()[0])
    add_robots(parser, default=["gecko", "spider"])
    parser.add_argument("--model", default="paper", help="the preset whose model is kept")
    parser.add_argument("--base", default="euler:0.0005", metavar="INTEGRATOR:TIMESTEP")
    parser.add_argument("--options", nargs="+", default=OPTIONS, metavar="KEY=VALUE")
    parser.add_argument("--controllers", type=int, default=8, help="periodic gaits per batch")
    parser.add_argument("--seconds", type=float, default=5.0, help="simulated per gait")
    parser.add_argument("--rounds", type=int, default=5, help="the fastest counts")
    args = parser.parse_args(argv)
    for name, low, high in (("--controllers", 1, 256), ("--rounds", 1, 100)):
        if not low <= getattr(args, name[2:]) <= high:
            parser.error(f"{name} must be in [{low}, {high}], got {getattr(args, name[2:])}")
    if not 0.2 <= args.seconds <= 60:
        parser.error(f"--seconds must be in [0.2, 60], got {args.seconds}")
    settings = [args.base, *(with_option(args.base, option) for option in args.options)]
    for setting in settings:
        try:
            parse_integration(setting)
        except ValueError as error:
            parser.error(str(error))
    print(
        f"model {args.model!r}, {args.controllers} periodic gaits x {args.seconds:g} s, "
        f"one thread, fastest of {args.rounds} rounds, the settings interleaved"
    )
    print(machine_line(), flush=True)
    print(f"{'robot':<10}{'setting':<38}{'s/eval':>8}{'vs base':>9}")
    results = {}
    for name in args.robots:
        results[name] = row = measure(SUITE_SPECS[name], args.model, settings, args)
        for setting, cell in row.items():
            ratio = cell["seconds"] / row[args.base]["seconds"]
            print(f"{name:<10}{setting:<38}{cell['seconds']:8.3f}{ratio:8.2f}x", flush=True)
    print(machine_line("at the end"))
    return results


if __name__ == "__main__":
    main()
