"""Do learned gaits keep their speed under a finer integration? A study's runs, learned again.

    python -m benchmarks.learned_transfer --robots insect babyb \
        --physics paper --integrator euler --timestep 0.001 --against rk4:0.0005 rk4:0.00025

For a study database whose runs stored their controllers, ``python -m baselines.study
replay`` does the same for every run without learning it again (and perturbs the start
hinge angles, not a mass, so that its draws share one batched model); this benchmark
learns a run again, for a study not run yet or runs that stored nothing.

The convergence benchmark checks an integration on random controllers; an optimiser may
still find gaits that lean on the integration's error, and a learned gait is faster and
harder on the integrator than a random one. So for every robot and framework this learns
the study's repetition-0 run again (``baselines.study``'s seed and settings, so the same
run: its best fitness is printed beside the study database's, with ``--study-db``), and
evaluates what it learned, one deterministic episode (what ``baselines.enjoy`` replays):
the best controller of a RevDE or CMA-ES run, the final policy's mean action of a PPO run,

- under its own integration, ``--draws`` times: unchanged (the learned speed, reproduced)
  and with the core's mass changed by 1e-6, 2e-6, ...: the chaos spread, how far the gait
  moves by chaos alone;
- under each ``--against`` integration of the same model, with the same draws.

A gait whose speeds under a finer step fall inside its chaos spread was not found by
leaning on the step; a best fitness far above its own spread was partly luck. The learned
controllers are stored too (``vector``), as the study stores them. Each run costs one
study run (``--evaluations`` 30 s episodes, default 1000, on one core). Results are
stored per run as they finish (``--out``, default
``benchmarks/results/learned_transfer.json``), so an interrupted run resumes.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np

from baselines import train
from baselines.callbacks import FitnessLogger
from baselines.frameworks import DEFAULT_FRAMEWORKS, FRAMEWORKS
from baselines.study.database import Database
from baselines.study.runner import (
    StudySettings,
    learned_vector,
    run_seed,
    single_threaded,
    train_config,
)
from baselines.video import replay
from benchmarks.convergence import apply_options, save
from modbot_gym import speed_cm_s
from modbot_gym.cli import (
    FieldError,
    ListAction,
    Parser,
    add_options,
    add_robots,
    choose_all,
    command,
    from_args,
    parse_integration,
)
from modbot_gym.task import CONTROL_PERIOD

CHAOS = 1e-6  # the relative change of the core's mass from one draw to the next


def speeds(model, config: train.TrainConfig, integration: str | None, draws: int) -> list[float]:
    """Deterministic episodes of the model's learned controller, cm/s: draw k with the
    core's mass times (1 + k * CHAOS), draw 0 the model unchanged."""
    kwargs = config.env_arguments()
    if integration is not None:
        integrator, timestep, _ = parse_integration(integration)
        kwargs.update(integrator=integrator, timestep=timestep)
    found = []
    for k in range(draws):
        env = gym.make(
            "ModBot-v0", body=config.body, max_episode_steps=config.max_episode_steps, **kwargs
        )
        apply_options(env.unwrapped, {"core_mass": str(1 + k * CHAOS)})
        info, _ = replay(model, env)
        env.close()
        found.append(float(info["speed_cm_s"]))
    return found


def study_best(db: Path, framework: str, robot: str, budget: int, seconds: float) -> float | None:
    """The study database's repetition-0 best speed of the run, cm/s, if it is done."""
    with Database(db, readonly=True) as opened:
        runs = opened.done_runs()
    found = [r for r in runs if (r.framework, r.robot, r.repetition) == (framework, robot, 0)]
    return speed_cm_s(float(found[0].fitness[:budget].max()), seconds) if found else None


def learn_again(
    framework: str, robot: str, settings: StudySettings, against: list[str], draws: int
) -> dict:
    config = train_config(framework, robot, run_seed(framework, robot, 0), settings)
    seconds = config.max_episode_steps * CONTROL_PERIOD
    with single_threaded():
        model = train.build_model(config)
        recorder = FitnessLogger(None, seconds, max_evaluations=config.evaluations)
        model.learn(config.total_timesteps, callback=recorder)
        vector = learned_vector(model)
        model.policy.load_from_vector(vector)
        found = {
            "best_cm_s": speed_cm_s(max(recorder.fitness), seconds),
            "own": speeds(model, config, None, draws),
            "against": {a: speeds(model, config, a, draws) for a in against},
            "vector": vector.tolist(),
        }
        model.get_env().close()
    return found


