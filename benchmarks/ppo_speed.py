"""PPO's environment steps per second against bare environment stepping, side by side.

    python -m benchmarks.ppo_speed                       # spider, paper physics, 10 envs
    python -m benchmarks.ppo_speed --physics revolve2 --updates 2 --vec subproc

For one VecEnv of ``--n-envs`` environments (the paper's 10), three things are timed
over the same number of environment steps (``--updates`` PPO updates of 150 steps per
environment): a bare ``mj_step`` loop over as many MuJoCo steps, in one process;
stepping the VecEnv with random actions; and ``PaperPPO.learn`` (rollouts and updates).
Prints steps per second for each and the share of PPO's wall time spent outside the
simulator (1 - bare / PPO).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from baselines.ppo import make_paper_ppo, make_vec_env_for
from benchmarks.cost_table import sine_gait
from modbot_gym import SUITE, SUITE_SPECS, ModBotEnv


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="spider", choices=SUITE)
    parser.add_argument("--physics", default="paper")
    parser.add_argument("--n-envs", type=int, default=10)
    parser.add_argument("--updates", type=int, default=2)
    parser.add_argument("--vec", choices=["dummy", "subproc"], default="dummy")
    args = parser.parse_args(argv)
    steps = args.updates * 150 * args.n_envs
    vec_cls = DummyVecEnv if args.vec == "dummy" else SubprocVecEnv

    env = ModBotEnv(SUITE_SPECS[args.robot], physics=args.physics)
    data = mujoco.MjData(env.model)
    actions = sine_gait(env.num_hinges, steps).astype(np.float32)
    start = time.perf_counter()
    for t, action in enumerate(actions):
        if t % 150 == 0:
            mujoco.mj_resetData(env.model, data)
        data.ctrl[:] = action
        mujoco.mj_step(env.model, data, nstep=env.frame_skip)
    bare = time.perf_counter() - start

    venv = make_vec_env_for(args.robot, n_envs=args.n_envs, seed=0, vec_env_cls=vec_cls,
                            env_kwargs={"physics": args.physics})  # fmt: skip
    venv.reset()
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps // args.n_envs):
        venv.step(rng.uniform(-1, 1, (args.n_envs, env.num_hinges)).astype(np.float32))
    stepping = time.perf_counter() - start

    model = make_paper_ppo(venv, seed=0)
    start = time.perf_counter()
    model.learn(steps)
    ppo = time.perf_counter() - start
    venv.close()

    print(f"{args.robot}, physics={args.physics}, {args.n_envs} envs ({args.vec}), {steps} steps")
    for label, seconds in (("bare mj_step", bare), ("VecEnv.step", stepping), ("PPO.learn", ppo)):
        print(f"{label:<14}{seconds:8.1f} s{steps / seconds:10.1f} steps/s")
    print(f"PPO spends {100 * (1 - bare / ppo):.0f}% of its wall time outside the simulator")


if __name__ == "__main__":
    main()
