"""PPO's environment steps per second against bare simulator stepping, side by side.

    python -m benchmarks.ppo_speed                       # spider, paper physics, dummy and batched
    python -m benchmarks.ppo_speed --physics fast --updates 2
    python -m benchmarks.ppo_speed --physics revolve2 --vec subproc

For each VecEnv of ``--vec`` (``dummy``: SB3's ``DummyVecEnv``, ``subproc``:
``SubprocVecEnv``, ``batched``: :class:`~baselines.vec_env.ModBotVecEnv`, PPO's
default) over ``--n-envs`` environments (the paper's 10), three things are timed over
the same number of environment steps (``--updates`` PPO updates of 150 steps per
environment): the bare simulator over as many MuJoCo steps (a one-thread ``mj_step``
loop for ``dummy``, which steps on one core; ``mujoco.batch`` on every core for the
others); stepping the VecEnv with random actions; and ``PaperPPO.learn`` (rollouts and
updates). Prints steps per second for each and the share of PPO's wall time spent
outside the simulator (1 - bare / PPO). ``--physics`` takes what
:func:`benchmarks.vector_speed.physics_kwargs` takes (``paper``, ``fast``, overrides),
``--timestep`` and ``--integrator`` override its integration.
``--torch-threads`` (default 1, as ``baselines.train`` runs; 0 keeps torch's default of
one per core) sets torch's threads: PPO's networks are small, and more threads only
fight MuJoCo's for the cores.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
import torch
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from baselines.ppo import make_paper_ppo, make_vec_env_for
from baselines.vec_env import ModBotVecEnv
from benchmarks._machine import machine_line
from benchmarks.cost_table import sine_gait
from benchmarks.vector_speed import bare_batch, physics_kwargs
from modbot_gym import MAX_EPISODE_STEPS, SUITE_SPECS, ModBotEnv
from modbot_gym.cli import Parser, add_physics, add_robots, command

VEC_ENVS = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv, "batched": ModBotVecEnv}


def bare_seconds(env: ModBotEnv, vec: str, n_envs: int, steps: int) -> float:
    """Seconds of the bare simulator for ``steps`` environment steps of ``n_envs`` envs."""
    actions = sine_gait(env.num_hinges, steps // n_envs)
    start = time.perf_counter()
    if vec == "dummy":  # one environment after another, on one core
        data = mujoco.MjData(env.model)
        for t in range(steps):
            if t % MAX_EPISODE_STEPS == 0:
                mujoco.mj_resetData(env.model, data)
            data.ctrl[:] = actions[t % len(actions)]
            mujoco.mj_step(env.model, data, nstep=env.frame_skip)
    else:  # all environments in one batch, on every core
        step, _ = bare_batch(env, n_envs)
        for action in actions:
            step(np.broadcast_to(action, (n_envs, env.num_hinges)))
    return time.perf_counter() - start


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.ppo_speed", description=__doc__.splitlines()[0])
    add_robots(parser, "--robot", "spider")
    add_physics(parser, "paper")
    parser.add_argument("--n-envs", type=int, default=10)
    parser.add_argument("--updates", type=int, default=2)
    parser.add_argument("--vec", nargs="+", choices=list(VEC_ENVS), default=["dummy", "batched"])
    parser.add_argument("--torch-threads", type=int, default=1, help="0: torch's default")
    args = parser.parse_args(argv)
    if args.torch_threads > 0:
        torch.set_num_threads(args.torch_threads)
    overrides = {"timestep": args.timestep, "integrator": args.integrator}
    spelled = ",".join(f"{key}={value}" for key, value in overrides.items() if value is not None)
    joint = "," if ":" in args.physics else ":"
    kwargs = physics_kwargs(f"{args.physics}{joint}{spelled}" if spelled else args.physics)
    steps = args.updates * MAX_EPISODE_STEPS * args.n_envs
    env = ModBotEnv(SUITE_SPECS[args.robot], **kwargs)

    print(machine_line(), flush=True)
    for vec in args.vec:
        bare = bare_seconds(env, vec, args.n_envs, steps)
        venv = make_vec_env_for(args.robot, n_envs=args.n_envs, seed=0,
                                vec_env_cls=VEC_ENVS[vec], env_kwargs=kwargs)  # fmt: skip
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

        print(f"{args.robot}, physics={args.physics} {kwargs}, {args.n_envs} envs ({vec}), "
              f"{steps} steps, {torch.get_num_threads()} torch threads")  # fmt: skip
        reference = "bare mj_step" if vec == "dummy" else "bare batch"
        for label, seconds in ((reference, bare), ("VecEnv.step", stepping), ("PPO.learn", ppo)):
            print(f"{label:<14}{seconds:8.1f} s{steps / seconds:10.1f} steps/s")
        print(f"PPO spends {100 * (1 - bare / ppo):.0f}% of its wall time outside the simulator\n")
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
