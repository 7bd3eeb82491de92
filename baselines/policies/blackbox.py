"""SB3 policies whose torch parameters are exactly what a black-box optimiser searches.

Each policy is an SB3 policy whose parameters are the flat vector of its controller
(spider CPG: 18 values): SB3's ``policy.parameters_to_vector()`` and
``policy.load_from_vector(vector)`` move between the two, in float64 (the parameters'
dtype), so that the vector an optimiser asked for is exactly the one evaluated. They
have SB3's ``predict(obs, state, episode_start, deterministic)``. The controllers
themselves live in :mod:`baselines.controllers` and know nothing of SB3.

============  ===================================================  ======================
alias         controller                                           initial population
============  ===================================================  ======================
CpgPolicy     :class:`~baselines.controllers.CpgController`, open  N(0, 1) per parameter
              loop; its oscillator state travels in ``state``
AnnPolicy     :class:`~baselines.controllers.AnnNetwork`, closed   U(-1, 1) per parameter
              loop on the ModBot observation
MlpPolicy     a small tanh MLP for any Box action space, its       U(-1, 1) per parameter
              output squashed and rescaled to the action box
============  ===================================================  ======================

CpgPolicy and AnnPolicy also expose ``batch_controller``, which lets
:class:`~baselines.evaluation.BatchEvaluator` run a whole population in MuJoCo at once;
MlpPolicy has none and is evaluated episode by episode.
"""

from __future__ import annotations

import itertools
import math
from typing import Any, ClassVar

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy
from torch import nn
from torch.nn.utils import vector_to_parameters

from baselines.controllers import AnnController, AnnNetwork, CpgController
from baselines.controllers.ann import HIDDEN_WIDTH, HINGE_WIDTH, ORIENTATION_WIDTH
from modbot_gym.body import Body
from modbot_gym.env import observation_size
from modbot_gym.task import CONTROL_PERIOD

__all__ = ["AnnPolicy", "BlackBoxPolicy", "CpgPolicy", "MlpPolicy"]


