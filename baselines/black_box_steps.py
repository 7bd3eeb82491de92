"""A black-box algorithm's evaluations as SB3 sees them: one callback step per environment step.

:class:`StepwiseEvaluation` is the part of
:class:`~baselines.black_box.BlackBoxAlgorithm` that evaluates a generation: in one
:class:`~baselines.evaluation.BatchEvaluator` call, whose per-step record is then
replayed to the callbacks (:meth:`StepwiseEvaluation._replay_batch`), or one episode
after another on the VecEnv, the callbacks called as it steps
(:meth:`StepwiseEvaluation._run_episodes`). Either way each candidate's end is counted
(``num_evaluations``, the best so far) the moment its evaluation ends, before the
callbacks see that step.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from baselines.evaluation import Evaluation
from modbot_gym.env import step_info

__all__ = ["StepwiseEvaluation"]


class StepwiseEvaluation:
    """The evaluation of candidates with SB3 callbacks, mixed into
    :class:`~baselines.black_box.BlackBoxAlgorithm`.

    It uses the algorithm's ``env``, ``evaluator``, ``policy``, ``n_eval_episodes``,
    ``num_timesteps``, ``num_evaluations``, ``best_fitness`` and ``best_params``, and
    keeps a scratch copy of the policy (``_scratch_policy``) for the episode-by-episode
    path, so that ``policy`` goes on holding the best parameters.
    """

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
        return self._evaluate_in_turn(candidates, callback)

    def _evaluate_in_turn(self, candidates: np.ndarray, callback: Any) -> tuple[Evaluation, int]:
        """:meth:`_evaluate` episode by episode on the VecEnv, a candidate after another.

        Raises:
            ValueError: the model has no environment (one loaded without ``env``).
        """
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
        tally = _EpisodeTally(n, env.num_envs)
        obs, state = env.reset(), None
        starts = np.ones(env.num_envs, dtype=bool)
        while not tally.finished:
            counted = int(np.count_nonzero(tally.counting))  # the envs whose episode counts
            actions, state = self._scratch_policy.predict(obs, state, starts, deterministic=True)
            obs, rewards, dones, infos = env.step(actions)
            tally.add(rewards, dones)
            starts = dones
            if callback is None:
                continue
            fitness = None
            if tally.finished:
                fitness = float(np.mean(tally.returns))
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
                return tally.returns, tally.lengths, False
        return tally.returns, tally.lengths, True


class _EpisodeTally:
    """The episodes of one evaluation on a VecEnv of ``num_envs``: environment ``i`` runs
    ``(n + i) // num_envs`` of the ``n``; the returns are summed step by step, and the
    return and length of each episode that counts are kept in the order they end."""

    def __init__(self, n: int, num_envs: int):
        self.targets = np.array([(n + i) // num_envs for i in range(num_envs)])
        self.done_counts = np.zeros(num_envs, dtype=int)
        self.running = np.zeros(num_envs)
        self.length = np.zeros(num_envs, dtype=int)
        self.returns: list[float] = []
        self.lengths: list[int] = []

    @property
    def counting(self) -> np.ndarray:
        """Which environments are still short of their share of the episodes."""
        return self.done_counts < self.targets

    @property
    def finished(self) -> bool:
        """Whether every environment has run its share."""
        return not self.counting.any()

    def add(self, rewards: np.ndarray, dones: np.ndarray) -> None:
        """One VecEnv step: its rewards summed, the episodes it ended counted."""
        self.running += rewards
        self.length += 1
        for i in np.flatnonzero(dones):
            if self.done_counts[i] < self.targets[i]:
                self.returns.append(float(self.running[i]))
                self.lengths.append(int(self.length[i]))
                self.done_counts[i] += 1
            self.running[i], self.length[i] = 0.0, 0
