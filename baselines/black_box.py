"""Black-box learning inside Stable-Baselines3: an optimiser, a controller, an evaluator.

:class:`BlackBoxAlgorithm` is an SB3 :class:`~stable_baselines3.common.base_class.BaseAlgorithm`
(``learn``, ``predict``, ``save``/``load``, callbacks, the SB3 logger) that joins

- a black-box policy (:mod:`baselines.policies.blackbox`): the flat parameter vector,
- an ask/tell optimiser (:mod:`baselines.optimisers`): which vectors to try next,
- an evaluator: every candidate of a generation in one call of
  :class:`~baselines.evaluation.BatchEvaluator` (MuJoCo's thread pool) for ModBot
  environments (a ``DummyVecEnv`` of them or a :class:`~baselines.vec_env.ModBotVecEnv`)
  and the CPG or ANN policy, or else one episode after another on the VecEnv (any
  Gymnasium environment with a Box action space). The CPG takes its body from the
  ModBot environment.

One generation is one ``ask``, the evaluation of every candidate, one ``tell``. The
budget ``total_timesteps`` is charged one whole episode per evaluation, 150 steps per
30 s ModBot evaluation, so ``learn(150_000)`` is exactly RevDE's 1000 evaluations (10 +
33 generations of 30), even where candidates diverge early; the last generation is cut
short where the budget ends. SB3 callbacks see one ``on_step`` per environment step, as
with sb3-contrib's ARS (:meth:`BlackBoxAlgorithm.learn`). The policy always holds the
best parameters found so far, and so ``predict`` uses them after learning.

The evaluations as the callbacks see them are :mod:`baselines.black_box_steps`'s, the
model file :mod:`baselines.black_box_saving`'s.

Logged each generation (SB3 logger: stdout, CSV, TensorBoard alike):

=========================  ===========================================================
key                        value
=========================  ===========================================================
``fitness/best``           best fitness of the generation (episode return; m for ModBot)
``fitness/mean``           mean fitness of the generation
``fitness/best_so_far``    best fitness of the whole run
``fitness/*_cm_s``         the same three as speed, cm/s (ModBot environments only)
``rollout/ep_rew_mean``    mean episode return of the generation (= ``fitness/mean``)
``rollout/ep_len_mean``    mean episode length of the generation, steps
``time/evaluations``       evaluations so far (one evaluation = one candidate's episodes)
``time/generation``        generations so far
``time/fps``               environment steps per wall-clock second of this ``learn``
=========================  ===========================================================
"""

from __future__ import annotations

import io
import math
import time
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv

from baselines.archive import read_archive, write_archive
from baselines.black_box_saving import MODEL_FORMAT as MODEL_FORMAT
from baselines.black_box_saving import model_from_state, model_state
from baselines.black_box_steps import StepwiseEvaluation
from baselines.evaluation import BatchEvaluator, Evaluation
from baselines.optimisers import Optimiser
from baselines.policies.blackbox import AnnPolicy, BlackBoxPolicy, CpgPolicy, MlpPolicy
from baselines.vec_env import ModBotVecEnv
from modbot_gym.env import ModBotEnv
from modbot_gym.task import MAX_EPISODE_STEPS, speed_cm_s

__all__ = ["BlackBoxAlgorithm"]

SelfBlackBox = TypeVar("SelfBlackBox", bound="BlackBoxAlgorithm")


