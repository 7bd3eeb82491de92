"""Which artefact of the paper's runs sets the speed scale, and which the order at the start.

    python -m benchmarks.screen                       # all 20 robots, every condition
    python -m benchmarks.screen --robots gecko spider --controllers 20
    python -m benchmarks.screen --report              # the tables from the stored results

Before any learning, each framework's first evaluations are what its initialisation
gives: RevDE's first generation is a random population (CPG weights N(0, 1), ANN
weights U(-1, 1)), PPO's first update collects sampled episodes of its initial policy.
Per robot, ``--controllers`` (50) of each are evaluated for 30 s: random CPGs, random
ANNs, and 10 sampled episodes from each of the initial policies of the study's PPO runs
(``run_seed("drl-ppo", robot, k)``, k = 0, 1, ...), one batch of MuJoCo simulations per
framework and condition. The same controllers run under every condition (paired):

==================  ===========================================================
condition           the model
==================  ===========================================================
``paper``           the paper's text: nominal masses, no springs, hinge damping 0.05
``root-spring``     ``paper`` with a spring of 1 on the core's free joint
``hinge-springs``   ``paper`` with a spring of 1 on every hinge
``core-density``    ``paper`` with the core's rigid body weighed at 1000 kg/m³
``cpg-damping``     CPG only: ``paper`` with a damping of 1 on every joint
``cpg-code``        CPG only: ``paper`` with the CPG as the paper's code ran it
``as-run``          all of them, each framework with its own runs' model and CPG
==================  ===========================================================

(the ANN and PPO runs had no damping of 1 and no CPG, so for them ``cpg-damping`` and
``cpg-code`` are ``paper``). Every condition is integrated by ``--integration`` (default
Euler at 1 ms, the study's: RK4 blows up under a damping of 1, and Euler's damping is
implicit). Per condition and framework the report gives, over the robots, the mean speed
of a random controller, the best of 10 (the first generation, averaged over the
``controllers / 10`` groups of ten: what a learning curve shows at evaluation 10) and the
best of all, against the scale of the authors' own runs after 580 evaluations (their
code's early result plots: CPG+RevDE about 9 cm/s, DRL+PPO about 11.5 cm/s mean best);
and the order of the frameworks by the best of 10.

Results are stored per robot, condition and framework as they finish (``--out``), so an
interrupted screen resumes where it stopped. Cost: one 30 s evaluation per controller,
condition and framework (17 x 50 per robot at the defaults).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from baselines.controllers import AnnController, CpgController
from baselines.controllers.cpg import AS_RUN as AS_RUN_CPG
from baselines.evaluation import BatchEvaluator
from benchmarks.convergence import save, stored_results
from modbot_gym import SUITE, SUITE_SPECS, ModBotEnv, speed_cm_s
from modbot_gym.cli import Parser, add_robots, command, parse_integration
from modbot_gym.model import AS_RUN_CPG_DAMPING, AS_RUN_DENSITY, AS_RUN_STIFFNESS
from modbot_gym.task import MAX_EPISODE_STEPS

FRAMEWORKS = ("cpg-revde", "ann-revde", "drl-ppo")
LABELS = {"cpg-revde": "CPG+RevDE", "ann-revde": "ANN+RevDE", "drl-ppo": "DRL+PPO"}
#: Environment arguments of each condition, for every framework.
CONDITIONS: dict[str, dict[str, float]] = {
    "paper": {},
    "root-spring": {"root_stiffness": AS_RUN_STIFFNESS},
    "hinge-springs": {"stiffness": AS_RUN_STIFFNESS},
    "core-density": {"core_density": AS_RUN_DENSITY},
    "cpg-damping": {},
    "cpg-code": {},
    "as-run": {
        "stiffness": AS_RUN_STIFFNESS,
        "root_stiffness": AS_RUN_STIFFNESS,
        "core_density": AS_RUN_DENSITY,
    },
}
#: What the CPG's runs had on top of a condition: their damping, and the CPG as run.
CPG_DAMPING = {"damping": AS_RUN_CPG_DAMPING, "root_damping": AS_RUN_CPG_DAMPING}
CPG_ONLY = {"cpg-damping": (CPG_DAMPING, {}), "cpg-code": ({}, AS_RUN_CPG)}
CPG_AS_RUN = (CPG_DAMPING, AS_RUN_CPG)
#: Episodes sampled from each initial PPO policy: its first update's worth at 10 envs.
EPISODES_PER_POLICY = 10
#: The authors' own early runs, mean best after 580 evaluations, cm/s.
AUTHORS_SCALE = {"cpg-revde": 9.0, "drl-ppo": 11.5}


def conditions_of(framework: str) -> list[str]:
    """The conditions that differ for ``framework`` (CPG-only ones only for the CPG)."""
    return [c for c in CONDITIONS if framework == "cpg-revde" or c not in CPG_ONLY]


def setting(framework: str, condition: str) -> tuple[dict[str, float], dict[str, Any]]:
    """The environment's model arguments and the CPG's arguments of a condition."""
    env_kwargs = dict(CONDITIONS[condition])
    cpg_kwargs: dict[str, Any] = {}
    if framework == "cpg-revde":
        extra_env, cpg_kwargs = (
            CPG_AS_RUN if condition == "as-run" else CPG_ONLY.get(condition, ({}, {}))
        )
        env_kwargs |= extra_env
    return env_kwargs, cpg_kwargs


class _InitialPolicies:
    """The initial PPO policies as a closed-loop batch controller: sampled actions.

    Simulation ``b`` follows policy ``b // EPISODES_PER_POLICY``; actions are drawn from
    each policy's Gaussian (torch's generator, seeded before the batch), as PPO's first
    rollout draws them.
    """

    open_loop = False

    def __init__(self, policies: list, num_hinges: int):
        self.policies = policies
        self.num_hinges = num_hinges

    def unpack(self, params: np.ndarray) -> None:
        return None

    def forward(self, weights: None, obs: np.ndarray) -> np.ndarray:
        actions = []
        with torch.no_grad():
            for k, policy in enumerate(self.policies):
                rows = obs[k * EPISODES_PER_POLICY : (k + 1) * EPISODES_PER_POLICY]
                dist = policy.get_distribution(torch.as_tensor(rows, dtype=torch.float32))
                actions.append(dist.get_actions(deterministic=False).numpy())
        return np.concatenate(actions).astype(np.float64)


def initial_policies(robot: str, count: int) -> list:
    """The initial policies of the study's first ``count`` PPO runs of ``robot``."""
    from baselines import train
    from baselines.study.runner import run_seed

    out = []
    for repetition in range(count):
        seed = run_seed("drl-ppo", robot, repetition)
        args = train.TrainArgs(algo="ppo", policy="drl", robot=robot, seed=seed, evaluations=10)
        model = train.build_model(args.config())
        model.get_env().close()
        out.append(model.policy)
    return out


