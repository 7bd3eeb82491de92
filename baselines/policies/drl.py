"""The paper's DRL policy: a Gaussian actor and a critic, each with its own ANN encoder.

The paper's "DRL-Policy controller" (its section of that name) as a
Stable-Baselines3 :class:`~stable_baselines3.common.policies.ActorCriticPolicy`. With
``N`` hinges and the observation ``obs = (q_t, q_{t-1}, q_{t-2}, quat)`` (``3N`` hinge
angles in rad, newest first, then the core's quaternion ``(w, x, y, z)``)::

    encoder(obs):  h = tanh(W_h q + b_h)              hinge encoder,       3N -> 32
                   o = tanh(W_o quat + b_o)           orientation encoder,  4 -> 32
                   z = tanh(W_z [h, o] + b_z)         hidden layer,        64 -> 32
    actor:         mean = W_a z_pi + b_a              mean head,           32 -> N, rad
                   a ~ Normal(mean, exp(log_std))     log_std: N values, state independent
    critic:        V = W_v z_vf + b_v                 value head,          32 -> 1, m

``z_pi`` and ``z_vf`` come from two encoders of the same shape that share no tensor.
The actor's encoder has the layer names of
:class:`~baselines.controllers.ann.AnnNetwork`, and the deterministic action
``clip(mean, -1, 1)`` is that ANN controller's output for the same weights.

Actions are sampled from the Gaussian; SB3 clips them to the action space's Box
``[-1, 1]`` (rad) before ``env.step`` (``OnPolicyAlgorithm.collect_rollouts``) and in
``predict``, and stores the unclipped sample in the rollout buffer for the log
probabilities. ``log_std`` starts at 0 (standard deviation 1 rad).

Parameters, in ``policy.parameters()`` order (paper widths):

=======================================================  ==========  ===========
block                                                    shape       values
=======================================================  ==========  ===========
``log_std``                                              (N,)        N
``mlp_extractor.actor_encoder.hinge_encoder``            (32, 3N)    96 N + 32
``mlp_extractor.actor_encoder.orientation_encoder``      (32, 4)     160
``mlp_extractor.actor_encoder.hidden``                   (32, 64)    2080
``mlp_extractor.critic_encoder`` (the same three)                    96 N + 2272
``action_net`` (mean head)                               (N, 32)     33 N
``value_net`` (value head)                               (1, 32)     33
=======================================================  ==========  ===========

``226 N + 4577`` values in all (spider, 8 hinges: 6385). The paper's formula
``N (32 + 1) + 2 N (N + 1) + (32 + 1) + 32 (3N + 4 + 1) + 32 (64 + 1)``, that is
``2 N^2 + 131 N + 2273`` (spider: 3449), counts one encoder where actor and critic have
one each, one bias vector of it too few (as for the ANN controller), and ``2 N (N + 1)``
values, two ``N -> N`` layers the text does not describe, where this policy has the
``N`` log-std values.

Initialisation is SB3's default (``ortho_init=True``): orthogonal weights with gain
sqrt(2) in the encoders, 0.01 in the mean head and 1 in the value head, zero biases. The
paper does not say how it initialised its networks.

The optimizer has two parameter groups, ``"actor"`` (actor encoder, mean head,
``log_std``) and ``"critic"`` (critic encoder, value head), each with an ``lr_scale``:
:class:`baselines.ppo.PaperPPO` sets each group's learning rate to the schedule's value
times its scale. Plain SB3 PPO ignores the scales and gives both groups the same rate.
"""

from __future__ import annotations

from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from baselines.controllers.ann import (
    HIDDEN_WIDTH,
    HINGE_WIDTH,
    ORIENTATION_WIDTH,
    ObservationEncoder,
)
from modbot_gym.env import observation_size

__all__ = ["DrlExtractor", "DrlPolicy"]