class BlackBoxAlgorithm(StepwiseEvaluation, BaseAlgorithm):
    """Base of :class:`~baselines.RevDE` and :class:`~baselines.CMAES`.

    Args:
        policy: ``"CpgPolicy"``, ``"AnnPolicy"``, ``"MlpPolicy"`` or a
            :class:`~baselines.policies.blackbox.BlackBoxPolicy` subclass.
        env: a Gymnasium environment (or its id) with a Box action space, or a VecEnv.
        n_eval_episodes: episodes per evaluation; the fitness is their mean return. A
            ModBot environment is deterministic, so 1.
        batched: evaluate whole generations in MuJoCo's thread pool where possible
            (a ModBot environment with the CPG or ANN policy); False forces the
            episode-by-episode path, which gives the same fitness.
        nthread: MuJoCo threads for batched evaluation; 0 uses every core.
        policy_kwargs: extra arguments for the policy.
        tensorboard_log, verbose, seed, device: as in SB3.

    Attributes:
        best_fitness, best_params: the best evaluation so far and its parameters
            (float64), -inf and None before the first: the one record of the best.
            It is kept here because only the algorithm sees each candidate's fitness
            the moment its evaluation ends, before the optimiser is told the
            generation and before the callbacks' step (so it holds for a generation
            cut short by a callback, a budget or Ctrl-C); the policy is loaded with
            each new best, and ``predict``, ``save`` and ``load`` carry it. The
            optimisers keep none; :class:`~baselines.callbacks.FitnessLogger` derives
            its own from the evaluations it logs.
    """

    policy_aliases: ClassVar[dict[str, type[BlackBoxPolicy]]] = {
        "CpgPolicy": CpgPolicy,
        "AnnPolicy": AnnPolicy,
        "MlpPolicy": MlpPolicy,
    }
    policy: BlackBoxPolicy

    def __init__(
        self,
        policy: str | type[BlackBoxPolicy],
        env: Any,
        *,
        n_eval_episodes: int = 1,
        batched: bool = True,
        nthread: int = 0,
        policy_kwargs: dict[str, Any] | None = None,
        tensorboard_log: str | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: str = "cpu",
        _init_setup_model: bool = True,
    ):
        # BaseAlgorithm wants a learning rate; a black-box optimiser has none of its own.
        super().__init__(
            policy,
            env,
            learning_rate=0.0,
            policy_kwargs=policy_kwargs,
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            device=device,
            support_multi_env=True,
            seed=seed,
            supported_action_spaces=(spaces.Box,),
        )
        if n_eval_episodes < 1:
            raise ValueError(f"n_eval_episodes must be >= 1, got {n_eval_episodes}")
        self.n_eval_episodes = n_eval_episodes
        self.batched = batched
        self.nthread = nthread
        self.optimiser: Optimiser | None = None
        self.best_fitness = -np.inf
        self.best_params: np.ndarray | None = None
        self.num_evaluations = 0
        self.num_generations = 0
        self._scratch_policy: BlackBoxPolicy | None = None
        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ set-up
    def _make_optimiser(self, rng: np.random.Generator) -> Optimiser:
        """The optimiser for this policy, its randomness drawn from ``rng``."""
        raise NotImplementedError

    def _modbot_env(self) -> ModBotEnv | None:
        """The ModBot environment behind ``self.env``, if it is one in this process: the
        first of a ``DummyVecEnv``'s, or the one a :class:`~baselines.vec_env.ModBotVecEnv`'s
        copies are made of."""
        if isinstance(self.env, ModBotVecEnv):
            return self.env.env
        if isinstance(self.env, DummyVecEnv) and isinstance(self.env.envs[0].unwrapped, ModBotEnv):
            return self.env.envs[0].unwrapped
        return None

    def _episode_steps(self) -> int:
        """The time limit of one episode of ``self.env``, control steps."""
        if isinstance(self.env, ModBotVecEnv):
            steps = self.env.max_episode_steps
        else:
            spec = self.env.envs[0].spec if isinstance(self.env, DummyVecEnv) else None
            steps = None if spec is None else spec.max_episode_steps
        # MAX_EPISODE_STEPS: a ModBot environment without a time limit
        return MAX_EPISODE_STEPS if steps is None else int(steps)

    def _setup_model(self) -> None:
        self.set_random_seed(self.seed)
        modbot = self._modbot_env() if self.env is not None else None
        if modbot is not None:
            self.policy_kwargs = {**self.policy_class.env_kwargs(modbot), **self.policy_kwargs}
        self.policy = self.policy_class(
            self.observation_space, self.action_space, **self.policy_kwargs
        )
        self.policy = self.policy.to(self.device)
        self.episode_seconds = None
        self.evaluator = None
        self._scratch_policy = None
        if modbot is not None:
            steps = self._episode_steps()
            self.episode_seconds = steps * modbot.control_period
            if self.batched and self.policy.batch_controller is not None:
                self.evaluator = BatchEvaluator(modbot, episode_steps=steps, nthread=self.nthread)
        if self.optimiser is None:  # a loaded model keeps its optimiser's state
            self.optimiser = self._make_optimiser(np.random.default_rng(self.seed))
        if self.best_params is not None:
            self.policy.load_from_vector(self.best_params)

    def population(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The search's population as it stands, ``(members (k, P), fitness (k,))`` with
        fitness in m (NaN for a member never evaluated), or None before any; what a run
        stores at its end. The optimiser's whole state is in :meth:`save`'s file."""
        return None

    # ------------------------------------------------------------- save / load
    #: Constructor arguments of the subclass saved with the model (RevDE's f, cr, ...).
    _constructor_arguments: ClassVar[tuple[str, ...]] = ()

    def hyperparameters(self) -> dict[str, Any]:
        """The run's hyperparameters, as ``baselines.train`` reports them.

        Subclasses put their search's first (RevDE's ``population_size``, ``f``, ``cr``);
        config.json, TensorBoard's HParams and a study's database record these.
        """
        return {"n_eval_episodes": self.n_eval_episodes, "n_envs": self.n_envs}

    def save(self, path: str | Path | io.BufferedIOBase, exclude=None, include=None) -> None:
        """Save the model as arrays and JSON only (see :mod:`baselines.archive`).

        The file holds the algorithm's settings, the policy's settings and parameters,
        the best parameters, the counters and the optimiser's whole state (its random
        generator included), so that :meth:`load` continues the run bit-identically. No
        Python object is pickled, and so loading a file from anyone runs no code of
        theirs. ``exclude`` and ``include`` (SB3's) are not supported.

        Raises:
            TypeError: a setting (a policy or cma option) is not JSON-able.
        """
        if exclude is not None or include is not None:
            raise TypeError("exclude/include are not supported: the model is saved whole")
        if isinstance(path, str | Path) and not Path(path).suffix:
            path = Path(path).with_suffix(".zip")  # as SB3 does
        write_archive(path, model_state(self))

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfBlackBox],
        path: str | Path | io.BufferedIOBase,
        env: Any = None,
        device: str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfBlackBox:
        """Load a model written by :meth:`save`; nothing in the file is unpickled.

        Args:
            path: the model file (``.zip`` is appended where the path has no suffix).
            env: the environment to continue learning or to evaluate on; its spaces must
                be those of the saved model. ``None`` for prediction only.
            device: torch device of the policy.
            **kwargs: constructor arguments that replace the saved ones (e.g. ``nthread``).
            custom_objects, print_system_info, force_reset: SB3's, ignored.

        Raises:
            ValueError: the file is not a model file of this algorithm, or it is damaged;
                the message names the file.
        """
        if isinstance(path, str | Path) and not Path(path).exists() and not Path(path).suffix:
            path = Path(path).with_suffix(".zip")
        state = read_archive(path)
        try:
            return model_from_state(cls, state, env, device, kwargs)
        except (KeyError, TypeError, ValueError, AttributeError, StopIteration) as exc:
            raise ValueError(f"{path}: not a valid {cls.__name__} model ({exc})") from None

    # --------------------------------------------------------------- evaluation
    @property
    def evaluation_timesteps(self) -> int:
        """Environment steps one evaluation is charged against a budget of timesteps.

        A whole episode (``n_eval_episodes`` of them on the episode-by-episode path),
        also for a candidate whose simulation diverged early: a budget counts
        evaluations, so candidates that diverge cannot make it run away.
        """
        episodes = 1 if self.evaluator is not None else self.n_eval_episodes
        return self._episode_steps() * episodes

    def evaluate_population(self, candidates: np.ndarray) -> Evaluation:
        """Fitness of every row of ``candidates`` (episode returns), without learning."""
        return self._evaluate(candidates, None)[0]

    # ------------------------------------------------------------------ learning
    def learn(
        self: SelfBlackBox,
        total_timesteps: int,
        callback=None,
        log_interval: int = 1,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfBlackBox:
        """Evaluate ``ceil(total_timesteps / evaluation_timesteps)`` more candidates.

        The budget counts evaluations: each candidate is charged a whole episode
        (:attr:`evaluation_timesteps`), so ``learn(150_000)`` on a 150-step ModBot
        environment evaluates exactly 1000 candidates, whether or not some diverge. The
        last generation is cut short where the budget ends, and the optimiser is told
        only the candidates evaluated. ``num_timesteps`` counts the steps of the
        evaluations' episodes (a diverged one's until it diverged), the same on a
        ``DummyVecEnv`` and a :class:`~baselines.vec_env.ModBotVecEnv` of any size.

        Callbacks follow SB3's contract as sb3-contrib's ARS does: ``on_step()`` once
        per environment step of the evaluations (see
        :meth:`~baselines.black_box_steps.StepwiseEvaluation._replay_batch` for how a
        batched generation maps onto steps), with ``new_obs``, ``actions``,
        ``rewards``, ``dones`` and ``infos`` in ``locals``; so ``EvalCallback``,
        ``CheckpointCallback``, ``StopTrainingOnMaxEpisodes`` and
        ``progress_bar=True`` (SB3's ``ProgressBarCallback``) work, and a callback that
        returns False stops learning at that step (the optimiser is told the candidates
        finished by then). ``on_rollout_start``/``on_rollout_end`` frame a generation,
        the latter with its ``candidates`` and ``evaluation`` in ``locals``.
        ``log_interval`` is in generations.
        """
        budget = max(1, math.ceil(total_timesteps / self.evaluation_timesteps))
        target = self.num_evaluations + budget
        total_timesteps, callback = self._setup_learn(
            total_timesteps,
            callback,
            reset_num_timesteps,
            tb_log_name or type(self).__name__,
            progress_bar,
        )
        callback.on_training_start(locals(), globals())
        start_steps, start = self.num_timesteps, time.time_ns()
        while self.num_evaluations < target:
            evaluation, stopped = self._generation(target - self.num_evaluations, callback)
            if len(evaluation.fitness):
                self._log_generation(evaluation, start_steps, start)
                if log_interval and self.num_generations % log_interval == 0:
                    self.logger.dump(step=self.num_timesteps)
            if stopped:
                break
        callback.on_training_end()
        return self

    def _generation(self, most: int, callback: Any) -> tuple[Evaluation, bool]:
        """One generation of at most ``most`` candidates: ask, evaluate, tell.

        Returns the evaluation of the candidates finished, which the optimiser is told,
        and whether a callback stopped learning before the last of them finished.
        ``on_rollout_start`` and ``on_rollout_end`` frame it, the latter with the
        ``candidates`` and their ``evaluation`` in ``locals``.
        """
        callback.on_rollout_start()
        candidates = self.optimiser.ask()[:most]
        evaluation, finished = self._evaluate(candidates, callback)
        stopped = finished < len(candidates)
        candidates = candidates[:finished]
        evaluation = Evaluation(
            evaluation.fitness[:finished],
            evaluation.steps[:finished],
            evaluation.diverged[:finished],
        )
        self.optimiser.tell(candidates, evaluation.fitness)
        self.num_generations += 1
        callback.update_locals({"candidates": candidates, "evaluation": evaluation})
        callback.on_rollout_end()
        return evaluation, stopped

    def speed_cm_s(self, fitness: float | np.ndarray) -> float | np.ndarray:
        """A ModBot fitness (displacement, m) as the paper's speed, cm/s."""
        if self.episode_seconds is None:
            raise ValueError("speed is defined for ModBot environments only")
        return speed_cm_s(np.asarray(fitness), self.episode_seconds)

    def _log_generation(self, evaluation: Evaluation, start_steps: int, start_ns: int) -> None:
        fitness = evaluation.fitness
        values = {
            "fitness/best": float(fitness.max()),
            "fitness/mean": float(fitness.mean()),
            "fitness/best_so_far": self.best_fitness,
        }
        for key, value in values.items():
            self.logger.record(key, value)
            if self.episode_seconds is not None:
                self.logger.record(f"{key}_cm_s", float(self.speed_cm_s(value)))
        self.logger.record("rollout/ep_rew_mean", float(fitness.mean()))
        self.logger.record(
            "rollout/ep_len_mean", float(evaluation.steps.mean() / self.n_eval_episodes)
        )
        self.logger.record("rollout/diverged", int(evaluation.diverged.sum()))
        elapsed = max((time.time_ns() - start_ns) / 1e9, 1e-9)
        self.logger.record("time/evaluations", self.num_evaluations)
        self.logger.record("time/generation", self.num_generations)
        self.logger.record("time/fps", int((self.num_timesteps - start_steps) / elapsed))
        self.logger.record("time/time_elapsed", int(elapsed), exclude="tensorboard")
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