class BlackBoxPolicy(BasePolicy):
    """Base of the policies black-box algorithms search; its parameters are one vector.

    Subclasses set ``initial_std`` (the standard deviation of their initial population,
    which CMA-ES takes as its step size) and implement
    :meth:`sample_initial_population`.
    """

    initial_std: ClassVar[float] = 1.0

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Box, **kwargs):
        if not isinstance(action_space, spaces.Box):
            raise ValueError(f"{type(self).__name__} needs a Box action space, got {action_space}")
        super().__init__(observation_space, action_space, **kwargs)

    @classmethod
    def env_kwargs(cls, env: Any) -> dict[str, Any]:
        """Constructor arguments a policy takes from a ModBot environment (default none)."""
        return {}

    @property
    def batch_controller(self):
        """The batched controller for :class:`~baselines.evaluation.BatchEvaluator`, or None."""
        return None

    @property
    def num_params(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def load_from_vector(self, vector: np.ndarray) -> None:
        """Load a flat vector of :attr:`num_params` values into the parameters.

        SB3's would round the vector to float32; here it keeps the parameters' dtype
        (float64), so ``parameters_to_vector()`` gives back exactly ``vector``.

        Raises:
            ValueError: the vector does not have :attr:`num_params` values.
        """
        vector = np.asarray(vector, dtype=np.float64).ravel()
        if vector.size != self.num_params:
            raise ValueError(f"expected {self.num_params} parameters, got {vector.size}")
        first = next(self.parameters())
        with torch.no_grad():
            vector_to_parameters(
                torch.as_tensor(vector, dtype=first.dtype, device=first.device),
                self.parameters(),
            )

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        raise NotImplementedError

    def forward(self, obs: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        return self._predict(obs, deterministic)


class CpgPolicy(BlackBoxPolicy):
    """The paper's CPG as an SB3 policy; ``predict`` carries the oscillator state.

    The CPG is open loop: the observation only tells how many environments there are.
    Pass the ``state`` that ``predict`` returns back into the next call, with
    ``episode_start`` marking new episodes (as for SB3's recurrent policies, and as
    ``evaluate_policy`` does), and the actions are ``tanh(x)`` of the oscillators at
    each control step.

    Args:
        body: the robot's one-line spec (the couplings come from its tree). RevDE and
            CMA-ES pass it from a ModBot environment in their process (a
            ``DummyVecEnv`` of one, or a :class:`~baselines.vec_env.ModBotVecEnv`).
        control_period: s advanced per call (0.2 s at 5 Hz).
        integrator, initial_state, output: see :class:`~baselines.controllers.CpgController`.
    """

    initial_std = 1.0

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        body: str | Body | None = None,
        control_period: float = CONTROL_PERIOD,
        integrator: str = "expm",
        initial_state: float = math.sqrt(2) / 2,
        output: str = "tanh",
        **kwargs,
    ):
        if body is None:
            raise TypeError(
                "CpgPolicy needs body, the robot's one-line spec: pass policy_kwargs="
                "{'body': ...}, or an environment whose body RevDE/CMAES can read (a ModBot "
                "environment, a DummyVecEnv of them or a ModBotVecEnv)"
            )
        super().__init__(observation_space, action_space, **kwargs)
        self.body = str(body)
        self.control_period = control_period
        self.integrator = integrator
        self.cpg_initial_state = initial_state
        self.output = output
        self.controller = CpgController.from_body(
            Body.parse(self.body),
            control_period=control_period,
            integrator=integrator,
            initial_state=initial_state,
            output=output,
        )
        if action_space.shape != (self.controller.num_hinges,):
            raise ValueError(
                f"the body has {self.controller.num_hinges} hinges but the action space is "
                f"{action_space.shape}"
            )
        self.weights = nn.Parameter(torch.zeros(self.controller.num_params, dtype=torch.float64))

    @classmethod
    def env_kwargs(cls, env: Any) -> dict[str, Any]:
        return {"body": str(env.body), "control_period": env.control_period}

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            body=self.body,
            control_period=self.control_period,
            integrator=self.integrator,
            initial_state=self.cpg_initial_state,
            output=self.output,
        )
        return data

    @property
    def batch_controller(self) -> CpgController:
        return self.controller

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.controller.sample_initial_population(rng, size)

    def _predict(self, observation: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        raise TypeError("the CPG is open loop: call predict(obs, state, episode_start)")

    def predict(
        self,
        observation: np.ndarray,
        state: tuple[np.ndarray, ...] | np.ndarray | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        obs = np.asarray(observation)
        vectorised = obs.ndim > 1
        n_envs = obs.shape[0] if vectorised else 1
        state = (
            np.asarray(state, dtype=np.float64).reshape(n_envs, -1) if state is not None else None
        )
        if state is None:
            state = self.controller.initial_state(n_envs)
        else:
            state = np.array(state, dtype=np.float64).reshape(n_envs, -1)
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(n_envs)
            state[starts] = self.controller.initial_state()
        transition = self.controller.transition(self.parameters_to_vector())
        actions, next_state = self.controller.advance(transition, state)
        actions = np.clip(actions, self.action_space.low, self.action_space.high)
        actions = actions.astype(self.action_space.dtype)
        return (actions if vectorised else actions[0]), next_state


class AnnPolicy(BlackBoxPolicy):
    """The paper's ANN controller as an SB3 policy (deterministic, closed loop).

    Args:
        hinge_width, orientation_width, hidden_width: layer widths (paper: 32 each).
    """

    initial_std = 1.0 / math.sqrt(3.0)  # of U(-1, 1)

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        hinge_width: int = HINGE_WIDTH,
        orientation_width: int = ORIENTATION_WIDTH,
        hidden_width: int = HIDDEN_WIDTH,
        **kwargs,
    ):
        super().__init__(observation_space, action_space, **kwargs)
        n = action_space.shape[0]
        size = observation_size(n)
        if observation_space.shape != (size,):
            raise ValueError(
                f"AnnPolicy reads the ModBot observation (3N + 4 = {size} values for "
                f"{n} hinges), got an observation space of shape {observation_space.shape}"
            )
        self.widths = {
            "hinge_width": hinge_width,
            "orientation_width": orientation_width,
            "hidden_width": hidden_width,
        }
        self.network = AnnNetwork(n, **self.widths, dtype=torch.float64)
        self.controller = AnnController(n, **self.widths)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), **self.widths}

    @property
    def batch_controller(self) -> AnnController:
        return self.controller

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return self.controller.sample_initial_population(rng, size)

    def _predict(self, observation: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        return self.network(observation.double())


class MlpPolicy(BlackBoxPolicy):
    """A deterministic tanh MLP for any Box observation and action space.

    Its last layer is squashed by tanh and rescaled to the action box by SB3.

    Args:
        net_arch: hidden layer widths.
    """

    initial_std = 1.0 / math.sqrt(3.0)

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        net_arch: tuple[int, ...] | list[int] = (16,),
        **kwargs,
    ):
        kwargs.pop("squash_output", None)
        super().__init__(observation_space, action_space, squash_output=True, **kwargs)
        self.net_arch = tuple(net_arch)
        widths = [int(np.prod(observation_space.shape)), *self.net_arch]
        layers: list[nn.Module] = [nn.Flatten()]
        for a, b in itertools.pairwise(widths):
            layers += [nn.Linear(a, b, dtype=torch.float64), nn.Tanh()]
        layers += [nn.Linear(widths[-1], action_space.shape[0], dtype=torch.float64), nn.Tanh()]
        self.net = nn.Sequential(*layers)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "net_arch": self.net_arch}

    def sample_initial_population(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return rng.uniform(-1.0, 1.0, size=(size, self.num_params))

    def _predict(self, observation: torch.Tensor, deterministic: bool = True) -> torch.Tensor:
        return self.net(observation.double())
