"""A controller's speed that belongs to the controller: its mean over perturbed starts.

    from baselines import evaluate
    score = evaluate(model, "ModBot-Spider-v0")          # any SB3 model of a ModBot body
    print(score)   # 11.8 cm/s [9.9, 13.7] (95% t-interval of 20 starts ±0.01 rad)

A learned gait is often chaotic: the same controller started 1e-6 rad away walks another
walk. The paper's score, the best of 1000 episodes, is then an extreme value, and an
optimiser picks the luckiest episode (ANN+RevDE's best in learning, 40.3 cm/s, walks
11.8 cm/s from starts 1e-6 rad off). So :func:`evaluate` scores a controller by the mean
speed of :data:`DRAWS` episodes, each from a start whose every hinge is offset uniformly
within ±:data:`NOISE_RAD` rad, drawn from ``np.random.default_rng(seed)``
(:func:`start_offsets`): the same seed gives the same score, and a controller's score no
longer rests on one start. A draw that diverges scores 0, as its episode's return does.

All draws run at once, one simulation each of one :class:`~modbot_gym.batch.ModBotBatch`
(MuJoCo's batched stepping, in C): one ``Batch.step`` call and one batched forward pass
of the policy per control step (:func:`rollout_model`, through
:func:`modbot_gym.rollout.rollout`). The CPG and the ANN of the black-box algorithms run
through their batched controllers (:func:`baselines.evaluation.batch_control`, the path
they learned on; the CPG's targets are computed up front); any other model through its
``predict``, all draws in one call.

``baselines.enjoy --draws N`` and ``baselines.study replay`` score with this module.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from baselines.evaluation import batch_control
from modbot_gym.batch import ModBotBatch
from modbot_gym.env import ModBotEnv
from modbot_gym.rollout import Control, Rollout, rollout
from modbot_gym.task import MAX_EPISODE_STEPS, speed_cm_s

if TYPE_CHECKING:
    import torch

__all__ = [
    "CONFIDENCE",
    "DRAWS",
    "MAX_DRAWS",
    "NOISE_RAD",
    "SEED",
    "Score",
    "evaluate",
    "rollout_model",
    "start_offsets",
]

#: The most draws scored at once: each is one simulation of one batch, so a bound on its
#: memory (10^8 draws ran out of it in MuJoCo's allocation).
MAX_DRAWS = 10_000
#: The bound of every hinge's start offset, rad: each draw starts every hinge uniformly
#: within ±NOISE_RAD of the environment's start angle (0). A hobby servo's backlash and
#: deadband are about 0.5 to 1 degree (0.009 to 0.017 rad), far above the 1e-6 rad
#: that already sends a chaotic gait elsewhere: 0.01 rad is the smallest perturbation a
#: physical robot could not avoid, yet small beside the ±1 rad amplitude of its gaits.
NOISE_RAD = 0.01
#: Perturbed starts a controller's speed is the mean of.
DRAWS = 20
#: The default seed of the start offsets (and of a stochastic policy's sampling).
SEED = 0
#: The coverage of :attr:`Score.low` and :attr:`Score.high`.
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Score:
    """A controller's speed over perturbed starts (:func:`evaluate`).

    Attributes:
        speeds: (draws,) each draw's speed, cm/s (:func:`modbot_gym.speed_cm_s` of its
            xy displacement after the episode; 0 where it diverged).
        diverged: (draws,) whether each draw's simulation blew up.
        mean: the mean of ``speeds``, cm/s: the controller's speed.
        low, high: the :data:`CONFIDENCE` Student-t interval of the mean, cm/s
            (``mean ± t(0.975, draws - 1) × SD / sqrt(draws)``; the draws are independent
            starts of one controller).
        noise: the bound of the start offsets, rad.
        seed: the seed of the start offsets.
    """

    speeds: np.ndarray
    diverged: np.ndarray
    mean: float
    low: float
    high: float
    noise: float
    seed: int

    @property
    def draws(self) -> int:
        """The number of starts."""
        return len(self.speeds)

    @property
    def num_diverged(self) -> int:
        """How many draws diverged."""
        return int(np.count_nonzero(self.diverged))

    def __str__(self) -> str:
        blew = f", {self.num_diverged} diverged" if self.num_diverged else ""
        return (
            f"{self.mean:.2f} cm/s [{self.low:.2f}, {self.high:.2f}] ({CONFIDENCE:.0%} "
            f"t-interval of {self.draws} starts ±{self.noise:g} rad{blew})"
        )


def start_offsets(
    draws: int, num_hinges: int, noise: float = NOISE_RAD, seed: int = SEED
) -> np.ndarray:
    """(draws, num_hinges) start offsets, rad: row k is draw k's, each hinge uniform in
    [-noise, noise), from ``np.random.default_rng(seed)``. The first k rows are the same
    for any ``draws`` >= k."""
    return np.random.default_rng(seed).uniform(-noise, noise, size=(draws, num_hinges))


def _modbot_env(env: Any) -> tuple[ModBotEnv, int | None, bool]:
    """The ModBot environment of a registered id or a Gymnasium env, its time limit (None
    if it has none) and whether it was made here (and is to be closed)."""
    made = isinstance(env, str)
    if made:
        env = gym.make(env)
    inner = env.unwrapped if isinstance(env, gym.Env) else None
    if not isinstance(inner, ModBotEnv):
        if made:
            env.close()
        raise TypeError(
            "env must be a ModBot environment's id (e.g. 'ModBot-Spider-v0') or a "
            f"gymnasium.Env of a ModBotEnv, not {type(env).__name__}"
        )
    spec = env.spec if env.spec is not None else inner.spec
    steps = None if spec is None else spec.max_episode_steps
    return inner, steps, made


def _check_model(model: Any, env: ModBotEnv) -> None:
    """A ``predict`` and, where the model says, the body's observation and action shapes
    and the body itself (a CPG's couplings are its body's)."""
    if not callable(getattr(model, "predict", None)):
        raise TypeError(
            f"model must be an SB3 model or policy (it has no predict()), not "
            f"{type(model).__name__}"
        )
    for name in ("observation_space", "action_space"):
        theirs = getattr(getattr(model, name, None), "shape", None)
        ours = getattr(env, name).shape
        if theirs is not None and tuple(theirs) != ours:
            raise ValueError(
                f"model's {name} has shape {tuple(theirs)}, the body's {ours}: the model "
                "was made for another body"
            )
    body = getattr(getattr(model, "policy", model), "body", None)
    if isinstance(body, str) and body != str(env.body):
        raise ValueError(f"model's controller is of the body {body}, the env's is {env.body}")


@contextmanager
def _torch_seeded(seed: int, device: torch.device) -> Iterator[None]:
    """torch's random generator seeded with ``seed`` inside, restored afterwards."""
    import torch

    devices = [device] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        yield