class DrlExtractor(nn.Module):
    """SB3's ``mlp_extractor`` for :class:`DrlPolicy`: one encoder each for actor and critic.

    Args:
        num_hinges: ``N``.
        **widths: the :class:`ObservationEncoder` arguments, the same for both encoders.
    """

    def __init__(self, num_hinges: int, **widths: Any):
        super().__init__()
        self.actor_encoder = ObservationEncoder(num_hinges, **widths)
        self.critic_encoder = ObservationEncoder(num_hinges, **widths)
        self.latent_dim_pi = self.actor_encoder.output_width
        self.latent_dim_vf = self.critic_encoder.output_width

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        return self.actor_encoder(features)

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        return self.critic_encoder(features)


class DrlPolicy(ActorCriticPolicy):
    """The paper's actor-critic policy for SB3 PPO (see the module docstring).

    The observation space must be ``Box((3N + 4,))`` and the action space ``Box((N,))``;
    ``N`` is read off the action space. The features extractor is SB3's
    ``FlattenExtractor``, which has no parameters, so the two encoders see the raw
    observation.

    Args:
        observation_space, action_space, lr_schedule: as for ``ActorCriticPolicy``.
        hinge_width, orientation_width, hidden_width: the encoder widths (paper: 32 each).
        actor_lr_scale: the actor group's learning rate relative to the schedule.
        critic_lr_scale: the critic group's learning rate relative to the schedule (the
            paper's 5e-4 against the actor's 1e-2 is 0.05; see
            :data:`baselines.ppo.PAPER_PPO_KWARGS`).
        **kwargs: the other ``ActorCriticPolicy`` arguments (``activation_fn`` is the
            encoders' nonlinearity, tanh by default; ``net_arch`` is not used).
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        hinge_width: int = HINGE_WIDTH,
        orientation_width: int = ORIENTATION_WIDTH,
        hidden_width: int = HIDDEN_WIDTH,
        actor_lr_scale: float = 1.0,
        critic_lr_scale: float = 1.0,
        **kwargs: Any,
    ):
        if not isinstance(action_space, spaces.Box) or len(action_space.shape) != 1:
            raise ValueError(f"DrlPolicy needs a Box((N,)) action space, got {action_space}")
        num_hinges = action_space.shape[0]
        size = observation_size(num_hinges)
        if observation_space.shape != (size,):
            raise ValueError(
                f"DrlPolicy needs a ({size},) observation (3N hinge angles, then "
                f"a quaternion) for N = {num_hinges} hinges, got {observation_space.shape}"
            )
        self.num_hinges = num_hinges
        self.widths = {
            "hinge_width": hinge_width,
            "orientation_width": orientation_width,
            "hidden_width": hidden_width,
        }
        self.lr_scales = {"actor": actor_lr_scale, "critic": critic_lr_scale}
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = DrlExtractor(
            self.num_hinges, **self.widths, activation_fn=self.activation_fn
        ).to(self.device)

    def _build(self, lr_schedule: Schedule) -> None:
        super()._build(lr_schedule)
        # SB3 builds one group of all parameters; the paper's actor and critic learn at
        # different rates, so rebuild the optimizer with one group each.
        groups = self.parameter_groups()
        self.optimizer = self.optimizer_class(
            [
                {
                    "params": params,
                    "name": name,
                    "lr_scale": self.lr_scales[name],
                    "lr": lr_schedule(1) * self.lr_scales[name],
                }
                for name, params in groups.items()
            ],
            lr=lr_schedule(1),
            **self.optimizer_kwargs,
        )

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """The actor's and the critic's parameters: ``{"actor": [...], "critic": [...]}``."""
        groups = {
            "actor": [
                *self.mlp_extractor.actor_encoder.parameters(),
                *self.action_net.parameters(),
                self.log_std,
            ],
            "critic": [
                *self.mlp_extractor.critic_encoder.parameters(),
                *self.value_net.parameters(),
            ],
        }
        grouped = [id(p) for params in groups.values() for p in params]
        if len(grouped) != len(set(grouped)) or set(grouped) != {id(p) for p in self.parameters()}:
            raise RuntimeError("every parameter of DrlPolicy must be in exactly one group")
        return groups

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            **self.widths,
            actor_lr_scale=self.lr_scales["actor"],
            critic_lr_scale=self.lr_scales["critic"],
        )
        return data
