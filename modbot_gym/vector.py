r"""A Gymnasium vector environment whose environments are one :class:`mujoco.batch.Batch`.

``gym.make_vec("ModBot-Gecko-v0", num_envs=64)`` returns a :class:`ModBotVectorEnv`
(every ModBot id registers it as its ``vector_entry_point``; ``vectorization_mode="sync"``
or ``"async"`` still gives Gymnasium's generic vectors). Each step writes all targets,
steps every environment ``frame_skip`` MuJoCo steps in MuJoCo's C thread pool in one
call, and computes observations, rewards, divergence and infos for all of them in numpy
(:class:`modbot_gym.batch.ModBotBatch`): no Python loop over environments, no process.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from modbot_gym.batch import BatchStep, ModBotBatch
from modbot_gym.body import Body
from modbot_gym.env import ModBotEnv
from modbot_gym.spaces import step_info
from modbot_gym.task import CONTROL_FREQUENCY

__all__ = ["ModBotVectorEnv"]


class ModBotVectorEnv(VectorEnv):
    r"""``num_envs`` copies of one :class:`~modbot_gym.env.ModBotEnv`, stepped as one batch.

    With the same seeds and actions it gives the same observations, rewards,
    terminations, truncations and infos as Gymnasium's ``SyncVectorEnv`` over
    ``num_envs`` ``gym.make`` environments, to float precision (the trajectories are
    MuJoCo's, bit for bit; only the distance's square root may round differently).

    ## Spaces

    ``single_observation_space`` and ``single_action_space`` are those of
    :class:`~modbot_gym.env.ModBotEnv`; ``observation_space`` is (num_envs, 3N + 4)
    float64 and ``action_space`` (num_envs, N) float32, by ``batch_space``.

    ## Episodes

    ==================  ===========================================================
    termination         an environment whose simulation diverges terminates alone,
                        with ``info["diverged"]`` True (and its episode scores 0)
    truncation          after ``max_episode_steps`` steps (the registration's 150)
    autoreset           ``autoreset_mode``: ``NEXT_STEP`` (Gymnasium's default: the
                        step after an episode ends resets that environment and
                        returns its first observation, reward 0), ``SAME_STEP`` (the
                        reset happens in the same step; ``info["final_obs"]`` and
                        ``info["final_info"]`` hold the last observation and info),
                        or ``DISABLED`` (reset ended environments yourself with
                        ``reset(options={"reset_mask": mask})``); also in
                        ``metadata["autoreset_mode"]``
    seeds               ``reset(seed=s)`` seeds environment ``i`` with ``s + i``,
                        ``reset(seed=[s0, s1, ...])`` each with its own (None: fresh
                        entropy); they drive ``reset_noise_scale``, and autoresets
                        continue each environment's generator, as ``SyncVectorEnv``
    ==================  ===========================================================

    ## Infos

    Gymnasium's vector form: a dict of (num_envs,) arrays, each key ``k`` with its mask
    ``_k``, with the keys of :class:`~modbot_gym.env.ModBotEnv`'s info (``x_position``,
    ``y_position``, ``x_velocity``, ``y_velocity``, ``distance_from_origin``,
    ``speed_cm_s``, ``diverged``) for every environment.

    ## Arguments

    ``num_envs``, then every argument of :class:`~modbot_gym.env.ModBotEnv` (``body``,
    ``physics``, ``timestep``, ``kp``, ..., ``render_mode``, ``width``, ``height``), and:

    =====================  ==============  ==========================================
    argument               default         meaning
    =====================  ==============  ==========================================
    ``max_episode_steps``  None            truncate after this many control steps
                                           (``gym.make_vec`` passes the id's 150)
    ``autoreset_mode``     ``NEXT_STEP``   an :class:`~gymnasium.vector.AutoresetMode`
                                           or its value (``"NextStep"``, ...)
    ``nthread``            0               MuJoCo threads; 0 uses every core
    =====================  ==============  ==========================================

    ``render()`` (with ``render_mode="rgb_array"``) returns a tuple of every
    environment's frame, as Gymnasium's vector environments do, drawn by
    ``ModBotEnv.render`` at the state itself (a ``ModBotEnv`` after ``mj_step`` draws
    MuJoCo's positions of one MuJoCo step before).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": CONTROL_FREQUENCY}

    def __init__(
        self,
        num_envs: int,
        body: Body | str,
        *,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        nthread: int = 0,
        render_mode: str | None = None,
        **env_kwargs: Any,
    ):
        if not isinstance(num_envs, int | np.integer) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None and (
            not isinstance(max_episode_steps, int | np.integer) or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be an integer >= 1 or None, got {max_episode_steps!r}"
            )
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            modes = ", ".join(m.value for m in AutoresetMode)
            raise ValueError(
                f"autoreset_mode must be one of {modes}, got {autoreset_mode!r}"
            ) from None
        if render_mode not in (None, "rgb_array"):
            raise ValueError(
                f"ModBotVectorEnv renders rgb_array frames only, got render_mode={render_mode!r}"
            )
        #: The environment all copies are made of: its model, spaces and constants (its
        #: own simulation only serves to render).
        self.env = ModBotEnv(body, render_mode=render_mode, **env_kwargs)
        self.core = ModBotBatch(self.env, int(num_envs), nthread=nthread)
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = render_mode
        self.metadata = {
            **self.env.metadata,
            "render_modes": ["rgb_array"],
            "autoreset_mode": self.autoreset_mode,
        }
        self.single_observation_space = self.env.observation_space
        self.single_action_space = self.env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

        n = self.num_envs
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._seeds: list[int | None] = [None] * n
        self.elapsed_steps = np.zeros(n, dtype=np.int64)
        self._needs_reset = np.ones(n, dtype=bool)
        self._started = False

    # ------------------------------------------------------------------ seeds
    @property
    def np_random(self) -> tuple[np.random.Generator, ...]:
        """Each environment's generator (of its reset noise), as ``SyncVectorEnv``'s."""
        return tuple(self._rng(i) for i in range(self.num_envs))

    @property
    def np_random_seed(self) -> tuple[int | None, ...]:
        """Each environment's seed (drawn from entropy where none was given), as
        ``SyncVectorEnv``'s."""
        for i in range(self.num_envs):
            self._rng(i)  # creates the generators that are still missing
        return tuple(self._seeds)

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i], self._seeds[i] = seeding.np_random()
        return self._rngs[i]

    def _seed_list(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int | np.integer):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"reset(seed=...) got {len(seeds)} seeds for num_envs={self.num_envs}")
        return seeds

    # -------------------------------------------------------------- episodes
    def _reset_envs(self, ids: np.ndarray, seeds: Sequence[int | None]) -> None:
        for i, seed in zip(ids, seeds):
            if seed is not None:
                self._rngs[i], self._seeds[i] = seeding.np_random(int(seed))
        scale = self.env.reset_noise_scale
        offsets = None
        if scale > 0:
            n = self.env.num_hinges
            offsets = np.stack([self._rng(i).uniform(-scale, scale, n) for i in ids])
        self.core.reset(ids, hinge_offsets=offsets)
        self.elapsed_steps[ids] = 0
        self._needs_reset[ids] = False

    def _infos(self, velocity: np.ndarray, diverged: np.ndarray) -> dict[str, np.ndarray]:
        core = self.core
        values = step_info(core.xy, velocity, core.distance, core.time, diverged)
        infos: dict[str, np.ndarray] = {}
        for key, value in values.items():
            infos[key] = value
            infos[f"_{key}"] = np.ones(self.num_envs, dtype=bool)
        return infos

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every environment, or those of ``options["reset_mask"]``.

        Args:
            seed: an int (environment ``i`` gets ``seed + i``), one seed (or None) per
                environment, or None.
            options: ``{"reset_mask": (num_envs,) bool array}`` resets only those
                environments (required after an episode ends under ``DISABLED``).

        Returns:
            The (num_envs, 3N + 4) observations and the infos of all environments.
        """
        seeds = self._seed_list(seed)
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            mask = options["reset_mask"]
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_):
                raise TypeError("options['reset_mask'] must be a numpy array of dtype bool")
            if mask.shape != (self.num_envs,) or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] must have shape ({self.num_envs},) and at least "
                    f"one True value, got {mask!r}"
                )
            if not self._started and not mask.all():
                raise ValueError("the first reset must reset every environment")
        ids = np.flatnonzero(mask)
        self._reset_envs(ids, [seeds[i] for i in ids])
        self._started = True
        velocity = np.zeros((self.num_envs, 2))
        return self.core.observations(), self._infos(velocity, np.zeros(self.num_envs, bool))

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """One control step of every environment (or its autoreset, under ``NEXT_STEP``).

        Args:
            actions: (num_envs, N) target angles, rad, as :meth:`ModBotEnv.step
                <modbot_gym.env.ModBotEnv.step>` takes them.

        Returns:
            observations (num_envs, 3N + 4), rewards (num_envs,) m, terminations and
            truncations (num_envs,) bool, infos (see the class docstring).
        """
        if not self._started:
            raise RuntimeError("ModBotVectorEnv.step called before reset()")
        n = self.num_envs
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise ValueError(
                f"actions must have shape {self.action_space.shape} (num_envs, hinges), "
                f"got {actions.shape}"
            )
        resetting = self._needs_reset.copy()
        if resetting.any() and self.autoreset_mode is AutoresetMode.DISABLED:
            raise RuntimeError(
                f"environments {np.flatnonzero(resetting).tolist()} have ended; with "
                "autoreset_mode DISABLED reset them with reset(options={'reset_mask': ...})"
            )
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        velocity = np.zeros((n, 2))
        ids = np.flatnonzero(~resetting)
        if len(ids):
            result: BatchStep = self.core.step(actions[ids], ids)
            rewards[ids] = result.reward
            terminated[ids] = result.diverged
            velocity[ids] = result.velocity
            self.elapsed_steps[ids] += 1
        truncated = np.zeros(n, dtype=bool)
        if self.max_episode_steps is not None:
            truncated[ids] = self.elapsed_steps[ids] >= self.max_episode_steps
        if resetting.any():  # NEXT_STEP: this step is their reset
            self._reset_envs(np.flatnonzero(resetting), [None] * int(resetting.sum()))
        ended = terminated | truncated
        observations = self.core.observations()
        infos = self._infos(velocity, terminated)
        if ended.any() and self.autoreset_mode is AutoresetMode.SAME_STEP:
            observations, infos = self._autoreset_same_step(
                ended, terminated, velocity, observations, infos
            )
        else:
            self._needs_reset = ended
        return observations, rewards, terminated, truncated, infos

    def _autoreset_same_step(
        self,
        ended: np.ndarray,
        terminated: np.ndarray,
        velocity: np.ndarray,
        observations: np.ndarray,
        infos: dict[str, Any],
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """``SAME_STEP``'s autoreset: the environments that ended reset in this step.

        Returns:
            The observations and infos after the reset, the infos with ``final_obs`` and
            ``final_info`` (the ended environments' last observation and info) added.
        """
        n = self.num_envs
        final_obs = np.full(n, None, dtype=object)
        for i in np.flatnonzero(ended):
            final_obs[i] = observations[i]
        final_info = {
            key: np.where(ended, value, np.zeros_like(value)) if key[0] != "_" else ended.copy()
            for key, value in infos.items()
        }
        ids_ended = np.flatnonzero(ended)
        self._reset_envs(ids_ended, [None] * len(ids_ended))
        observations = self.core.observations()
        reset_velocity = np.where(ended[:, None], 0.0, velocity)
        infos = self._infos(reset_velocity, terminated & ~ended)
        infos.update(
            final_obs=final_obs,
            _final_obs=ended.copy(),
            final_info=final_info,
            _final_info=ended.copy(),
        )
        return observations, infos

    # ------------------------------------------------------------- rendering
    def render(self) -> tuple[np.ndarray | None, ...]:
        """Every environment's frame (``render_mode="rgb_array"``), as a tuple."""
        env = self.env
        frames = []
        for i in range(self.num_envs):
            # the template's MjData takes environment i's state, to render it
            self.core.batch.get_data(i, env.data)
            mujoco.mj_forward(env.model, env.data)
            frames.append(env.render())
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        self.env.close()
