"""Does PPO's lead rest on its exploration noise? Its final policies, mean action against sampled.

    gunzip -k docs/study/study.sqlite.gz
    python -m benchmarks.ppo_sampling --db docs/study/study.sqlite
    python -m benchmarks.ppo_sampling --db docs/study/study.sqlite --report

PPO learns with sampled actions: every evaluation it logs, its best of 1000 included, is
an episode of the Gaussian policy, while its replays (``study replay``, ``enjoy``) take
the mean action. For every done DRL+PPO run of a study this scores the final policy
(the ``controllers`` table) both ways with the honest score, :func:`baselines.evaluate`:
``--draws`` starts within ±0.01 rad, the same starts for both, under the runs' own
integration (DRL+PPO's: the study's, unless it has one of its own); sampled actions are
seeded. It also reads the policy's final action
standard deviation, ``exp(log_std)`` averaged over its hinges (it starts at 1 rad). The
report gives per robot and over all runs the mean-action and sampled speeds, their
ratio, and the action SD, against the best speed in learning.

Results are stored per run as they finish (``--out``), so an interrupted run resumes.
Cost: ``2 x --draws`` 30 s episodes per run, batched (100 runs of the paper's study at
20 draws: 4000 episodes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from baselines.scoring import evaluate
from baselines.study.database import Database
from baselines.study.replay import learned_model, own_integration, replay_env
from benchmarks.convergence import save, stored_results
from modbot_gym import speed_cm_s
from modbot_gym.cli import Parser, command

FRAMEWORK = "drl-ppo"


def score_run(db: Database, key: tuple[str, str, int], draws: int, integration: str) -> dict:
    """A run's final policy: mean-action and sampled honest scores, and its action SD."""
    config, model = learned_model(db, key)
    env = replay_env(config, integration)
    steps = config.max_episode_steps
    mean = evaluate(model, env, draws, deterministic=True, episode_steps=steps, nthread=1)
    sampled = evaluate(model, env, draws, deterministic=False, episode_steps=steps, nthread=1)
    with torch.no_grad():
        action_sd = float(model.policy.log_std.exp().mean())
    return {
        "mean_action": mean.mean,
        "sampled": sampled.mean,
        "mean_action_speeds": list(map(float, mean.speeds)),
        "sampled_speeds": list(map(float, sampled.speeds)),
        "action_sd": action_sd,
    }


def report(results: dict) -> list[str]:
    """Per robot and overall: best in learning, mean-action and sampled speeds, action SD."""
    runs = results["runs"]
    robots = sorted({value["robot"] for value in runs.values()})
    lines = [
        f"{len(runs)} DRL+PPO runs, honest score over {results['draws']} starts ±0.01 rad "
        f"under {results['integration']}; cm/s, mean over the robot's runs",
        "",
        f"{'robot':<11}{'runs':>5}{'best':>8}{'mean action':>13}{'sampled':>9}"
        f"{'sampled/mean':>14}{'action SD':>11}",
    ]

    def row(label: str, chosen: list[dict]) -> str:
        best = np.mean([v["best"] for v in chosen])
        mean = np.mean([v["mean_action"] for v in chosen])
        sampled = np.mean([v["sampled"] for v in chosen])
        sd = np.mean([v["action_sd"] for v in chosen])
        return (
            f"{label:<11}{len(chosen):>5}{best:8.2f}{mean:13.2f}{sampled:9.2f}"
            f"{sampled / mean if mean else float('nan'):14.2f}{sd:11.3f}"
        )

    for robot in robots:
        lines.append(row(robot, [v for v in runs.values() if v["robot"] == robot]))
    lines += ["", row("all", list(runs.values()))]
    sampled_ahead = sum(v["sampled"] > v["mean_action"] for v in runs.values())
    lines.append(f"sampled faster than the mean action on {sampled_ahead} of {len(runs)} runs")
    return lines


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.ppo_sampling", description=__doc__.splitlines()[0])
    parser.add_argument("--db", required=True, help="a study's SQLite file")
    parser.add_argument("--draws", type=int, default=20, help="starts per run (default 20)")
    parser.add_argument("--out", default="benchmarks/results/ppo_sampling.json")
    parser.add_argument("--report", action="store_true", help="print the stored results only")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.draws < 2:
        parser.error(f"--draws must be >= 2, got {args.draws}")
    out = Path(args.out)
    with Database(args.db, readonly=True) as db:
        integration = own_integration(db.settings(), FRAMEWORK)
        seconds = float(db.settings()["episode_seconds"])
        done = [r for r in db.done_runs() if r.framework == FRAMEWORK]
        results = stored_results(out, parser)
        wanted = {"draws": args.draws, "integration": integration}
        if results and {k: results[k] for k in wanted} != wanted:
            parser.error(f"{out} holds another setting ({results['draws']} draws, "
                         f"{results['integration']}): pass the same, or another --out")  # fmt: skip
        results = results or {**wanted, "runs": {}}
        todo = [] if args.report else [r for r in done if f"{r.robot}/{r.repetition}" not in
                                       results["runs"]]  # fmt: skip
        for run in tqdm(todo, desc="PPO runs", unit="run", disable=args.quiet):
            key = (run.framework, run.robot, run.repetition)
            entry = score_run(db, key, args.draws, integration)
            entry |= {"robot": run.robot, "best": float(speed_cm_s(run.fitness.max(), seconds))}
            results["runs"][f"{run.robot}/{run.repetition}"] = entry
            save(out, results)
    if results["runs"]:
        print("\n".join(report(results)))
    return results


if __name__ == "__main__":
    main()
