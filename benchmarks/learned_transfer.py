"""Do learned gaits keep their speed under a finer integration? A study's runs, learned again.

    python -m benchmarks.learned_transfer --robots insect babyb \
        --physics paper --integrator euler --timestep 0.001 --against rk4:0.0005 rk4:0.00025

The convergence benchmark checks an integration on random controllers; an optimiser may
still find gaits that lean on the integration's error, and a learned gait is faster and
harder on the integrator than a random one. So for every robot and framework this learns
the study's repetition-0 run again (``baselines.study``'s seed and settings, so the same
run: its best fitness is printed beside the study database's, with ``--study-db``), and
evaluates what it learned, one deterministic episode (what ``baselines.enjoy`` replays):
the best controller of a RevDE or CMA-ES run, the final policy's mean action of a PPO run,

- under its own integration: the learned speed, reproduced;
- under its own integration with the core's mass changed by 1e-6: the chaos floor, how far
  the gait moves by chaos alone;
- under each ``--against`` integration of the same model.

A gait whose speed changes under a finer step by no more than the chaos floor moves it was
not found by leaning on the step. Each run costs one study run (``--evaluations`` 30 s
episodes, default 1000, on one core). Results are stored per run as they finish (``--out``,
default ``benchmarks/results/learned_transfer.json``), so an interrupted run resumes.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import gymnasium as gym
import numpy as np

from baselines import train
from baselines.black_box import BlackBoxAlgorithm
from baselines.callbacks import FitnessLogger
from baselines.frameworks import DEFAULT_FRAMEWORKS, FRAMEWORKS
from baselines.study.runner import StudySettings, run_seed, single_threaded, train_config
from baselines.video import replay
from benchmarks.convergence import save
from modbot_gym import speed_cm_s
from modbot_gym.cli import ListAction, Parser, add_options, add_robots, from_args, parse_integration
from modbot_gym.task import CONTROL_PERIOD

CHAOS = 1.000001  # the core's mass, relative


def speed(model, config: train.TrainConfig, integration: str | None, chaos: bool) -> float:
    """One deterministic episode of the model's learned controller, cm/s."""
    kwargs = dict(config.env_kwargs)
    if integration is not None:
        integrator, timestep, _ = parse_integration(integration)
        kwargs.update(integrator=integrator, timestep=timestep)
    env = gym.make(
        "ModBot-v0", body=config.body, max_episode_steps=config.max_episode_steps, **kwargs
    )
    if chaos:
        model_ = env.unwrapped.model
        model_.body_mass[model_.body("core").id] *= CHAOS
    info, _ = replay(model, env)
    env.close()
    return float(info["speed_cm_s"])


def study_best(
    db: Path, framework: str, robot: str, evaluations: int, seconds: float
) -> float | None:
    """The study database's repetition-0 best speed of the run, cm/s, if it is done."""
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as conn:
        row = conn.execute(
            "SELECT MAX(e.fitness) FROM evaluations e JOIN runs r ON r.id = e.run_id "
            "WHERE r.framework = ? AND r.robot = ? AND r.repetition = 0 AND r.status = 'done' "
            "AND e.evaluation <= ?",
            (framework, robot, evaluations),
        ).fetchone()
    return None if row[0] is None else speed_cm_s(row[0], seconds)


def learn_again(framework: str, robot: str, settings: StudySettings, against: list[str]) -> dict:
    config = train_config(framework, robot, run_seed(framework, robot, 0), settings)
    seconds = config.max_episode_steps * CONTROL_PERIOD
    with single_threaded():
        model = train.build_model(config)
        recorder = FitnessLogger(None, seconds, max_evaluations=config.evaluations)
        model.learn(config.total_timesteps, callback=recorder)
        if isinstance(model, BlackBoxAlgorithm):
            model.policy.load_from_vector(model.best_params)
        found = {
            "best_cm_s": speed_cm_s(max(recorder.fitness), seconds),
            "own": speed(model, config, None, chaos=False),
            "chaos": speed(model, config, None, chaos=True),
            "against": {a: speed(model, config, a, chaos=False) for a in against},
        }
        model.get_env().close()
    return found


def summarise(results: dict, keys: list[str], against: list[str]) -> list[str]:
    header = f"{'run':<22}{'best':>8}{'own':>8}{'chaos':>8}" + "".join(f"{a:>16}" for a in against)
    lines = [
        f"learned under {results['integration']} ({results['physics']} model), "
        f"{results['evaluations']} evaluations; deterministic speeds, cm/s",
        header,
    ]
    for key in keys:
        if key not in results["runs"]:
            continue
        r = results["runs"][key]
        cells = [r["best_cm_s"], r["own"], r["chaos"], *(r["against"].get(a) for a in against)]
        study = r.get("study_cm_s")
        line = f"{key:<22}" + "".join(
            f"{'—' if v is None else f'{v:.2f}':>{8 if i < 3 else 16}}" for i, v in enumerate(cells)
        )
        if study is not None:
            line += f"   study {study:.2f}" + (
                " (same)" if np.isclose(study, r["best_cm_s"]) else ""
            )
        lines.append(line)
    lines.append(
        "best: the run's best evaluation; own: the learned controller replayed; chaos: the "
        f"same with the core's mass x {CHAOS}"
    )
    return lines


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
    unknown = [f for f in args.frameworks if f not in FRAMEWORKS]
    if unknown:
        parser.error(f"--frameworks: unknown framework {unknown[0]!r}")
    if args.study_db and not Path(args.study_db).is_file():
        parser.error(f"--study-db: no file {args.study_db}")
    own = f"{settings.integrator or 'preset'}:{settings.timestep or 'preset'}"
    out = Path(args.out or "benchmarks/results/learned_transfer.json")
    identity = {
        "physics": settings.physics,
        "integration": own,
        "evaluations": settings.evaluations,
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
                fresh = learn_again(framework, robot, settings, args.against)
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
