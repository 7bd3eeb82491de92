"""A black-box model's file: its state as arrays and JSON, and the model made back from it.

:meth:`BlackBoxAlgorithm.save <baselines.black_box.BlackBoxAlgorithm.save>` writes
:func:`model_state` with :func:`~baselines.archive.write_archive`, and
:meth:`~baselines.black_box.BlackBoxAlgorithm.load` reads it with
:func:`~baselines.archive.read_archive` and :func:`model_from_state`. The state holds
the algorithm's settings, the policy's settings and parameters, the best parameters, the
counters and the optimiser's whole state, so that a loaded model continues its run
bit-identically; nothing in it is a pickled Python object.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from gymnasium import spaces

if TYPE_CHECKING:
    from baselines.black_box import BlackBoxAlgorithm

__all__ = ["MODEL_FORMAT", "model_from_state", "model_state"]

#: The ``format`` of a saved black-box model (``state.json``): raised when it changes.
MODEL_FORMAT = "modbot-gym black-box model 1"

SelfBlackBox = TypeVar("SelfBlackBox", bound="BlackBoxAlgorithm")


def _box_to_state(space: spaces.Space) -> dict[str, Any]:
    if not isinstance(space, spaces.Box):
        raise TypeError(f"only Box spaces can be saved, got {space}")
    return {"low": space.low, "high": space.high, "dtype": space.dtype.str}


def _box_from_state(state: dict[str, Any]) -> spaces.Box:
    low, high = np.asarray(state["low"]), np.asarray(state["high"])
    return spaces.Box(low, high, shape=low.shape, dtype=np.dtype(state["dtype"]))


def model_state(model: BlackBoxAlgorithm) -> dict[str, Any]:
    """Everything :func:`model_from_state` needs to continue ``model``'s run.

    Raises:
        TypeError: a space is not a Box.
    """
    aliases = model.policy_aliases.items()
    return {
        "format": MODEL_FORMAT,
        "algorithm": type(model).__name__,
        "policy": next(k for k, v in aliases if v is model.policy_class),
        "policy_kwargs": model.policy_kwargs,
        "hyperparameters": {
            "n_eval_episodes": model.n_eval_episodes,
            "batched": model.batched,
            "nthread": model.nthread,
            "seed": model.seed,
            **{name: getattr(model, name) for name in model._constructor_arguments},
        },
        "observation_space": _box_to_state(model.observation_space),
        "action_space": _box_to_state(model.action_space),
        "counters": {
            "num_timesteps": model.num_timesteps,
            "num_evaluations": model.num_evaluations,
            "num_generations": model.num_generations,
            "episode_num": model._episode_num,
            "best_fitness": model.best_fitness,
        },
        "policy_vector": model.policy.parameters_to_vector(),
        "best_params": model.best_params,
        "optimiser": model.optimiser.state_dict(),
    }


def model_from_state(
    cls: type[SelfBlackBox], state: Any, env: Any, device: str, overrides: dict[str, Any]
) -> SelfBlackBox:
    """A ``cls`` model of a :func:`model_state`, on ``env`` (None: for prediction only).

    Args:
        cls: the algorithm the state must be of.
        state: what :func:`~baselines.archive.read_archive` read.
        env: the environment; its spaces must be the state's.
        device: torch device of the policy.
        overrides: constructor arguments that replace the saved ones.

    Raises:
        ValueError: the state is of another format, algorithm, policy or spaces.
        KeyError, TypeError, AttributeError, StopIteration: it lacks a part, or one is
            malformed.
    """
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
    _restore_counters(model, state["counters"])
    best = state["best_params"]
    model.best_params = None if best is None else np.asarray(best, dtype=np.float64)
    model.policy.load_from_vector(state["policy_vector"])
    return model


def _restore_counters(model: BlackBoxAlgorithm, counters: dict[str, Any]) -> None:
    """The saved counters and best fitness, back on ``model``."""
    model.num_timesteps = int(counters["num_timesteps"])
    model.num_evaluations = int(counters["num_evaluations"])
    model.num_generations = int(counters["num_generations"])
    model._episode_num = int(counters["episode_num"])
    model.best_fitness = float(counters["best_fitness"])
