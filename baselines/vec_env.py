"""An SB3 ``VecEnv`` whose environments are one :class:`mujoco.batch.Batch`.

    from baselines import make_vec_env  # SB3's signature; a ModBot body in one batch
    venv = make_vec_env("spider", 10, seed=0, env_kwargs={"physics": "paper"})
    model = PPO("MlpPolicy", venv).learn(15_000)

:class:`ModBotVecEnv` steps all its environments with one call into MuJoCo's C thread
pool per control step (:class:`modbot_gym.batch.ModBotBatch`, through
:class:`modbot_gym.vector.ModBotVectorEnv` in its same-step autoreset mode), where
SB3's ``DummyVecEnv`` steps them one after another and ``SubprocVecEnv`` pays pickling
and a process hop per environment and step. It keeps the semantics of ``DummyVecEnv``
over ``Monitor(gym.make(id))`` environments, which is what SB3's own ``make_vec_env``
builds, and gives the same transitions for the same seeds and actions:

- ``step`` resets an ended environment at once and returns its first observation; that
  step's info holds ``terminal_observation``, ``TimeLimit.truncated`` (truncated and not
  terminated, for bootstrapping) and Monitor's ``episode`` (``r`` return, ``l`` length,
  ``t`` wall time since creation, s); the reset's info goes to ``reset_infos``;
- rewards are float32 (SB3's buffers), observations float64;
- ``seed(s)`` makes the next ``reset()`` seed environment ``i`` with ``s + i``; later
  resets continue each environment's generator.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import registry
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices

import modbot_gym
from modbot_gym.body import Body, BodySpecError
from modbot_gym.vector import ModBotVectorEnv

__all__ = ["ModBotVecEnv", "is_modbot", "make_vec_env", "resolve_env"]

_ENTRY_POINT = "modbot_gym.env:ModBotEnv"
#: The attributes :meth:`ModBotVecEnv.set_attr` can change: the batch reads them at every
#: reset. Everything else is compiled into the batch's model.
SETTABLE_ATTRIBUTES = ("reset_noise_scale",)


def _unbatch(infos: dict[str, np.ndarray], n: int) -> list[dict[str, Any]]:
    """Gymnasium's dict of arrays (and ``_key`` masks) as one plain dict per env."""
    out: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, values in infos.items():
        if key[0] == "_" or isinstance(values, dict) or values.dtype == object:
            continue
        mask = infos[f"_{key}"]
        for i, (value, present) in enumerate(zip(values.tolist(), mask)):
            if present:
                out[i][key] = value
    return out


