"""PPO as the paper ran it: SB3 PPO with the DRL policy and two learning rates.

The paper's "DRL+PPO" framework (its section "PPO").
One evaluation is one episode of 150 control steps (30 s at 5 Hz), and PPO collects
one episode from each of 10 parallel environments per update::

    10 envs x 150 steps         = 1_500 timesteps per update = 10 evaluations
    1_000 evaluations / 10      = 100 updates
    100 updates x 1_500 steps   = 150_000 timesteps          (PAPER_TOTAL_TIMESTEPS)

so ``make_paper_ppo(make_vec_env_for("spider")).learn(PAPER_TOTAL_TIMESTEPS)`` is one run
of the paper's budget. Every update runs 4 epochs of 2 minibatches of 750 steps.

==================  =============================  ===========================
setting             value                          SB3 argument
==================  =============================  ===========================
parallel episodes   10                             ``n_envs`` of the VecEnv
steps per update    150 per env                    ``n_steps``
minibatch           750                            ``batch_size``
epochs              4                              ``n_epochs``
discount, GAE       0.99, 0.95                     ``gamma``, ``gae_lambda``
clip, entropy, vf   0.2, 0.01, 0.5                 ``clip_range``, ``ent_coef``, ``vf_coef``
gradient norm       0.5                            ``max_grad_norm``
learning rates      actor 1e-2, critic 5e-4        ``learning_rate`` x ``lr_scale``
==================  =============================  ===========================

Both learning rates decay linearly to 0: ``learning_rate`` is the schedule
``1e-2 * progress_remaining`` and the critic's parameter group of
:class:`~baselines.policies.drl.DrlPolicy` carries ``lr_scale = 5e-4 / 1e-2 = 0.05``;
:class:`PaperPPO` sets each group to ``schedule(progress_remaining) * lr_scale``. SB3
evaluates the schedule after each rollout, so update ``k`` of 100 runs at
``(1 - k / 100)`` times the initial rates and the last one at 0; the policy that update
would make is never evaluated within the budget of 1000 evaluations anyway.

Vectorisation: :data:`DEFAULT_VEC_ENV_CLS` is :class:`~baselines.vec_env.ModBotVecEnv`:
the 10 environments are one ``mujoco.batch`` stepped on every core (``nthread``), with
the transitions of ``DummyVecEnv`` over the same environments and no process per
environment (``benchmarks/vector_speed.py`` and ``benchmarks/ppo_speed.py`` measure it;
``docs/vector.md`` has the figures). ``vec_env_cls=DummyVecEnv`` or ``SubprocVecEnv`` (``-params
vec_env:dummy`` or ``vec_env:subproc`` on the command line) gives SB3's (the figures
from before the batched VecEnv, when ``SubprocVecEnv`` was the default, are in
``benchmarks/results/notes.md``). Scripts that use ``SubprocVecEnv`` need the ``if
__name__ == "__main__":`` guard (workers start by forkserver).
"""

from __future__ import annotations

import copy
from typing import Any, ClassVar

from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv
from stable_baselines3.common.utils import LinearSchedule
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv
from torch import optim

from baselines.policies.drl import DrlPolicy
from baselines.vec_env import ModBotVecEnv, is_modbot, make_vec_env, resolve_env
from modbot_gym.body import Body
from modbot_gym.task import MAX_EPISODE_STEPS

__all__ = [
    "ACTOR_LEARNING_RATE",
    "CRITIC_LEARNING_RATE",
    "DEFAULT_VEC_ENV_CLS",
    "PAPER_N_ENVS",
    "PAPER_PPO_KWARGS",
    "PAPER_TOTAL_TIMESTEPS",
    "PaperPPO",
    "make_paper_ppo",
    "make_vec_env_for",
]

#: The actor's initial learning rate (the paper's code).
ACTOR_LEARNING_RATE = 1e-2
#: The critic's initial learning rate (the paper's code).
CRITIC_LEARNING_RATE = 5e-4
#: Parallel environments, one episode each per update ("10 agents").
PAPER_N_ENVS = 10
#: 1000 evaluations of 150 control steps: 100 updates of 10 x 150 timesteps (150 000).
PAPER_TOTAL_TIMESTEPS = 1000 * MAX_EPISODE_STEPS
#: The vectorisation of ModBot environments: all of them in one MuJoCo batch (module
#: docstring).
DEFAULT_VEC_ENV_CLS: type[VecEnv] = ModBotVecEnv

#: The paper's PPO hyperparameters, for ``PaperPPO("DrlPolicy", env, **PAPER_PPO_KWARGS)``
#: with ``env`` of :data:`PAPER_N_ENVS` environments.
PAPER_PPO_KWARGS: dict[str, Any] = {
    "n_steps": MAX_EPISODE_STEPS,  # one whole episode per environment and update
    "batch_size": 750,
    "n_epochs": 4,
    "gamma": 0.99,
    "gae_lambda": 0.95,
    "clip_range": 0.2,
    "ent_coef": 0.01,
    "vf_coef": 0.5,
    "max_grad_norm": 0.5,
    # From ACTOR_LEARNING_RATE at progress_remaining = 1 down to 0 at progress_remaining = 0.
    "learning_rate": LinearSchedule(ACTOR_LEARNING_RATE, 0.0, 1.0),
    "policy_kwargs": {
        "actor_lr_scale": 1.0,
        "critic_lr_scale": CRITIC_LEARNING_RATE / ACTOR_LEARNING_RATE,
    },
}