def _spread(values: list[float] | None) -> str:
    if not values:
        return "—"
    return f"{np.mean(values):.1f} [{min(values):.1f}, {max(values):.1f}]"


def summarise(results: dict, keys: list[str], against: list[str]) -> list[str]:
    columns = ["own", *against]
    lines = [
        f"learned under {results['integration']} ({results['physics']} model), "
        f"{results['evaluations']} evaluations; deterministic replays, cm/s: mean [min, max] "
        f"over {results['draws']} draws of the core's mass (x 1 + k * {CHAOS:g})",
        f"{'run':<22}{'best':>8}{'replay':>8}" + "".join(f"{c:>22}" for c in columns),
    ]
    for key in keys:
        if key not in results["runs"]:
            continue
        r = results["runs"][key]
        cells = [_spread(r["own"]), *(_spread(r["against"].get(a)) for a in against)]
        line = f"{key:<22}{r['best_cm_s']:>8.2f}{r['own'][0]:>8.2f}" + "".join(
            f"{c:>22}" for c in cells
        )
        study = r.get("study_cm_s")
        if study is not None:
            same = " (same)" if np.isclose(study, r["best_cm_s"]) else ""
            line += f"   study {study:.2f}{same}"
        lines.append(line)
    lines.append(
        "best: the run's best evaluation; replay: the learned controller replayed unchanged "
        "under its own integration"
    )
    return lines


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(
        prog="python -m benchmarks.learned_transfer", description=__doc__.splitlines()[0]
    )
    add_robots(parser, default=["insect"], help="a,b or a b, or all (default insect)")
    parser.add_argument(
        "--frameworks",
        nargs="+",
        action=ListAction,
        default=list(DEFAULT_FRAMEWORKS),
        metavar="NAME",
        help=f"a,b or a b, of {', '.join(FRAMEWORKS)} (default: the paper's three)",
    )
    add_options(parser, StudySettings)
    parser.add_argument(
        "--against",
        nargs="+",
        default=["rk4:0.0005"],
        metavar="INTEGRATOR:TIMESTEP",
        help="integrations to replay the learned controllers under (default rk4:0.0005)",
    )
    parser.add_argument(
        "--draws", type=int, default=5, help="replays per integration, masses apart (default 5)"
    )
    parser.add_argument("--study-db", help="a study database to compare the best fitness with")
    parser.add_argument("--out", help="default benchmarks/results/learned_transfer.json")
    parser.add_argument("--report", action="store_true", help="print the stored results only")
    args = parser.parse_args(argv)
    settings = from_args(StudySettings, args, parser)
    for integration in args.against:
        try:
            parse_integration(integration)
        except ValueError as error:
            parser.error(f"--against: {error}")
    try:
        args.frameworks = choose_all(args.frameworks, list(FRAMEWORKS), "framework")
    except FieldError as error:
        parser.error(f"--frameworks: {error}")
    if args.draws < 1:
        parser.error(f"--draws must be >= 1, got {args.draws}")
    if args.study_db and not Path(args.study_db).is_file():
        parser.error(f"--study-db: no file {args.study_db}")
    own = f"{settings.integrator or 'preset'}:{settings.timestep or 'preset'}"
    out = Path(args.out or "benchmarks/results/learned_transfer.json")
    identity = {
        "physics": settings.physics,
        "integration": own,
        "evaluations": settings.evaluations,
        "max_episode_steps": settings.max_episode_steps,
        "draws": args.draws,
    }
    results = json.loads(out.read_text()) if out.exists() else {**identity, "runs": {}}
    if {k: results.get(k) for k in identity} != identity:
        parser.error(f"{out} holds other settings: pass the same, or another --out")
    keys = [f"{f}/{r}" for r in args.robots for f in args.frameworks]
    if not args.report:
        for key in keys:
            framework, robot = key.split("/")
            found = results["runs"].setdefault(key, {"against": {}})
            missing = [a for a in args.against if a not in found["against"]]
            if "own" not in found or missing:
                print(f"{key}: learning {settings.evaluations} evaluations", flush=True)
                fresh = learn_again(framework, robot, settings, args.against, args.draws)
                fresh["against"] = {**found["against"], **fresh["against"]}
                found.update(fresh)
            if args.study_db:
                found["study_cm_s"] = study_best(
                    Path(args.study_db),
                    framework,
                    robot,
                    settings.evaluations,
                    settings.max_episode_steps * CONTROL_PERIOD,
                )
            save(out, results)
    print("\n".join(summarise(results, keys, args.against)))
    return results


if __name__ == "__main__":
    main()
