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

import copy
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
from baselines.evaluation import BatchEvaluator, Evaluation
from baselines.optimisers import Optimiser
from baselines.policies.blackbox import AnnPolicy, BlackBoxPolicy, CpgPolicy, MlpPolicy
from baselines.vec_env import ModBotVecEnv
from modbot_gym.env import ModBotEnv, step_info
from modbot_gym.task import MAX_EPISODE_STEPS, speed_cm_s

__all__ = ["BlackBoxAlgorithm"]

SelfBlackBox = TypeVar("SelfBlackBox", bound="BlackBoxAlgorithm")

#: The ``format`` of a saved black-box model (``state.json``): raised when it changes.
MODEL_FORMAT = "modbot-gym black-box model 1"


def _box_to_state(space: spaces.Space) -> dict[str, Any]:
    if not isinstance(space, spaces.Box):
        raise TypeError(f"only Box spaces can be saved, got {space}")
    return {"low": space.low, "high": space.high, "dtype": space.dtype.str}


def _box_from_state(state: dict[str, Any]) -> spaces.Box:
    low, high = np.asarray(state["low"]), np.asarray(state["high"])
    return spaces.Box(low, high, shape=low.shape, dtype=np.dtype(state["dtype"]))


class BlackBoxAlgorithm(BaseAlgorithm):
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
        state = {
            "format": MODEL_FORMAT,
            "algorithm": type(self).__name__,
            "policy": next(k for k, v in self.policy_aliases.items() if v is self.policy_class),
            "policy_kwargs": self.policy_kwargs,
            "hyperparameters": {
                "n_eval_episodes": self.n_eval_episodes,
                "batched": self.batched,
                "nthread": self.nthread,
                "seed": self.seed,
                **{name: getattr(self, name) for name in self._constructor_arguments},
            },
            "observation_space": _box_to_state(self.observation_space),
            "action_space": _box_to_state(self.action_space),
            "counters": {
                "num_timesteps": self.num_timesteps,
                "num_evaluations": self.num_evaluations,
                "num_generations": self.num_generations,
                "episode_num": self._episode_num,
                "best_fitness": self.best_fitness,
            },
            "policy_vector": self.policy.parameters_to_vector(),
            "best_params": self.best_params,
            "optimiser": self.optimiser.state_dict(),
        }
        write_archive(path, state)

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
            return cls._from_state(state, env, device, kwargs)
        except (KeyError, TypeError, ValueError, AttributeError, StopIteration) as exc:
            raise ValueError(f"{path}: not a valid {cls.__name__} model ({exc})") from None

    @classmethod
    def _from_state(
        cls: type[SelfBlackBox], state: Any, env: Any, device: str, overrides: dict[str, Any]
    ) -> SelfBlackBox:
        if not isinstance(state, dict) or state.get("format") != MODEL_FORMAT:
            raise ValueError(f"format is not {MODEL_FORMAT!r}")
        if state["algorithm"] != cls.__name__:
            raise ValueError(f"it holds a {state['algorithm']} model, not a {cls.__name__} one")
        if state["policy"] not in cls.policy_aliases:
            raise ValueError(f"unknown policy {state['policy']!r}")
        observation_space = _box_from_state(state["observation_space"])
        action_space = _box_from_state(state["action_space"])
        settings = {**state["hyperparameters"], **overrides}
        model = cls(state["policy"], env, device=device, _init_setup_model=False, **settings)
        if env is None:
            model.observation_space, model.action_space = observation_space, action_space
        elif model.observation_space != observation_space or model.action_space != action_space:
            raise ValueError(
                "the environment's observation and action spaces, of shapes "
                f"{model.observation_space.shape} and {model.action_space.shape}, are not the "
                f"model's, {observation_space.shape} and {action_space.shape}"
            )
        model.policy_kwargs = dict(state["policy_kwargs"])
        model._setup_model()
        model.optimiser.load_state_dict(state["optimiser"])
        counters = state["counters"]
        model.num_timesteps = int(counters["num_timesteps"])
        model.num_evaluations = int(counters["num_evaluations"])
        model.num_generations = int(counters["num_generations"])
        model._episode_num = int(counters["episode_num"])
        model.best_fitness = float(counters["best_fitness"])
        best = state["best_params"]
        model.best_params = None if best is None else np.asarray(best, dtype=np.float64)
        model.policy.load_from_vector(state["policy_vector"])
        return model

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

    def _evaluate(self, candidates: np.ndarray, callback: Any) -> tuple[Evaluation, int]:
        """Evaluate ``candidates``, calling ``callback.on_step()`` once per environment step.

        Returns the evaluation and how many candidates (the first ones) finished before a
        callback returned False; with ``callback=None`` nothing is called, and all do.
        """
        if self.evaluator is not None:
            evaluation = self.evaluator.evaluate(
                self.policy.batch_controller, candidates, record=callback is not None
            )
            if callback is None:
                return evaluation, len(candidates)
            return evaluation, self._replay_batch(candidates, evaluation, callback)
        if self.env is None:
            raise ValueError("this model has no environment: pass env= to load() to evaluate")
        if self._scratch_policy is None:  # rolls out candidates; self.policy stays the best
            self._scratch_policy = copy.deepcopy(self.policy)
        fitness, steps = [], []
        finished = 0
        for index, candidate in enumerate(candidates):
            self._scratch_policy.load_from_vector(candidate)
            returns, lengths, keep_going = self._run_episodes(
                self.n_eval_episodes, callback, candidates, index
            )
            fitness.append(float(np.mean(returns)) if returns else 0.0)
            steps.append(int(np.sum(lengths)))
            finished += len(returns) == self.n_eval_episodes
            if not keep_going:
                break
        fitness = np.asarray(fitness)
        return Evaluation(fitness, np.asarray(steps), ~np.isfinite(fitness)), finished

    def _step_callback(self, callback: Any, steps: int, **step_locals: Any) -> bool:
        """One VecEnv step's worth of SB3 callback, ``steps`` of them counted: advance
        ``num_timesteps``, set ``locals``, call ``on_step``."""
        self.num_timesteps += steps
        callback.update_locals(step_locals)
        return bool(callback.on_step())

    def _finish_candidate(self, candidate: np.ndarray, fitness: float) -> None:
        """Count one evaluated candidate; the policy keeps holding the best so far."""
        self.num_evaluations += 1
        if fitness > self.best_fitness:
            self.best_fitness = float(fitness)
            self.best_params = np.array(candidate, dtype=np.float64)
            self.policy.load_from_vector(self.best_params)

    def _replay_batch(self, candidates: np.ndarray, evaluation: Evaluation, callback: Any) -> int:
        """The SB3 callback calls of a batched evaluation, after the batch has run.

        MuJoCo steps the whole population at once; SB3's callbacks expect one
        environment stepped at a time. So, after the batch, what it returned at each
        control step (its :class:`~modbot_gym.rollout.Rollout` record) is replayed
        candidate by candidate and, within a candidate, step by step: one ``on_step``
        per step, ``num_timesteps`` one more each time, and ``locals`` holding what a
        1-environment VecEnv would have returned
        (``new_obs``, ``actions``, ``rewards``, ``dones``, ``infos``: the observation,
        reward and info of :class:`~modbot_gym.ModBotEnv`, the info written by
        :func:`~modbot_gym.env.step_info` as there; at an episode's last step the
        reset observation, with ``terminal_observation`` and Monitor's ``episode`` in the
        info), and ``candidate_fitness``, the candidate's fitness at its last step and
        None before. A callback that returns False stops the replay there: the
        candidates whose last step was replayed count as evaluated, the rest do not.
        Returns how many do.
        """
        record = evaluation.record
        for index, candidate in enumerate(candidates):
            steps = int(evaluation.steps[index])
            obs = record.observation[index]
            diverged = bool(evaluation.diverged[index])
            fitness = float(evaluation.fitness[index])
            for t in range(steps):
                last = t == steps - 1
                info = step_info(
                    record.xy[index, t + 1],
                    record.velocity[index, t],
                    record.distance_from_origin[index, t + 1],
                    record.time[index, t + 1],
                    diverged and last,
                )
                if last:
                    info["episode"] = {"r": fitness, "l": steps, "t": 0.0}
                    info["TimeLimit.truncated"] = not diverged
                    info["terminal_observation"] = obs[t + 1].copy()
                    self._finish_candidate(candidate, fitness)
                if not self._step_callback(
                    callback,
                    1,
                    # as a VecEnv: at the end the next episode's first observation
                    new_obs=obs[0 if last else t + 1][None],
                    actions=record.ctrl[index, t][None].astype(np.float32),
                    rewards=np.array([record.reward[index, t]], dtype=np.float32),
                    dones=np.array([last]),
                    infos=[info],
                    candidates=candidates,
                    candidate=index,
                    candidate_fitness=fitness if last else None,
                ):
                    return index + 1 if last else index
        return len(candidates)

    def _run_episodes(
        self, n: int, callback: Any = None, candidates: np.ndarray | None = None, index: int = 0
    ) -> tuple[list[float], list[int], bool]:
        """Returns and lengths of ``n`` deterministic episodes of the scratch policy.

        Like SB3's ``evaluate_policy``, each of the VecEnv's environments runs its share
        of the episodes; unlike it, the returns are summed here rather than read from
        the Monitor wrapper, which rounds them to 6 decimals. With a callback,
        ``on_step`` runs after every ``env.step``, with the VecEnv's ``new_obs``,
        ``actions``, ``rewards``, ``dones`` and ``infos`` in its locals, and
        ``candidate_fitness`` at the step that finishes the candidate's evaluation; the
        last value says whether learning goes on (False: a callback returned False).

        ``num_timesteps`` advances by the environments whose episode counts (those
        still short of their share), so a candidate is charged its episodes' steps on
        any number of environments, as on one: with fewer episodes than environments
        the others step along idle, neither counted nor used.
        """
        env = self.env
        targets = np.array([(n + i) // env.num_envs for i in range(env.num_envs)])
        done_counts = np.zeros(env.num_envs, dtype=int)
        running = np.zeros(env.num_envs)
        length = np.zeros(env.num_envs, dtype=int)
        returns: list[float] = []
        lengths: list[int] = []
        obs, state = env.reset(), None
        starts = np.ones(env.num_envs, dtype=bool)
        while (done_counts < targets).any():
            counting = done_counts < targets  # the envs whose episode counts
            actions, state = self._scratch_policy.predict(obs, state, starts, deterministic=True)
            obs, rewards, dones, infos = env.step(actions)
            running += rewards
            length += 1
            for i in np.flatnonzero(dones):
                if done_counts[i] < targets[i]:
                    returns.append(float(running[i]))
                    lengths.append(int(length[i]))
                    done_counts[i] += 1
                running[i], length[i] = 0.0, 0
            starts = dones
            if callback is None:
                continue
            counted = int(np.count_nonzero(counting))
            fitness = None
            if (done_counts >= targets).all():
                fitness = float(np.mean(returns))
                self._finish_candidate(candidates[index], fitness)
            if not self._step_callback(
                callback,
                counted,
                new_obs=obs,
                actions=actions,
                rewards=rewards,
                dones=dones,
                infos=infos,
                candidates=candidates,
                candidate=index,
                candidate_fitness=fitness,
            ):
                return returns, lengths, False
        return returns, lengths, True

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
        per environment step of the evaluations (see :meth:`_replay_batch` for how a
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
            callback.on_rollout_start()
            asked = self.optimiser.ask()
            candidates = asked[: target - self.num_evaluations]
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
            if finished:
                self._log_generation(evaluation, start_steps, start)
                if log_interval and self.num_generations % log_interval == 0:
                    self.logger.dump(step=self.num_timesteps)
            if stopped:
                break
        callback.on_training_end()
        return self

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
