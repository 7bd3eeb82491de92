"""PPO's environment steps per second against bare simulator stepping, side by side.

    python -m benchmarks.ppo_speed                       # spider, paper physics, dummy and batched
    python -m benchmarks.ppo_speed --physics fast --updates 2
    python -m benchmarks.ppo_speed --physics revolve2 --vec subproc

For each VecEnv of ``--vec`` (``dummy``: SB3's ``DummyVecEnv``, ``subproc``:
``SubprocVecEnv``, ``batched``: :class:`~baselines.vec_env.ModBotVecEnv`, PPO's
default) over ``--n-envs`` environments (the paper's 10), three things are timed over
the same number of environment steps (``--updates`` PPO updates of 150 steps per
environment): ``PaperPPO.learn`` (rollouts and updates) first, recording the actions it
sends; then the bare simulator over the same actions and MuJoCo steps (a one-thread
``mj_step`` loop for ``dummy``, which steps on one core; ``mujoco.batch`` on every core
for the others); and stepping the VecEnv with those actions. All three simulate the same
targets: under the stiff servos of ``paper`` a step's cost depends on the actions (random
targets that slam the hinges make more contact work than PPO's early, small actions),
so a reference stepping other actions is no reference. Prints steps per second for each
and the share of PPO's wall time spent outside the simulator (1 - bare / PPO).
``--physics`` takes what :func:`benchmarks.vector_speed.physics_kwargs` takes
(``paper``, ``fast``, overrides), ``--timestep`` and ``--integrator`` override its
integration.
``--torch-threads`` (default 1, as ``baselines.train`` runs; 0 keeps torch's default of
one per core) sets torch's threads: PPO's networks are small, and more threads only
fight MuJoCo's for the cores.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np
import torch
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnvWrapper

from baselines.ppo import make_paper_ppo, make_vec_env_for
from baselines.vec_env import ModBotVecEnv
from benchmarks._machine import machine_line
from benchmarks.vector_speed import bare_batch, physics_kwargs
from modbot_gym import MAX_EPISODE_STEPS, SUITE_SPECS, ModBotEnv
from modbot_gym.cli import Parser, add_physics, add_robots, command

VEC_ENVS = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv, "batched": ModBotVecEnv}


class ActionRecorder(VecEnvWrapper):
    """A VecEnv that keeps every batch of actions sent to it, as they were sent."""

    def __init__(self, venv) -> None:
        super().__init__(venv)
        self.actions: list[np.ndarray] = []

    def step_async(self, actions: np.ndarray) -> None:
        self.actions.append(np.array(actions, dtype=np.float32, copy=True))
        self.venv.step_async(actions)

    def step_wait(self):
        return self.venv.step_wait()

    def reset(self):
        return self.venv.reset()


def bare_seconds(env: ModBotEnv, vec: str, actions: np.ndarray) -> float:
    """Seconds of the bare simulator for ``actions`` (steps, n_envs, hinges), each
    environment reset every episode as the VecEnv resets it."""
    targets = np.clip(actions, -1.0, 1.0)
    start = time.perf_counter()
    if vec == "dummy":  # one environment after another, on one core
        data = mujoco.MjData(env.model)
        for t, batch in enumerate(targets):
            for target in batch:
                if t % MAX_EPISODE_STEPS == 0:
                    mujoco.mj_resetData(env.model, data)
                data.ctrl[:] = target
                mujoco.mj_step(env.model, data, nstep=env.frame_skip)
    else:  # all environments in one batch, on every core
        step, _ = bare_batch(env, targets.shape[1])
        for batch in targets:
            step(batch)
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
        make = {
            "n_envs": args.n_envs,
            "seed": 0,
            "vec_env_cls": VEC_ENVS[vec],
            "env_kwargs": kwargs,
        }
        recorder = ActionRecorder(make_vec_env_for(args.robot, **make))
        model = make_paper_ppo(recorder, seed=0)
        start = time.perf_counter()
        model.learn(steps)
        ppo = time.perf_counter() - start
        recorder.close()
        actions = np.stack(recorder.actions)

        bare = bare_seconds(env, vec, actions)
        venv = make_vec_env_for(args.robot, **make)
        venv.reset()
        start = time.perf_counter()
        for batch in actions:
            venv.step(batch)
        stepping = time.perf_counter() - start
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