def _control(model: Any, num_sims: int, steps: int, deterministic: bool) -> Control:
    """The :data:`~modbot_gym.rollout.Control` of ``model`` in every one of ``num_sims``."""
    policy = getattr(model, "policy", model)
    controller = getattr(policy, "batch_controller", None)
    if controller is not None:  # the CPG or the ANN: the path they learned on
        vector = np.asarray(policy.parameters_to_vector(), dtype=np.float64)
        return batch_control(controller, np.tile(vector, (num_sims, 1)), steps)
    state, start = None, np.ones(num_sims, dtype=bool)

    def act(obs: np.ndarray) -> np.ndarray:
        nonlocal state, start
        action, state = model.predict(
            obs, state=state, episode_start=start, deterministic=deterministic
        )
        start = np.zeros(num_sims, dtype=bool)
        return action

    return act


def rollout_model(
    model: Any,
    env: Any,
    offsets: np.ndarray,
    *,
    episode_steps: int | None = None,
    deterministic: bool = True,
    seed: int = SEED,
    nthread: int = 0,
    record: bool = False,
) -> Rollout:
    """One episode of ``model`` per row of ``offsets``, all in one batch.

    :func:`modbot_gym.rollout.rollout` with an SB3 model's controller: its batched
    controller where it has one (the CPG, the ANN), else its ``predict``, every
    simulation in one call per control step.

    Args:
        model: an SB3 model (or policy) of the body's observation and action spaces.
        env: the environment (see :func:`evaluate`).
        offsets: (sims, N) each simulation's start offsets of the N hinges, rad.
        episode_steps: control steps per episode (None: the env's time limit, else 150).
        deterministic: the policy's mean action, or else sampled ones.
        seed: seeds torch's sampling (restored afterwards) where the actions are sampled.
        nthread: MuJoCo threads; 0 uses every core.
        record: keep every control step (:class:`~modbot_gym.rollout.Rollout`).

    Returns:
        the episodes: each simulation's xy displacement after it (m, 0 where it
        diverged), whether it diverged, its length, and with ``record`` its steps.
    """
    core_env, limit, made = _modbot_env(env)
    try:
        _check_model(model, core_env)
        steps = episode_steps if episode_steps is not None else (limit or MAX_EPISODE_STEPS)
        if not isinstance(steps, int | np.integer) or steps < 1:
            raise ValueError(f"episode_steps must be an integer >= 1, got {steps!r}")
        offsets = np.asarray(offsets, dtype=np.float64)
        if offsets.ndim != 2 or offsets.shape[1] != core_env.num_hinges or not len(offsets):
            raise ValueError(
                f"offsets must have shape (sims, {core_env.num_hinges}), one row per "
                f"simulation, got {offsets.shape}"
            )
        core = ModBotBatch(core_env, len(offsets), nthread=nthread)
        import torch

        device = getattr(getattr(model, "policy", model), "device", torch.device("cpu"))
        with _torch_seeded(seed, torch.device(device)):
            control = _control(model, len(offsets), steps, deterministic)
            return rollout(core, control, offsets, episode_steps=steps, record=record)
    finally:
        if made:
            core_env.close()