class PaperPPO(PPO):
    """SB3 PPO whose optimizer groups each learn at the schedule times their own scale.

    Each parameter group may carry ``lr_scale`` (default 1) and ``name``;
    :class:`~baselines.policies.drl.DrlPolicy` builds the groups ``"actor"`` and
    ``"critic"``. Before every update the group's learning rate is set to
    ``lr_schedule(progress_remaining) * lr_scale`` and logged as
    ``train/learning_rate_<name>``, next to SB3's ``train/learning_rate`` (the schedule
    itself). Everything else, ``save``/``load`` included, is SB3's PPO; ``"DrlPolicy"``
    is a policy alias.

    ``PaperPPO.load`` is SB3's: it unpickles part of the file, and a doctored file runs
    any code it carries. Load only files you trust; ``baselines.enjoy`` replays a run
    folder without it, reading only the policy's weights with
    ``torch.load(weights_only=True)``.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **PPO.policy_aliases,
        "DrlPolicy": DrlPolicy,
    }

    def hyperparameters(self) -> dict[str, Any]:
        """The run's hyperparameters, as ``baselines.train`` reports them.

        The rollout and update settings, then the clip range and the learning rates at
        the start (the schedules' values at ``progress_remaining = 1``): the schedule's
        and each named parameter group's (``learning_rate_actor``, ``_critic``).
        """
        names = ["n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "ent_coef"]
        names += ["vf_coef", "max_grad_norm", "n_envs"]
        out: dict[str, Any] = {name: getattr(self, name) for name in names}
        out["clip_range"] = float(self.clip_range(1.0))
        out["learning_rate"] = float(self.lr_schedule(1.0))
        for group in self.policy.optimizer.param_groups:
            if "name" in group:
                rate = float(self.lr_schedule(1.0)) * group.get("lr_scale", 1.0)
                out[f"learning_rate_{group['name']}"] = rate
        return out

    def _update_learning_rate(self, optimizers: list[optim.Optimizer] | optim.Optimizer) -> None:
        base = self.lr_schedule(self._current_progress_remaining)
        self.logger.record("train/learning_rate", base)
        for optimizer in optimizers if isinstance(optimizers, list) else [optimizers]:
            for index, group in enumerate(optimizer.param_groups):
                group["lr"] = base * group.get("lr_scale", 1.0)
                name = group.get("name", str(index))
                self.logger.record(f"train/learning_rate_{name}", group["lr"])


def make_vec_env_for(
    env_id_or_body: str | Body,
    n_envs: int = PAPER_N_ENVS,
    seed: int | None = None,
    vec_env_cls: type[VecEnv] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    nthread: int = 0,
) -> VecEnv:
    """``n_envs`` copies of one robot's environment, as one VecEnv.

    Args:
        env_id_or_body: a Gymnasium id (``"ModBot-Spider-v0"``), a suite name
            (``"spider"``), a body's one-line spec, or a :class:`~modbot_gym.body.Body`.
        n_envs: parallel environments (paper: 10).
        seed: environment ``i`` is reset with ``seed + i`` first; ``None`` for random.
        vec_env_cls: :class:`~baselines.vec_env.ModBotVecEnv` (one MuJoCo batch, the
            default for ModBot environments), or SB3's ``DummyVecEnv`` or
            ``SubprocVecEnv`` over monitored ``gym.make`` environments (the default for
            other ids: ``SubprocVecEnv``, or ``DummyVecEnv`` for one env).
        env_kwargs: arguments of :class:`~modbot_gym.env.ModBotEnv`, e.g.
            ``{"physics": "revolve2"}``, and ``max_episode_steps``.
        nthread: MuJoCo threads of a :class:`~baselines.vec_env.ModBotVecEnv`; 0 uses
            every core.
    """
    kwargs = dict(env_kwargs or {})
    if vec_env_cls is None and is_modbot(env_id_or_body):
        vec_env_cls = DEFAULT_VEC_ENV_CLS
    if vec_env_cls is ModBotVecEnv:
        return make_vec_env(
            env_id_or_body, n_envs, seed, env_kwargs=kwargs, vec_env_kwargs={"nthread": nthread}
        )
    env_id, kwargs = resolve_env(env_id_or_body, kwargs)
    return sb3_make_vec_env(
        env_id,
        n_envs=n_envs,
        seed=seed,
        vec_env_cls=vec_env_cls or (SubprocVecEnv if n_envs > 1 else DummyVecEnv),
        env_kwargs=kwargs,
    )


def make_paper_ppo(env: GymEnv, seed: int | None = None, **overrides: Any) -> PaperPPO:
    """``PaperPPO("DrlPolicy", env, **PAPER_PPO_KWARGS)`` with ``overrides`` on top.

    Args:
        env: the environments, e.g. ``make_vec_env_for("spider")`` (paper: 10 of them).
        seed: seeds torch, numpy and the action sampling of PPO.
        **overrides: PPO arguments that replace the paper's; ``policy_kwargs`` are
            merged into the paper's policy arguments.
    """
    kwargs = copy.deepcopy(PAPER_PPO_KWARGS)
    kwargs["policy_kwargs"].update(overrides.pop("policy_kwargs", None) or {})
    kwargs.update(overrides)
    return PaperPPO("DrlPolicy", env, seed=seed, **kwargs)
