"""Evaluating a whole population of controllers on one ModBot body in MuJoCo's C code.

:class:`BatchEvaluator` runs one 30 s episode per candidate, every candidate a
simulation of one :class:`mujoco.batch.Batch` stepped on all cores, through
:func:`modbot_gym.rollout.rollout` on :class:`modbot_gym.batch.ModBotBatch`, the stepping
core the vector environments share.
Per control step it costs one ``Batch.step`` call of ``frame_skip`` MuJoCo steps per
simulation (400 at the paper's physics) and, for a closed-loop controller, one batched
numpy forward pass of the whole population; Python runs 150 times per generation, MuJoCo
60 000 times per candidate.

An open-loop controller (the CPG) has its 150 targets computed up front; a closed-loop
one (the ANN) sees the observation of :class:`modbot_gym.ModBotEnv`, built from the
batch's state exactly as the environment builds it. A ``mujoco.rollout`` of the open
loop was the alternative for the CPG: it stores every MuJoCo step's state (30
candidates x 60 000 steps x 40 values, 0.6 GB), where the batch keeps only the current
one, and results are bit-identical either way, so both controllers share this path.

The fitness of a candidate is the return its episode would have in the environment: the
core's xy displacement after the episode, m. A candidate whose simulation diverges
(NaN, Inf, beyond MuJoCo's 1e10 bound or an instability warning, see
:func:`modbot_gym.model.diverged`) scores 0, as its episode return in the environment
is 0, and stops being stepped.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol, TypeAlias

import numpy as np

from modbot_gym.batch import ModBotBatch
from modbot_gym.env import ModBotEnv
from modbot_gym.rollout import Control, Rollout, rollout
from modbot_gym.task import MAX_EPISODE_STEPS

__all__ = [
    "BatchController",
    "BatchEvaluator",
    "ClosedLoopController",
    "Evaluation",
    "OpenLoopController",
    "batch_control",
]


class OpenLoopController(Protocol):
    """A controller whose targets depend on time only, such as the CPG.

    The evaluator computes a whole episode's targets before the first step.
    """

    open_loop: Literal[True]
    #: N, the hinges it drives.
    num_hinges: int

    def targets(self, params: np.ndarray, num_steps: int) -> np.ndarray:
        """(B, num_steps, N) target angles, rad, for the (B, P) parameter vectors."""
        ...


class ClosedLoopController(Protocol):
    """A controller that maps the observation to targets, such as the ANN.

    The evaluator unpacks the parameters once per episode and, at every control step,
    feeds every simulation's observation (:func:`modbot_gym.env.observation`) forward.
    """

    open_loop: Literal[False]
    #: N, the hinges it drives.
    num_hinges: int

    def unpack(self, params: np.ndarray) -> Any:
        """The (B, P) parameter vectors in the form :meth:`forward` takes."""
        ...

    def forward(self, weights: Any, obs: np.ndarray) -> np.ndarray:
        """(B, N) target angles, rad: candidate ``b``'s for observation ``b``, (B, 3N + 4)."""
        ...


#: What :meth:`BatchEvaluator.evaluate` runs: ``open_loop`` tells which of the two it is.
BatchController: TypeAlias = OpenLoopController | ClosedLoopController


@dataclass(frozen=True)
class Evaluation:
    """The outcome of evaluating a population.

    Attributes:
        fitness: (B,) episode returns: xy displacement after the episode, m (0 if diverged).
        steps: (B,) control steps each episode ran (its length, or up to divergence).
        diverged: (B,) whether the simulation blew up.
        record: with ``record=True``, every control step (the
            :class:`~modbot_gym.rollout.Rollout` of the episodes); else None.
    """

    fitness: np.ndarray
    steps: np.ndarray
    diverged: np.ndarray
    record: Rollout | None = None


class BatchEvaluator:
    """Evaluates populations on the body of ``env``, all candidates at once.

    Each population is one :class:`~modbot_gym.batch.ModBotBatch` of as many simulations
    as candidates, the stepping core the vector environments share.

    Args:
        env: the environment whose model, control period and observation to use (its
            own simulation is not touched).
        episode_steps: control steps per episode (default: the registered environments'
            :data:`~modbot_gym.MAX_EPISODE_STEPS`, 30 s at 5 Hz).
        nthread: MuJoCo threads; 0 uses every core.
    """

    def __init__(self, env: ModBotEnv, episode_steps: int = MAX_EPISODE_STEPS, nthread: int = 0):
        if not isinstance(env, ModBotEnv):
            raise TypeError(f"BatchEvaluator needs a ModBotEnv, not {type(env).__name__}")
        if episode_steps < 1:
            raise ValueError(f"episode_steps must be >= 1, got {episode_steps}")
        self.env = env
        self.model = env.model
        self.frame_skip = env.frame_skip
        self.control_period = env.control_period
        self.num_hinges = env.num_hinges
        self.episode_steps = episode_steps
        self.nthread = nthread
        self._core: ModBotBatch | None = None

    def _core_for(self, size: int) -> ModBotBatch:
        if self._core is None or self._core.num_sims != size:
            self._core = ModBotBatch(self.env, size, nthread=self.nthread)
        return self._core

    def evaluate(
        self,
        controller: BatchController,
        params: np.ndarray,
        *,
        record: bool = False,
        hinge_offsets: np.ndarray | None = None,
    ) -> Evaluation:
        """One episode for each row of ``params`` (B, P) under ``controller``.

        ``record`` keeps what every control step returned (observations, targets,
        rewards, positions, velocities, distances, states) in the result's ``record``.
        ``hinge_offsets`` (B, N), rad, start candidate ``b``'s hinges that far from 0
        (:meth:`~modbot_gym.batch.ModBotBatch.reset`); None starts every one at rest.
        The episodes run in :func:`modbot_gym.rollout.rollout`.
        """
        params = np.atleast_2d(np.asarray(params, dtype=np.float64))
        if controller.num_hinges != self.num_hinges:
            raise ValueError(
                f"the controller drives {controller.num_hinges} hinges, the body has "
                f"{self.num_hinges}"
            )
        control = batch_control(controller, params, self.episode_steps)
        episodes = rollout(
            self._core_for(len(params)),
            control,
            hinge_offsets,
            episode_steps=self.episode_steps,
            record=record,
        )
        return Evaluation(
            episodes.distance, episodes.steps, episodes.diverged, episodes if record else None
        )


def batch_control(controller: BatchController, params: np.ndarray, steps: int) -> Control:
    """The :data:`~modbot_gym.rollout.Control` of ``controller`` for each row of ``params``.

    Row ``b`` of ``params`` (B, P) drives simulation ``b``: an open loop's (B, ``steps``,
    N) targets computed at once, or a closed loop as the function of the observations
    of every simulation (B, 3N + 4) that a :func:`~modbot_gym.rollout.rollout` calls at
    each step. Also the path of :func:`baselines.scoring.evaluate` for the CPG and the ANN.
    """
    if controller.open_loop:
        return controller.targets(params, steps)
    weights = controller.unpack(params)
    return lambda obs: controller.forward(weights, obs)