class ModBotVecEnv(VecEnv):
    """``n_envs`` ModBot environments of one body, as one SB3 ``VecEnv`` over one batch.

    Args:
        body: a :class:`~modbot_gym.body.Body` or its one-line spec.
        n_envs: number of environments.
        max_episode_steps: truncate after this many control steps (150 = 30 s), or None.
        nthread: MuJoCo threads; 0 uses every core.
        **env_kwargs: the arguments of :class:`~modbot_gym.env.ModBotEnv` (``physics``,
            ``timestep``, ``kp``, ``render_mode``, ...).

    ``get_attr`` reads the environment all copies are made of (``control_period``,
    ``num_hinges``, ``physics``, ...; the same for every index); ``set_attr`` changes
    only :data:`SETTABLE_ATTRIBUTES`, for all environments at once; ``env_method``
    calls ``render`` (each environment's frame); ``env_is_wrapped`` is True for
    ``Monitor`` and ``TimeLimit``, whose behaviour this VecEnv has built in.
    """

    def __init__(
        self,
        body: Body | str,
        n_envs: int,
        *,
        max_episode_steps: int | None = modbot_gym.MAX_EPISODE_STEPS,
        nthread: int = 0,
        **env_kwargs: Any,
    ):
        self.venv = ModBotVectorEnv(
            n_envs,
            body,
            max_episode_steps=max_episode_steps,
            autoreset_mode=AutoresetMode.SAME_STEP,
            nthread=nthread,
            **env_kwargs,
        )
        #: The environment all copies are made of.
        self.env = self.venv.env
        super().__init__(n_envs, self.env.observation_space, self.env.action_space)
        self._actions: np.ndarray | None = None
        self._returns = np.zeros(n_envs)
        self._lengths = np.zeros(n_envs, dtype=np.int64)
        self._t_start = time.time()

    @property
    def max_episode_steps(self) -> int | None:
        """The time limit of an episode, control steps (None: none)."""
        return self.venv.max_episode_steps

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int | np.integer):
            return [int(indices)]
        return [int(i) for i in indices]

    # ---------------------------------------------------------------- stepping
    def reset(self) -> np.ndarray:
        seeds = [None if s is None else int(s) for s in self._seeds]
        obs, infos = self.venv.reset(seed=seeds)
        self.reset_infos = _unbatch(infos, self.num_envs)
        self._returns[:] = 0.0
        self._lengths[:] = 0
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions).reshape(self.num_envs, -1)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        self._returns += rewards  # as Monitor: a float64 sum, one reward after another
        self._lengths += 1
        dones = terminated | truncated
        out = _unbatch(infos, self.num_envs)
        if dones.any():
            final = _unbatch(infos["final_info"], self.num_envs)
            elapsed = round(time.time() - self._t_start, 6)
            for i in np.flatnonzero(dones):
                self.reset_infos[i] = out[i]
                out[i] = final[i]
                out[i]["episode"] = {
                    "r": round(float(self._returns[i]), 6),
                    "l": int(self._lengths[i]),
                    "t": elapsed,
                }
                out[i]["terminal_observation"] = infos["final_obs"][i]
            self._returns[dones] = 0.0
            self._lengths[dones] = 0
        for i, info in enumerate(out):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    # ----------------------------------------------------- attributes, methods
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.env, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if attr_name not in SETTABLE_ATTRIBUTES:
            raise AttributeError(
                f"ModBotVecEnv cannot set {attr_name!r}: its environments share one compiled "
                f"model; only {', '.join(SETTABLE_ATTRIBUTES)} can change (or make a new one)"
            )
        if sorted(self._indices(indices)) != list(range(self.num_envs)):
            raise ValueError(f"ModBotVecEnv sets {attr_name!r} for all its environments at once")
        setattr(self.env, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        if method_name != "render" or method_args or method_kwargs:
            raise AttributeError(
                f"ModBotVecEnv calls only render() on its environments, not {method_name!r}: "
                "they are simulations of one batch, not separate objects"
            )
        frames = self.get_images()
        return [frames[i] for i in self._indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        built_in = wrapper_class in (Monitor, TimeLimit)
        return [built_in for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.venv.render())


def resolve_env(env_id_or_body: str | Body, env_kwargs: dict[str, Any]) -> tuple[str, dict]:
    """A Gymnasium id (``modbot_gym:``-prefixed where it is one of ours) and its kwargs.

    ``env_id_or_body`` is a Gymnasium id, a suite name (``"spider"``), a body's one-line
    spec or a :class:`~modbot_gym.body.Body`; a body goes into the kwargs of
    ``ModBot-v0``. The ``modbot_gym:`` prefix makes worker processes import
    ``modbot_gym``, which registers the ids.
    """
    if isinstance(env_id_or_body, Body):
        return "modbot_gym:ModBot-v0", {**env_kwargs, "body": env_id_or_body}
    if env_id_or_body in modbot_gym.SUITE:
        return f"modbot_gym:{modbot_gym.env_id(env_id_or_body)}", env_kwargs
    if env_id_or_body in registry:
        entry = registry[env_id_or_body].entry_point
        ours = isinstance(entry, str) and entry.startswith("modbot_gym")
        return (f"modbot_gym:{env_id_or_body}" if ours else env_id_or_body), env_kwargs
    try:
        body = Body.parse(env_id_or_body)
    except BodySpecError:
        return env_id_or_body, env_kwargs  # e.g. "module:Id-v0", which gym.make imports
    return "modbot_gym:ModBot-v0", {**env_kwargs, "body": body}


def is_modbot(env_id_or_body: str | Body) -> bool:
    """Whether :func:`make_vec_env` can batch this source (a ModBot id, name or body)."""
    env_id, _ = resolve_env(env_id_or_body, {})
    spec = registry.get(env_id.removeprefix("modbot_gym:"))
    return spec is not None and spec.entry_point == _ENTRY_POINT


def _wants_sb3(wrappers: dict[str, Any], vec_env_cls: type[VecEnv] | None) -> bool:
    """Whether the arguments ask for SB3's per-environment wrappers or VecEnv."""
    given = any(value is not None for value in wrappers.values())
    return given or vec_env_cls not in (None, ModBotVecEnv)


def make_vec_env(
    env_id: str | Body | Callable[..., gym.Env],
    n_envs: int = 1,
    seed: int | None = None,
    start_index: int = 0,
    monitor_dir: str | None = None,
    wrapper_class: Callable[[gym.Env], gym.Env] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    vec_env_cls: type[VecEnv] | None = None,
    vec_env_kwargs: dict[str, Any] | None = None,
    monitor_kwargs: dict[str, Any] | None = None,
    wrapper_kwargs: dict[str, Any] | None = None,
) -> VecEnv:
    """SB3's ``make_vec_env``, with ModBot environments in one batch.

    The signature and the semantics of
    :func:`stable_baselines3.common.env_util.make_vec_env`. A ModBot environment (module
    docstring: the same transitions) comes back as one :class:`ModBotVecEnv` unless an
    argument asks for SB3's per-environment wrappers (``monitor_dir``,
    ``wrapper_class``, ``monitor_kwargs``, ``wrapper_kwargs``, or a ``vec_env_cls``
    other than :class:`ModBotVecEnv`); then, and for any other environment, SB3's
    ``make_vec_env`` builds it, with ModBot names resolved to their ids.

    Args:
        env_id: a Gymnasium id (a ModBot one: ``"ModBot-Spider-v0"``, one of
            :func:`register_suite <modbot_gym.suites.register_suite>`'s, ``"ModBot-v0"``
            with ``body`` in ``env_kwargs``), a suite name (``"spider"``), a body's
            one-line spec, a :class:`~modbot_gym.body.Body`, or a callable returning an
            environment (SB3's).
        n_envs: number of environments.
        seed: environment ``i`` is reset with ``seed + i`` first, and the action space
            is seeded with ``seed + start_index``; None for random.
        start_index: the rank of the first environment (SB3's: it offsets the action
            space's seed).
        env_kwargs: ``max_episode_steps`` (default: the id's, 150) and the arguments of
            :class:`~modbot_gym.env.ModBotEnv` (``physics``, ``body``, ...).
        vec_env_cls: :class:`ModBotVecEnv` or None for the batch, or SB3's
            ``DummyVecEnv`` or ``SubprocVecEnv``.
        vec_env_kwargs: arguments of the VecEnv class; :class:`ModBotVecEnv` takes
            ``nthread`` (MuJoCo threads; 0, the default, uses every core).
        monitor_dir, wrapper_class, monitor_kwargs, wrapper_kwargs: SB3's.

    Raises:
        ValueError: ``vec_env_cls=ModBotVecEnv`` for an environment that is not a ModBot
            one, or ``ModBot-v0`` without a body.
    """
    wrappers = {
        "monitor_dir": monitor_dir,
        "wrapper_class": wrapper_class,
        "monitor_kwargs": monitor_kwargs,
        "wrapper_kwargs": wrapper_kwargs,
    }
    if not _batchable(env_id, vec_env_cls) or _wants_sb3(wrappers, vec_env_cls):
        return _sb3_vec_env(
            env_id, n_envs, seed, start_index, env_kwargs, vec_env_cls, vec_env_kwargs, wrappers
        )
    venv = _batch(env_id, n_envs, dict(env_kwargs or {}), dict(vec_env_kwargs or {}))
    return _seeded(venv, seed, start_index)


def _batchable(env_id: Any, vec_env_cls: type[VecEnv] | None) -> bool:
    """Whether ``env_id`` is a ModBot id, suite name, body spec or body (see make_vec_env).

    Raises:
        ValueError: ``vec_env_cls`` is :class:`ModBotVecEnv` and it is not.
    """
    batchable = isinstance(env_id, str | Body) and is_modbot(env_id)
    if vec_env_cls is ModBotVecEnv and not batchable:
        raise ValueError(
            f"vec_env_cls=ModBotVecEnv batches ModBot environments only; {env_id!r} is not "
            "a ModBot id, suite name or body spec"
        )
    return batchable


def _sb3_vec_env(
    env_id: str | Body | Callable[..., gym.Env],
    n_envs: int,
    seed: int | None,
    start_index: int,
    env_kwargs: dict[str, Any] | None,
    vec_env_cls: type[VecEnv] | None,
    vec_env_kwargs: dict[str, Any] | None,
    wrappers: dict[str, Any],
) -> VecEnv:
    """SB3's ``make_vec_env`` of the same arguments, ModBot names resolved to their ids."""
    if isinstance(env_id, str | Body):
        env_id, env_kwargs = resolve_env(env_id, dict(env_kwargs or {}))
    return sb3_make_vec_env(
        env_id,
        n_envs,
        seed,
        start_index,
        env_kwargs=env_kwargs,
        vec_env_cls=vec_env_cls,
        vec_env_kwargs=vec_env_kwargs,
        **wrappers,
    )


def _seeded(venv: ModBotVecEnv, seed: int | None, start_index: int) -> ModBotVecEnv:
    """``venv`` with environment ``i`` reset with ``seed + i`` first and the action space
    seeded with ``seed + start_index``, as SB3's ``make_vec_env`` does; None: unseeded."""
    if seed is not None:
        venv.seed(seed)
        venv.action_space.seed(seed + start_index)
    return venv


def _batch(
    env_id: str | Body, n_envs: int, env_kwargs: dict[str, Any], vec_env_kwargs: dict[str, Any]
) -> ModBotVecEnv:
    """The :class:`ModBotVecEnv` of a ModBot id, name, spec or body (see make_vec_env)."""
    env_id, kwargs = resolve_env(env_id, env_kwargs)
    name = env_id.removeprefix("modbot_gym:")
    spec = registry[name]
    kwargs = {**spec.kwargs, **kwargs}
    body = kwargs.pop("body", None)
    if body is None:
        raise ValueError(
            f"{name} needs a body: make_vec_env({name!r}, n, env_kwargs={{'body': 'C[F:H0]'}})"
        )
    max_episode_steps = kwargs.pop("max_episode_steps", spec.max_episode_steps)
    return ModBotVecEnv(
        body, n_envs, max_episode_steps=max_episode_steps, **vec_env_kwargs, **kwargs
    )
