"""Many ModBot episodes in one :class:`mujoco.batch.Batch`: the batched stepping core.

:class:`ModBotBatch` holds N simulations of one ModBot model and steps any subset of
them by one control step per call: it writes the targets, runs ``frame_skip`` MuJoCo
steps per simulation in MuJoCo's C thread pool (one ``Batch.step`` call), and then does,
for every stepped simulation at once in numpy, what :meth:`ModBotEnv.step
<modbot_gym.env.ModBotEnv.step>` does for one: the divergence check (NaN, Inf, a bound
or an instability warning), the hinge-angle history, the core's xy distance from its
start point and the reward. Observations come from :func:`modbot_gym.spaces.observation`.

Three things are built on it: :func:`modbot_gym.rollout.rollout` (a batch of whole
episodes, the one episode loop of the evaluator of a population, the scores and the
study's replays), :class:`modbot_gym.vector.ModBotVectorEnv` (Gymnasium's vector API) and
:class:`baselines.vec_env.ModBotVecEnv` (SB3's). MuJoCo's
batch is bit-identical to one ``MjData`` per simulation, so each simulation follows the
very trajectory a :class:`~modbot_gym.env.ModBotEnv` given the same actions follows.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import mujoco.batch
import numpy as np

from modbot_gym.env import CORE_QUATERNION, CORE_XY, UNSTABLE_WARNINGS, ModBotEnv
from modbot_gym.model import diverged
from modbot_gym.spaces import observation

__all__ = ["BatchStep", "ModBotBatch"]

_WARNINGS = np.array([int(w) for w in UNSTABLE_WARNINGS])


@dataclass(frozen=True)
class BatchStep:
    """What one control step did, one entry per simulation stepped (in ``ids`` order).

    Attributes:
        ids: (k,) the simulations stepped.
        reward: (k,) increase of the core's xy distance from its start point, m; for a
            simulation that diverged, minus its distance before the step (so that its
            episode's return is 0, as in :class:`~modbot_gym.env.ModBotEnv`).
        diverged: (k,) whether the simulation blew up during the step.
        velocity: (k, 2) the core's xy velocity over the step, m/s (0 if diverged).
    """

    ids: np.ndarray
    reward: np.ndarray
    diverged: np.ndarray
    velocity: np.ndarray


class ModBotBatch:
    """``num_sims`` simulations of the model of ``env``, stepped a control step at a time.

    The per-simulation episode state is public, as (num_sims, ...) arrays: ``start_xy``
    and ``xy`` (m), ``distance`` (m, 0 after a divergence), ``history`` (num_sims, 3, N)
    hinge angles, rad, newest first, and ``quaternion`` (num_sims, 4); the last three keep
    their last finite values when a simulation diverges. ``qpos``, ``qvel``, ``ctrl`` and
    ``time`` are live views of the batch's state. A simulation must be :meth:`reset`
    before it is first stepped.

    Args:
        env: the environment whose model, control period and hinges to use (its own
            ``MjData`` is not touched).
        num_sims: number of simulations.
        nthread: MuJoCo threads; 0 uses every core.
    """

    def __init__(self, env: ModBotEnv, num_sims: int, nthread: int = 0):
        if not isinstance(env, ModBotEnv):
            raise TypeError(f"ModBotBatch needs a ModBotEnv, not {type(env).__name__}")
        if not isinstance(num_sims, int | np.integer) or num_sims < 1:
            raise ValueError(f"num_sims must be an integer >= 1, got {num_sims!r}")
        if not isinstance(nthread, int | np.integer) or nthread < 0:
            raise ValueError(f"nthread must be an integer >= 0 (0: every core), got {nthread!r}")
        self.env = env
        self.model = env.model
        self.num_sims = int(num_sims)
        self.frame_skip = env.frame_skip
        self.control_period = env.control_period
        self.num_hinges = env.num_hinges
        self.hinge_qposadr = env.hinge_qposadr
        self.batch = mujoco.batch.Batch(self.model, nsim=self.num_sims, nthread=int(nthread))
        self.qpos = self.batch.bind("qpos")
        self.qvel = self.batch.bind("qvel")
        self.ctrl = self.batch.bind("ctrl")
        self.time = self.batch.bind("time")
        b, n = self.num_sims, self.num_hinges
        self.start_xy = np.zeros((b, 2))
        self.xy = np.zeros((b, 2))
        self.distance = np.zeros(b)
        self.history = np.zeros((b, 3, n))
        self.quaternion = np.zeros((b, 4))
        self._all = np.arange(b)

    def _ids(self, ids: np.ndarray | None) -> np.ndarray:
        return self._all if ids is None else np.asarray(ids, dtype=np.int64).reshape(-1)

    def reset(self, ids: np.ndarray | None = None, hinge_offsets: np.ndarray | None = None):
        """Start new episodes in simulations ``ids`` (None: all), as ``ModBotEnv.reset``.

        Args:
            ids: the simulations to reset, sorted and unique.
            hinge_offsets: (len(ids), N) added to the start hinge angles, rad (the
                environment's reset noise), or None for every hinge at 0.
        """
        ids = self._ids(ids)
        if hinge_offsets is None:
            self.batch.reset(ids)
        else:
            # as mj_resetData, then the offsets, then mj_forward in the environment
            self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
            offsets = np.asarray(hinge_offsets, dtype=np.float64)
            self.qpos[np.ix_(ids, self.hinge_qposadr)] += offsets.reshape(len(ids), -1)
            self.batch.forward(ids)
        qpos = self.qpos[ids]
        self.start_xy[ids] = qpos[:, CORE_XY]
        self.xy[ids] = qpos[:, CORE_XY]
        self.distance[ids] = 0.0
        self.history[ids] = 0.0
        self.history[ids, 0] = qpos[:, self.hinge_qposadr]
        self.quaternion[ids] = qpos[:, CORE_QUATERNION]

    def observations(self, ids: np.ndarray | None = None) -> np.ndarray:
        """(len(ids), 3N + 4) observations of simulations ``ids`` (None: all)."""
        if ids is None:
            return observation(self.history, self.quaternion)
        ids = self._ids(ids)
        return observation(self.history[ids], self.quaternion[ids])

    def step(self, actions: np.ndarray, ids: np.ndarray | None = None) -> BatchStep:
        """One control step of simulations ``ids`` (None: all) with targets ``actions``.

        Args:
            actions: (len(ids), N) target angles, rad; rounded to float32 (the action
                space's dtype, as through the Gymnasium API), NaN read as 0, clipped to
                [-1, 1], exactly as ``ModBotEnv.step`` does.
            ids: the simulations to step, sorted and unique (as ``mujoco.batch`` wants
                them); the others keep their state.
        """
        ids = self._ids(ids)
        # Stepping every simulation in order (the vector envs' usual call) reads and
        # writes the arrays through slices: views, no gathers.
        every = len(ids) == self.num_sims  # sorted and unique: every simulation
        rows = slice(None) if every else ids
        action = np.asarray(actions, dtype=np.float32).reshape(len(ids), self.num_hinges)
        # as np.clip(np.nan_to_num(action, nan=0.0), -1, 1), the environment's, for less
        action = np.clip(np.where(np.isnan(action), np.float32(0.0), action), -1.0, 1.0)
        self.ctrl[rows] = action
        warnings_before = self.batch.warning[rows][:, _WARNINGS, 1]
        self.batch.step(ids=None if every else ids, nstep=self.frame_skip)
        qpos, qvel = self.qpos[rows], self.qvel[rows]
        warned = (self.batch.warning[rows][:, _WARNINGS, 1] > warnings_before).any(axis=1)
        bad = warned | diverged(qpos, qvel)

        ok, fine = (ids[~bad], qpos[~bad]) if bad.any() else (rows, qpos)
        xy_before = self.xy[rows].copy()
        self.history[ok] = np.roll(self.history[ok], 1, axis=1)
        self.history[ok, 0] = fine[:, self.hinge_qposadr]
        self.quaternion[ok] = fine[:, CORE_QUATERNION]
        self.xy[ok] = fine[:, CORE_XY]
        distance = np.linalg.norm(self.xy[rows] - self.start_xy[rows], axis=1)
        # The score of a diverged episode is 0: its reward cancels what came before.
        distance[bad] = 0.0
        reward = distance - self.distance[rows]
        self.distance[rows] = distance
        velocity = (self.xy[rows] - xy_before) / self.control_period
        return BatchStep(ids=ids, reward=reward, diverged=bad, velocity=velocity)
