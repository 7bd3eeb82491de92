"""Environment overhead: ``env.step`` over whole episodes against a bare ``mj_step`` loop.

    python -m benchmarks.env_overhead                    # gecko, paper physics
    python -m benchmarks.env_overhead --robot spider --physics revolve2 --repeats 5

Both sides run the same compiled model for one 150-step episode with the same targets:
150 control updates of ``frame_skip`` MuJoCo steps each. The bare side writes
``data.ctrl`` and calls ``mj_step(model, data, nstep=frame_skip)``; the environment side
is ``ModBotEnv.step`` (observation, reward, divergence check and info included), with
and without Gymnasium's wrappers from ``gym.make``. Runs alternate, so that both see the
same machine; prints min / median / max seconds per episode and the overhead.
"""

from __future__ import annotations

import time

import gymnasium as gym
import mujoco
import numpy as np

from benchmarks._machine import machine_line
from benchmarks.cost_table import sine_gait, time_episode
from modbot_gym import env_id
from modbot_gym.cli import FieldError, Parser, add_physics, add_robots, check_physics, command


def bare_episode(model: mujoco.MjModel, data: mujoco.MjData, frame_skip: int, actions) -> float:
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    start = time.perf_counter()
    for action in actions:
        data.ctrl[:] = action
        mujoco.mj_step(model, data, nstep=frame_skip)
    return time.perf_counter() - start


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.env_overhead", description=__doc__.splitlines()[0])
    add_robots(parser, "--robot", "gecko")
    add_physics(parser, "paper")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    physics = {"physics": args.physics, "timestep": args.timestep, "integrator": args.integrator}
    try:
        check_physics(**physics)
    except FieldError as error:
        raise parser.fail(error) from None

    print(machine_line(), flush=True)
    wrapped = gym.make(env_id(args.robot), **physics)
    env = wrapped.unwrapped
    actions = sine_gait(env.num_hinges).astype(np.float32)
    data = mujoco.MjData(env.model)
    times: dict[str, list[float]] = {"bare mj_step": [], "ModBotEnv.step": [], "gym.make env": []}
    for _ in range(args.repeats):
        times["bare mj_step"].append(bare_episode(env.model, data, env.frame_skip, actions))
        times["ModBotEnv.step"].append(time_episode(env, actions)[0])
        times["gym.make env"].append(time_episode(wrapped, actions)[0])
    print(
        f"{args.robot}, physics={args.physics}: {len(actions)} control steps x "
        f"{env.frame_skip} MuJoCo steps"
    )
    print(f"{'path':<16}{'min s':>8}{'median s':>10}{'max s':>8}{'overhead':>10}")
    base = float(np.median(times["bare mj_step"]))
    for label, values in times.items():
        v = np.array(values)
        over = 100 * (np.median(v) / base - 1)
        print(f"{label:<16}{v.min():8.3f}{np.median(v):10.3f}{v.max():8.3f}{over:9.1f}%")
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