def evaluate(robot: str, framework: str, condition: str, args) -> dict[str, Any]:
    """Speeds (cm/s) and divergences of one robot's controllers under one condition."""
    integrator, timestep, _ = parse_integration(args.integration)
    env_kwargs, cpg_kwargs = setting(framework, condition)
    env = ModBotEnv(
        SUITE_SPECS[robot], physics="paper", integrator=integrator, timestep=timestep, **env_kwargs
    )
    rng = np.random.default_rng(SUITE.index(robot))
    if framework == "drl-ppo":
        policies = initial_policies(robot, args.controllers // EPISODES_PER_POLICY)
        controller = _InitialPolicies(policies, env.num_hinges)
        params = np.zeros((len(policies) * EPISODES_PER_POLICY, 1))
        torch.manual_seed(SUITE.index(robot))
    elif framework == "cpg-revde":
        controller = CpgController.from_body(env.body, **cpg_kwargs)
        params = controller.sample_initial_population(rng, args.controllers)
    else:
        controller = AnnController.from_body(env.body)
        params = controller.sample_initial_population(rng, args.controllers)
    start = time.perf_counter()
    evaluator = BatchEvaluator(env, episode_steps=args.episode_steps, nthread=args.threads)
    result = evaluator.evaluate(controller, params)
    seconds = args.episode_steps * env.control_period
    return {
        "speed_cm_s": speed_cm_s(result.fitness, seconds).tolist(),
        "diverged": int(result.diverged.sum()),
        "seconds": time.perf_counter() - start,
    }


def _entry(results: dict, robot: str, framework: str, condition: str) -> dict[str, Any]:
    """A robot's stored evaluations of a framework under a condition (``paper`` for a
    CPG-only condition of another framework)."""
    own = condition if condition in conditions_of(framework) else "paper"
    return results["robots"][robot][framework][own]


def _best_of_10(speeds: Any) -> float:
    """The best of each group of 10, averaged: the first generation's best, in the mean."""
    return float(np.asarray(speeds).reshape(-1, EPISODES_PER_POLICY).max(axis=1).mean())


def summary(results: dict, robots: list[str]) -> dict[str, dict[str, dict[str, float]]]:
    """Per condition and framework, over ``robots``: mean, best of 10, best of all (cm/s),
    evaluations diverged, and on how many robots the framework's best of 10 is highest.

    Only robots with every condition of every framework stored count.
    """
    done = [
        r
        for r in robots
        if all(
            c in results["robots"].get(r, {}).get(f, {})
            for f in FRAMEWORKS
            for c in conditions_of(f)
        )
    ]
    out: dict[str, dict[str, dict[str, float]]] = {}
    for condition in CONDITIONS if done else ():
        entries = {f: [_entry(results, r, f, condition) for r in done] for f in FRAMEWORKS}
        out[condition] = {
            f: {
                "mean": float(np.mean([np.mean(e["speed_cm_s"]) for e in rows])),
                "best_of_10": float(np.mean([_best_of_10(e["speed_cm_s"]) for e in rows])),
                "best": float(np.mean([np.max(e["speed_cm_s"]) for e in rows])),
                "diverged": sum(e["diverged"] for e in rows),
                "robots": len(done),
                "first": 0,
            }
            for f, rows in entries.items()
        }
        for k in range(len(done)):  # who is ahead at the start, robot by robot
            first = max(FRAMEWORKS, key=lambda f: _best_of_10(entries[f][k]["speed_cm_s"]))
            out[condition][first]["first"] += 1
    return out


def report(results: dict, robots: list[str]) -> list[str]:
    """The report's lines: one row per condition, the three frameworks side by side."""
    table = summary(results, robots)
    count = next((v["robots"] for c in table.values() for v in c.values()), 0)
    lines = [
        f"{count} robots, {results['controllers']} controllers per framework and condition, "
        f"{results['integration']}; cm/s, mean over robots of: a random controller's speed "
        "(mean) / the best of 10 (first generation) / the best of all; first: robots on "
        "which the framework's best of 10 is highest",
        "",
        f"{'condition':<15}"
        + "".join(f"{LABELS[f]:>30}" for f in FRAMEWORKS)
        + "   order at the start (best of 10)",
    ]
    for condition, row in table.items():
        cells = "".join(
            f"{row[f]['mean']:>8.2f} /{row[f]['best_of_10']:6.2f} /{row[f]['best']:6.2f}"
            f" {row[f]['first']:>2}" + (f"!{row[f]['diverged']}" if row[f]["diverged"] else "  ")
            for f in FRAMEWORKS
        )
        order = " > ".join(LABELS[f] for f in sorted(row, key=lambda f: -row[f]["best_of_10"]))
        lines.append(f"{condition:<15}{cells}   {order}")
    scale = ", ".join(f"{LABELS[f]} {v} cm/s" for f, v in AUTHORS_SCALE.items())
    lines += ["", f"(!n: n evaluations diverged, scored 0; the authors' scale at 580: {scale})"]
    return lines


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.screen", description=__doc__.splitlines()[0])
    add_robots(parser)
    parser.add_argument(
        "--controllers",
        type=int,
        default=50,
        help=f"per framework and condition, a multiple of {EPISODES_PER_POLICY} (default 50)",
    )
    parser.add_argument(
        "--integration",
        default="euler:0.001",
        metavar="INTEGRATOR:TIMESTEP",
        help="of every condition (default euler:0.001)",
    )
    parser.add_argument(
        "--episode-steps",
        type=int,
        default=MAX_EPISODE_STEPS,
        help="control steps per evaluation (default 150 = 30 s; fewer for smoke tests only)",
    )
    parser.add_argument("--threads", type=int, default=0, help="MuJoCo threads (0: every core)")
    parser.add_argument("--out", default="benchmarks/results/screen.json")
    parser.add_argument("--report", action="store_true", help="print the stored results only")
    args = parser.parse_args(argv)
    if args.controllers < EPISODES_PER_POLICY or args.controllers % EPISODES_PER_POLICY:
        parser.error(f"--controllers must be a multiple of {EPISODES_PER_POLICY}")
    try:
        parse_integration(args.integration)
    except ValueError as error:
        parser.error(f"--integration: {error}")
    out = Path(args.out)
    results = stored_results(out, parser)
    wanted = {
        "controllers": args.controllers,
        "integration": args.integration,
        "episode_steps": args.episode_steps,
    }
    if results and {k: results.get(k) for k in wanted} != wanted:
        stored = ", ".join(f"{k} {results.get(k)}" for k in wanted)
        parser.error(f"{out} holds another screen ({stored}): pass the same, or another --out")
    results = results or {**wanted, "robots": {}}
    if not args.report:
        torch.set_num_threads(1)
        for robot in args.robots:
            row = results["robots"].setdefault(robot, {})
            for framework in FRAMEWORKS:
                for condition in conditions_of(framework):
                    if condition in row.setdefault(framework, {}):
                        continue
                    row[framework][condition] = evaluate(robot, framework, condition, args)
                    done = row[framework][condition]
                    print(f"  {robot} {framework} {condition}: {np.mean(done['speed_cm_s']):.2f} "
                          f"cm/s mean, {done['seconds']:.0f} s", flush=True)  # fmt: skip
                    save(out, results)
    print("\n".join(report(results, args.robots)))
    return results


if __name__ == "__main__":
    main()