def _check_starts(draws: Any, noise: Any, seed: Any) -> None:
    """Raises ValueError, naming it, for a bad ``draws``, ``noise`` or ``seed``."""
    if not isinstance(draws, int | np.integer) or isinstance(draws, bool) or draws < 2:
        raise ValueError(f"draws must be an integer >= 2 (the interval needs two), got {draws!r}")
    if draws > MAX_DRAWS:
        raise ValueError(f"draws must be at most {MAX_DRAWS} (MAX_DRAWS), got {draws}")
    if not isinstance(noise, numbers.Real) or isinstance(noise, bool) or not 0 <= noise < math.inf:
        raise ValueError(f"noise must be a finite number of rad >= 0, got {noise!r}")
    if not isinstance(seed, int | np.integer) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")


def evaluate(
    model: Any,
    env: Any,
    draws: int = DRAWS,
    *,
    noise: float = NOISE_RAD,
    seed: int = SEED,
    deterministic: bool = True,
    episode_steps: int | None = None,
    nthread: int = 0,
) -> Score:
    """The speed of ``model``'s controller over ``draws`` perturbed starts (module docstring).

    Args:
        model: any SB3 model (``PPO("MlpPolicy", env)``, :class:`~baselines.ppo.PaperPPO`
            with the DRL policy, :class:`~baselines.RevDE` or :class:`~baselines.CMAES`)
            or policy whose observation and action spaces are the body's. Observation
            wrappers (``VecNormalize``) are not applied.
        env: a ModBot environment's id (``"ModBot-Spider-v0"``) or a Gymnasium env of a
            :class:`~modbot_gym.ModBotEnv` (wrapped or not): its body, physics and control
            period are used, its own simulation and ``reset_noise_scale`` are not.
        draws: perturbed starts, >= 2 (the interval needs two).
        noise: the bound of every hinge's start offset, rad (:data:`NOISE_RAD`).
        seed: seeds the start offsets (:func:`start_offsets`) and a stochastic policy's
            sampling: the same seed gives the same score.
        deterministic: the policy's mean action; False samples (a black-box policy is
            deterministic either way).
        episode_steps: control steps per episode (None: the env's time limit, else 150).
        nthread: MuJoCo threads; 0 uses every core.

    Raises:
        TypeError: ``model`` has no ``predict``, or ``env`` is no ModBot environment.
        ValueError: a bad ``draws``, ``noise``, ``seed`` or ``episode_steps``, or a model
            of another body; the message names it.
    """
    _check_starts(draws, noise, seed)
    core_env, limit, made = _modbot_env(env)
    try:
        steps = episode_steps if episode_steps is not None else (limit or MAX_EPISODE_STEPS)
        offsets = start_offsets(draws, core_env.num_hinges, noise, seed)
        episodes = rollout_model(
            model,
            core_env,
            offsets,
            episode_steps=steps,
            deterministic=deterministic,
            seed=seed,
            nthread=nthread,
        )
        distance, diverged = episodes.distance, episodes.diverged
        seconds = steps * core_env.control_period
    finally:
        if made:
            core_env.close()
    from scipy import stats

    speeds = speed_cm_s(distance, seconds)
    mean = float(speeds.mean())
    half = stats.t.ppf(0.5 + CONFIDENCE / 2, draws - 1) * speeds.std(ddof=1) / math.sqrt(draws)
    return Score(speeds, diverged, mean, mean - half, mean + half, float(noise), int(seed))
