"""Batches of ModBot episodes in one call, arrays in and arrays out, as :mod:`mujoco.rollout`.

    core = ModBotBatch(env, num_sims=30)                 # 30 episodes, every core
    result = rollout(core, targets)                      # open loop: (30, 150, N) rad
    result = rollout(core, policy, offsets, record=True) # closed loop: observations -> targets
    result.distance, result.diverged, result.steps       # (30,) each

:func:`rollout` is the project's one episode loop. Every episode is a simulation of one
:class:`~modbot_gym.batch.ModBotBatch`, and each control step is one ``Batch.step`` call
that runs ``frame_skip`` MuJoCo steps of every live simulation in MuJoCo's C thread
pool: Python runs once per control step (150 times an episode), never once per
simulation. A simulation that diverges stops being stepped, and its episode scores 0 (as
its return in :class:`~modbot_gym.env.ModBotEnv` is 0). The episodes are those of the
environment, bit for bit, for the same targets.

The batched evaluator of a population (:class:`baselines.evaluation.BatchEvaluator`),
the perturbed starts of a score and of the study's replays and gaits
(:func:`baselines.scoring.rollout_model`) and the SB3 callbacks' replay of a batched
generation (the ``record``) all run here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np

from modbot_gym.batch import BatchStep, ModBotBatch
from modbot_gym.spaces import observation_size
from modbot_gym.task import MAX_EPISODE_STEPS

__all__ = ["Control", "Rollout", "rollout"]

#: What drives the episodes: (B, T, N) targets, rad, computed up front (an open loop such
#: as the CPG), or ``policy(observations) -> targets``, (B, 3N + 4) -> (B, N) rad, called
#: once per control step with every simulation's observation (a diverged one's last
#: finite one, so that a recurrent state stays aligned with its simulation).
Control: TypeAlias = np.ndarray | Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Rollout:
    """The episodes of :func:`rollout`, one row per simulation.

    The per-step arrays are None unless ``record=True``. State rows (``observation``,
    ``xy``, ``distance_from_origin``, ``qpos``, ``time``) are at the reset and after
    every control step, as the environment returns them: a simulation that diverged
    keeps its last finite observation and position, its distance is 0, and its ``qpos``
    and ``time`` are the batch's as they were left. Rows after every simulation has
    diverged repeat the last one. Step rows (``ctrl``, ``reward``, ``velocity``) are 0
    past a simulation's ``steps``.

    Attributes:
        distance: (B,) each episode's return: the core's xy displacement after it, m (0
            where it diverged).
        diverged: (B,) whether the simulation blew up.
        steps: (B,) control steps run: the episode's length, or up to and including
            the step it diverged on.
        observation: (B, T + 1, 3N + 4) :func:`~modbot_gym.spaces.observation`.
        ctrl: (B, T, N) the targets of each step as the simulation held them, rad.
        reward: (B, T) the reward of each step, m.
        velocity: (B, T, 2) the core's xy velocity over each step, m/s.
        xy: (B, T + 1, 2) the core's xy position, m.
        distance_from_origin: (B, T + 1) the core's xy distance from its start, m.
        qpos: (B, T + 1, nq) the whole state's positions (``MjData.qpos``).
        time: (B, T + 1) simulated seconds since the reset.
    """

    distance: np.ndarray
    diverged: np.ndarray
    steps: np.ndarray
    observation: np.ndarray | None = None
    ctrl: np.ndarray | None = None
    reward: np.ndarray | None = None
    velocity: np.ndarray | None = None
    xy: np.ndarray | None = None
    distance_from_origin: np.ndarray | None = None
    qpos: np.ndarray | None = None
    time: np.ndarray | None = None


def rollout(
    core: ModBotBatch,
    control: Control,
    hinge_offsets: np.ndarray | None = None,
    *,
    episode_steps: int = MAX_EPISODE_STEPS,
    record: bool = False,
) -> Rollout:
    """One episode in each simulation of ``core``, all stepped at once.

    Args:
        core: the batch whose B simulations run the episodes (its model, control period
            and MuJoCo threads); each is reset first.
        control: (B, T, N) targets, T >= ``episode_steps``, or a policy (:data:`Control`).
        hinge_offsets: (B, N) added to each simulation's start hinge angles, rad, or None
            for every hinge at 0 (:meth:`~modbot_gym.batch.ModBotBatch.reset`).
        episode_steps: control steps per episode.
        record: keep every control step's state and outputs in the result.

    Returns:
        the episodes' returns, divergence and lengths, and with ``record`` their steps.

    Raises:
        ValueError: ``episode_steps`` < 1, or targets of another shape than (B, T, N).
    """
    act = _actions(core, control, episode_steps)
    core.reset(hinge_offsets=hinge_offsets)
    log = _start_record(core, episode_steps) if record else None
    alive = np.ones(core.num_sims, dtype=bool)
    steps = np.zeros(core.num_sims, dtype=np.int64)
    for t in range(episode_steps):
        ids = np.flatnonzero(alive)
        if not ids.size:
            break
        result = core.step(act(t, ids), ids)
        steps[ids] += 1
        alive[ids[result.diverged]] = False
        if log is not None:
            _write_step(log, t, core, result)
    if log is not None:
        _repeat_last(log, int(steps.max()))
    return Rollout(core.distance.copy(), ~alive, steps, **(log or {}))


def _actions(
    core: ModBotBatch, control: Control, episode_steps: int
) -> Callable[[int, np.ndarray], np.ndarray]:
    """``act(t, ids)``: the targets of simulations ``ids`` at control step ``t``, rad."""
    if not isinstance(episode_steps, int | np.integer) or episode_steps < 1:
        raise ValueError(f"episode_steps must be an integer >= 1, got {episode_steps!r}")
    size, n = core.num_sims, core.num_hinges
    if callable(control):
        policy = control
        return lambda t, ids: np.asarray(policy(core.observations())).reshape(size, -1)[ids]
    targets = np.asarray(control)
    if targets.ndim != 3 or targets.shape[0] != size or targets.shape[2] != n:
        raise ValueError(f"targets must have shape ({size}, T, {n}), got {targets.shape}")
    if targets.shape[1] < episode_steps:
        raise ValueError(f"targets hold {targets.shape[1]} steps, the episodes {episode_steps}")
    return lambda t, ids: targets[ids, t]


def _start_record(core: ModBotBatch, steps: int) -> dict[str, np.ndarray]:
    """Empty per-step arrays of ``steps`` control steps, their first state row written."""
    b, n = core.num_sims, core.num_hinges
    log = {
        "observation": np.zeros((b, steps + 1, observation_size(n))),
        "ctrl": np.zeros((b, steps, n)),
        "reward": np.zeros((b, steps)),
        "velocity": np.zeros((b, steps, 2)),
        "xy": np.zeros((b, steps + 1, 2)),
        "distance_from_origin": np.zeros((b, steps + 1)),
        "qpos": np.zeros((b, steps + 1, core.model.nq)),
        "time": np.zeros((b, steps + 1)),
    }
    _write_state(log, 0, core)
    return log


def _write_state(log: dict[str, np.ndarray], row: int, core: ModBotBatch) -> None:
    log["observation"][:, row] = core.observations()
    log["xy"][:, row] = core.xy
    log["distance_from_origin"][:, row] = core.distance
    log["qpos"][:, row] = core.qpos
    log["time"][:, row] = core.time


def _write_step(log: dict[str, np.ndarray], t: int, core: ModBotBatch, step: BatchStep) -> None:
    ids = step.ids
    log["ctrl"][ids, t] = core.ctrl[ids]
    log["reward"][ids, t] = step.reward
    log["velocity"][ids, t] = step.velocity
    _write_state(log, t + 1, core)


def _repeat_last(log: dict[str, np.ndarray], ran: int) -> None:
    """Rows after the last control step run (every simulation diverged) repeat it."""
    for name in ("observation", "xy", "distance_from_origin", "qpos", "time"):
        log[name][:, ran + 1 :] = log[name][:, ran : ran + 1]
