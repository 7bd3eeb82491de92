"""The hyperparameters of a run: RL Zoo's ``key:value`` syntax read safely, and checked.

``-params`` and ``--env-kwargs`` take RL Zoo's ``StoreDict`` syntax: :func:`parse_params`
reads each value as a Python literal (``dict(key=value)`` included) and never evaluates
anything else, so every value of the shipped ``baselines/hyperparams/*.yml`` reads as
RL Zoo reads it. :func:`check_params` refuses, in one line naming ``params``, a
hyperparameter the algorithm does not take or a known one of the wrong type or out of
range, before a model is made.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Sequence
from typing import Any

from baselines.frameworks import POLICIES, algorithm
from modbot_gym.cli import FieldError, accepted_names, choose

#: PPO's ``-params vec_env:...``: its environments in one MuJoCo batch (the default; with
#: ``nthread:K`` MuJoCo threads, 0 = every core), one after another in this process, or
#: one process each (SB3's ``DummyVecEnv``, ``SubprocVecEnv``).
VEC_ENVS = ("batched", "dummy", "subproc")
#: PPO's hyperparameters that choose its environments rather than go to ``PPO``.
PPO_ENV_PARAMS = ("n_envs", "vec_env", "nthread")


def _literal(node: ast.expr) -> Any:
    """A Python literal, where ``dict(key=value, ...)`` counts as one (RL Zoo's syntax)."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        if node.args or any(k.arg is None for k in node.keywords):
            raise ValueError("dict() takes keyword arguments only here")
        return {k.arg: _literal(k.value) for k in node.keywords}
    if isinstance(node, ast.List | ast.Tuple):
        items = [_literal(e) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict):
        return {_literal(k): _literal(v) for k, v in zip(node.keys, node.values)}
    return ast.literal_eval(node)


def parse_value(raw: str) -> Any:
    """A ``-params``/``--env-kwargs`` value in RL Zoo's syntax.

    Python literals (``0.7``, ``[64, 64]``, ``None``, ``"text"``), ``dict(key=value)``
    of literals, and anything else as the string itself: ``lin_3e-4`` stays a string
    here, and :func:`resolve_schedules` turns it into a linear schedule (RL Zoo's
    meaning) when the model is built. Nothing is evaluated: ``__import__('os')`` stays
    the string it is.
    """
    try:
        return _literal(ast.parse(raw.strip(), mode="eval").body)
    except (ValueError, SyntaxError, TypeError):
        return raw


#: The scalar hyperparameters checked before a model is made: (types, lowest, highest,
#: lowest excluded); a float must also be finite. The highest of the counts bound the
#: memory and time of a run (a population of 10^8 CPGs is 14 GB before it starts), so
#: that a typo fails here. Others go to the algorithm as they are, which checks them
#: when the model is made (:func:`~baselines.train.train`).
PARAM_CHECKS: dict[str, tuple[tuple[type, ...], float, float, bool]] = {
    "population_size": ((int,), 3, 10_000, False),
    "f": ((int, float), -math.inf, math.inf, False),
    "cr": ((int, float), 0.0, 1.0, False),
    "popsize": ((int,), 3, 10_000, False),  # pycma's least, mirrors aside
    "sigma0": ((int, float), 0.0, math.inf, True),
    "n_eval_episodes": ((int,), 1, 1_000, False),
    "nthread": ((int,), 0, 1_024, False),
    "batched": ((bool,), 0, 1, False),
    "verbose": ((int,), 0, 2, False),
    "n_envs": ((int,), 1, 1_024, False),
    "n_steps": ((int,), 1, 1_000_000, False),
    "batch_size": ((int,), 2, 10_000_000, False),
    "n_epochs": ((int,), 1, 10_000, False),
    "gamma": ((int, float), 0.0, 1.0, False),
    "gae_lambda": ((int, float), 0.0, 1.0, False),
    "clip_range": ((int, float), 0.0, math.inf, True),
    "ent_coef": ((int, float), 0.0, math.inf, False),
    "vf_coef": ((int, float), 0.0, math.inf, False),
    "max_grad_norm": ((int, float), 0.0, math.inf, True),
    "learning_rate": ((int, float), 0.0, math.inf, True),
}


#: The hyperparameters that are dicts of keyword arguments.
DICT_PARAMS = ("policy_kwargs", "cma_options")


def param_names(algo: str, policy: str) -> tuple[list[str], set[str] | None]:
    """The hyperparameters ``algo`` takes (its class's keyword arguments, PPO's
    :data:`PPO_ENV_PARAMS` too), and the ``policy_kwargs`` names of its ``policy``
    (None: any)."""
    cls = algorithm(algo)
    names = accepted_names(cls) or set()
    names -= {"policy", "env", "seed"}  # given by the run
    names |= set(PPO_ENV_PARAMS) if algo == "ppo" else set()
    policy_names = accepted_names(cls.policy_aliases[POLICIES[policy]])
    if policy_names is not None:
        policy_names -= {"observation_space", "action_space", "lr_schedule"}
    return sorted(n for n in names if not n.startswith("_")), policy_names


def check_params(params: dict[str, Any], algo: str, policy: str) -> None:
    """Refuse a hyperparameter ``algo`` does not take (a close match suggested), or a
    known one of the wrong type or out of range, in one line.

    Raises:
        FieldError: of ``params``.
    """
    names, policy_names = param_names(algo, policy)
    label = f"{algorithm(algo).__name__} hyperparameter"
    for key, value in params.items():
        choose(key, names, label, "params", exact=True)
        if key in DICT_PARAMS and not isinstance(value, dict):
            raise FieldError(
                f"{{params}} {key}:{value!r} must be a dict, e.g. {key}:{{}}", "params"
            )
        if key == "bounds" and value is not None:
            _check_bounds(value)
        if key == "device":
            _check_device(value)
        if key in SCHEDULE_KEYS and isinstance(value, str):
            resolve_schedules({key: value})
            continue
        if key not in PARAM_CHECKS:
            continue
        types, low, high, open_low = PARAM_CHECKS[key]
        is_bool = isinstance(value, bool)
        if (is_bool and bool not in types) or not isinstance(value, types):
            kinds = " or ".join(t.__name__ for t in types)
            article = "an" if kinds[0] in "aeiou" else "a"
            raise FieldError(f"{{params}} {key}:{value!r} must be {article} {kinds}", "params")
        if isinstance(value, float) and not math.isfinite(value):
            raise FieldError(f"{{params}} {key}:{value!r} must be finite", "params")
        if not is_bool and not (low <= value <= high and not (open_low and value == low)):
            bound = f"{'>' if open_low else '>='} {low}" + (
                f" and <= {high}" if high < math.inf else ""
            )
            raise FieldError(f"{{params}} {key}:{value!r} must be {bound}", "params")
    _check_option_names(params, policy_names)
    if algo == "ppo":
        vec_env = params.get("vec_env", "batched")
        if vec_env not in VEC_ENVS:
            raise FieldError(
                f"{{params}} vec_env:{vec_env}; choose one of {', '.join(VEC_ENVS)}", "params"
            )
        if params.get("nthread", 0) != 0 and vec_env != "batched":
            raise FieldError(
                f"{{params}} nthread: only with vec_env:batched, not {vec_env}", "params"
            )


def _check_bounds(value: Any) -> None:
    """``bounds``: two finite numbers, the low one first."""
    numbers = (
        isinstance(value, tuple | list)
        and len(value) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    )
    if not numbers or not all(math.isfinite(v) for v in value) or not value[0] < value[1]:
        raise FieldError(
            f"{{params}} bounds:{value!r} must be (low, high), two finite numbers with "
            "low < high, or None",
            "params",
        )


def _check_device(value: Any) -> None:
    """``device``: ``"auto"`` or a device torch knows (``"cpu"``, ``"cuda:0"``)."""
    import torch

    try:
        if value != "auto":
            torch.device(value)
    except (RuntimeError, TypeError):
        raise FieldError(
            f"{{params}} device:{value!r} is no torch device; give 'auto', 'cpu' or 'cuda'",
            "params",
        ) from None


def _check_option_names(params: dict[str, Any], policy_names: set[str] | None) -> None:
    """The names inside ``policy_kwargs`` (the policy's) and ``cma_options`` (pycma's,
    less the two that the optimiser's seeding sets)."""
    if policy_names is not None:
        for name in params.get("policy_kwargs") or {}:
            choose(name, sorted(policy_names), "policy_kwargs name", "params", exact=True)
    if params.get("cma_options"):
        import cma  # here: only a run with cma_options needs it

        names = sorted(set(cma.CMAOptions()) - {"seed", "randn"})
        for name in params["cma_options"]:
            if name in ("popsize", "bounds"):  # arguments of CMAES: checked there
                raise FieldError(
                    f"{{params}} cma_options {name}: set it with -params {name}:...", "params"
                )
            choose(name, names, "cma_options name", "params", exact=True)


def parse_params(items: Sequence[str], field: str = "params") -> dict[str, Any]:
    """``key:value`` pairs (RL Zoo's ``StoreDict``), values by :func:`parse_value`.

    Raises:
        FieldError: of ``field``, for an item that is not ``key:value``.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition(":")
        if not sep or not key:
            raise FieldError(f"{{{field}}} wants key:value, got {item!r}", field)
        out[key] = parse_value(raw)
    return out


#: Hyperparameters that RL Zoo reads as schedules: ``lin_<x>`` decays linearly from x to 0.
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


def resolve_schedules(params: dict[str, Any]) -> dict[str, Any]:
    """``lin_<x>`` values of :data:`SCHEDULE_KEYS` as SB3 linear schedules from x to 0."""
    out = dict(params)
    for key in SCHEDULE_KEYS:
        value = out.get(key)
        if isinstance(value, str):
            kind, _, initial = value.partition("_")
            try:
                start = float(initial)
            except ValueError:
                start = None
            if kind != "lin" or start is None:
                raise FieldError(
                    f"{{params}} {key}:{value}: a schedule is lin_<initial value>", "params"
                )
            from stable_baselines3.common.utils import LinearSchedule

            out[key] = LinearSchedule(start, 0.0, 1.0)
    return out


def check_ppo_budget(evaluations: int, episode_steps: int, params: dict[str, Any]) -> None:
    """Refuse a budget PPO cannot run as exactly ``evaluations`` episodes in whole updates.

    An update collects ``n_envs x n_steps`` steps, which is ``n_envs x n_steps /
    episode_steps`` whole episodes only if ``n_steps`` is a multiple of the episode.

    Raises:
        FieldError: of ``params`` (``n_steps``) or ``evaluations``.
    """
    from baselines.ppo import PAPER_N_ENVS

    n_envs = int(params.get("n_envs", PAPER_N_ENVS))
    n_steps = int(params.get("n_steps", episode_steps))
    if n_steps % episode_steps:
        raise FieldError(
            f"{{params}} n_steps:{n_steps} is not a whole number of {episode_steps}-step episodes",
            "params",
        )
    per_update = n_envs * n_steps // episode_steps
    if evaluations % per_update:
        lower = evaluations // per_update * per_update
        choices = " or ".join(str(n) for n in (lower, lower + per_update) if n > 0)
        raise FieldError(
            f"{{evaluations}} {evaluations}: PPO runs {per_update} episodes per update "
            f"({n_envs} environments x {n_steps // episode_steps}), so give a multiple of "
            f"{per_update}: {choices}",
            "evaluations",
        )
