"""Population evaluation: one RevDE generation (30 candidates) three ways, side by side.

    python -m benchmarks.population                       # spider, paper physics
    python -m benchmarks.population --robot gecko --physics revolve2 --repeats 3

- batched: :class:`baselines.evaluation.BatchEvaluator` (mujoco.batch on every core);
- sequential: the Gymnasium environment, one candidate after another (RevDE's
  ``batched=False`` path, through SB3's VecEnv and the policy's ``predict``);
- bare: a single-thread ``mj_step`` loop on the same compiled model with the same
  targets, the raw cost of the physics.

Prints min / median / max seconds per generation over the repeats, evaluations per
second, the speed-up of batched over sequential, and the parallel efficiency of the
batched path: (bare time / batched time) / cores.
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import mujoco
import numpy as np

import modbot_gym  # noqa: F401
from baselines import RevDE
from benchmarks._machine import machine_line
from modbot_gym import MAX_EPISODE_STEPS, env_id
from modbot_gym.cli import (
    FieldError,
    NamesAction,
    Parser,
    add_physics,
    add_robots,
    check_physics,
    command,
)

POPULATION = 30


def bare_generation(model: mujoco.MjModel, frame_skip: int, targets: np.ndarray) -> None:
    """Every candidate's episode in a plain single-thread mj_step loop (open loop)."""
    data = mujoco.MjData(model)
    for candidate in targets:
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        for target in candidate:
            data.ctrl[:] = target
            mujoco.mj_step(model, data, nstep=frame_skip)


def timed(repeats: int, fn, *args) -> np.ndarray:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - start)
    return np.array(times)


def row(label: str, times: np.ndarray) -> str:
    med = float(np.median(times))
    return f"{label:<34}{times.min():8.2f}{med:9.2f}{times.max():8.2f}{POPULATION / med:10.1f}"


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.population", description=__doc__.splitlines()[0])
    add_robots(parser, "--robot", "spider")
    add_physics(parser, "paper")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--policies",
        nargs="+",
        action=NamesAction,
        names=("CpgPolicy", "AnnPolicy", "MlpPolicy"),
        what="policy",
        default=["CpgPolicy", "AnnPolicy"],
        help="a,b or a b (default CpgPolicy AnnPolicy)",
    )
    args = parser.parse_args(argv)
    physics = {"physics": args.physics, "timestep": args.timestep, "integrator": args.integrator}
    try:
        check_physics(**physics)
    except FieldError as error:
        raise parser.fail(error) from None
    cores = os.cpu_count() or 1

    print(machine_line(), flush=True)
    print(f"{args.robot}, physics={args.physics}, {POPULATION} candidates, {cores} cores")
    print(f"{'path':<34}{'min s':>8}{'median s':>9}{'max s':>8}{'evals/s':>10}")
    for policy in args.policies:
        env = gym.make(env_id(args.robot), **physics)
        batched = RevDE(policy, env, seed=0)
        sequential = RevDE(policy, gym.make(env_id(args.robot), **physics), seed=0, batched=False)
        rng = np.random.default_rng(0)
        candidates = batched.policy.sample_initial_population(rng, POPULATION)
        fast = timed(args.repeats, batched.evaluate_population, candidates)
        slow = timed(args.repeats, sequential.evaluate_population, candidates)
        print(row(f"{policy}: batched, {cores} threads", fast))
        print(row(f"{policy}: sequential Gymnasium", slow))
        ratio = np.median(slow) / np.median(fast)
        line = f"{policy}: batched is {ratio:.2f}x the sequential path"
        if policy == "CpgPolicy":
            unwrapped = env.unwrapped
            controller = batched.policy.controller
            targets = controller.targets(candidates, MAX_EPISODE_STEPS).astype(np.float32)
            bare = timed(
                args.repeats, bare_generation, unwrapped.model, unwrapped.frame_skip, targets
            )
            print(row(f"{policy}: bare mj_step, 1 thread", bare))
            efficiency = np.median(bare) / np.median(fast) / cores
            line += f"; parallel efficiency {100 * efficiency:.0f}% of {cores} cores"
        print(line)
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
