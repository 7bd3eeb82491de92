"""RevDE, CMA-ES and the paper's PPO inside RL Zoo: train, ``-optimize`` and enjoy.

    python -m baselines.rl_zoo --algo revde --env ModBot-Spider-v0
    python -m baselines.rl_zoo --algo cmaes --env ModBot-Gecko-v0 -n 30000 --eval-freq 3000
    python -m baselines.rl_zoo --algo revde --env ModBot-Gecko-v0 -optimize --n-trials 20
    python -m baselines.rl_zoo enjoy --algo revde --env ModBot-Gecko-v0 -f logs/
    python -m baselines.rl_zoo --algo paper_ppo --env ModBot-Snake-v0

``rl_zoo3.train`` with every one of its flags (``-n``, ``--eval-freq``, ``-f``,
``--env-kwargs``, ``--seed``, ``-optimize``, ...), or ``rl_zoo3.enjoy`` with every one
of its own after ``enjoy``, once :func:`register` has added ``revde``, ``cmaes`` and
``paper_ppo`` to RL Zoo's algorithms and a hyperparameter sampler of ``revde`` and
``cmaes`` to its samplers. Unless given, ``--gym-packages modbot_gym`` is added and, for
training, ``-conf`` with this package's hyperparameter file of the algorithm
(``baselines/hyperparams/<algo>.yml``, every ModBot robot in it). RL Zoo's evaluations
(``--eval-freq``, counted in environment steps), checkpoints, progress bar and optuna's
trials work with RevDE and CMA-ES, which call SB3's callbacks once per environment step.
``python -m baselines.enjoy --run logs/revde/ModBot-Gecko-v0_1`` replays such a run too.

RL Zoo's own command lines (``python -m rl_zoo3.train``, ``rl_zoo3.enjoy``) check
``--algo`` against their algorithms before they import any ``--gym-packages``, so
RevDE and CMA-ES go through this module; RL Zoo's own algorithms read the same files:
``python -m rl_zoo3.train --algo ppo --env ModBot-Spider-v0 --gym-packages modbot_gym
-conf baselines/hyperparams/ppo.yml``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from baselines import frameworks

__all__ = [
    "ALGORITHMS",
    "HYPERPARAMS",
    "SAMPLERS",
    "hyperparams_file",
    "main",
    "register",
    "sample_cmaes_params",
    "sample_revde_params",
]

#: The algorithms this project adds to RL Zoo, by RL Zoo's ``--algo`` name: those of
#: :data:`baselines.frameworks.ALGORITHMS`, PPO as ``paper_ppo`` beside RL Zoo's ``ppo``.
ALGORITHMS = {
    "paper_ppo" if name == "ppo" else name: algorithm
    for name, algorithm in frameworks.ALGORITHMS.items()
}
#: The folder of the RL Zoo hyperparameter files shipped with the package.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"


def sample_revde_params(
    trial: Any, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """RL Zoo's sampler of RevDE's search: mu, F and CR around the paper's 10, 0.5, 0.9.

    The arguments are those RL Zoo passes every sampler (``trial`` an optuna trial);
    the values sampled are RevDE's arguments themselves, so RL Zoo's converter of them
    is the identity.
    """
    return {
        "population_size": trial.suggest_int("population_size", 4, 40),
        "f": trial.suggest_float("f", 0.1, 1.0),
        "cr": trial.suggest_float("cr", 0.1, 1.0),
    }


def sample_cmaes_params(
    trial: Any, n_actions: int, n_envs: int, additional_args: dict[str, Any]
) -> dict[str, Any]:
    """RL Zoo's sampler of CMA-ES's search: the population size and the initial step size
    (log-uniform around the CPG's 1 and the ANN's 0.58); see :func:`sample_revde_params`."""
    return {
        "popsize": trial.suggest_int("popsize", 4, 64, log=True),
        "sigma0": trial.suggest_float("sigma0", 0.05, 2.0, log=True),
    }


#: RL Zoo ``--algo`` name -> its hyperparameter sampler for ``-optimize``.
SAMPLERS = {"revde": sample_revde_params, "cmaes": sample_cmaes_params}


def _as_sampled(params: dict[str, Any]) -> dict[str, Any]:
    """RL Zoo's converter of a trial's values to arguments: they are the arguments."""
    return dict(params)


def register() -> None:
    """Add :data:`ALGORITHMS` to ``rl_zoo3``'s algorithms (its ``ALGOS``) and
    :data:`SAMPLERS` to its samplers (``HYPERPARAMS_SAMPLER``, with an identity converter
    in ``HYPERPARAMS_CONVERTER``), all in place."""
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
    from rl_zoo3.utils import ALGOS

    ALGOS.update(ALGORITHMS)
    HYPERPARAMS_SAMPLER.update(SAMPLERS)
    HYPERPARAMS_CONVERTER.update(dict.fromkeys(SAMPLERS, _as_sampled))


def hyperparams_file(algo: str) -> Path:
    """This package's RL Zoo hyperparameter file of ``algo`` (``ppo.yml`` for RL Zoo's PPO)."""
    return HYPERPARAMS / f"{algo}.yml"


def _train_args(args: list[str]) -> list[str]:
    """``args`` with this package's hyperparameter file of ``--algo`` as ``-conf``."""
    if "-conf" not in args and "--conf-file" not in args and "--algo" in args:
        algo = args[args.index("--algo") + 1] if args.index("--algo") + 1 < len(args) else ""
        if hyperparams_file(algo).is_file():
            return [*args, "-conf", str(hyperparams_file(algo))]
    return args


def main(argv: list[str] | None = None) -> None:
    """``rl_zoo3.train`` on ``argv`` (``rl_zoo3.enjoy`` on the rest where the first is
    ``enjoy``) with this project's algorithms, samplers and files."""
    args = list(sys.argv[1:] if argv is None else argv)
    command = args.pop(0) if args[:1] in (["train"], ["enjoy"]) else "train"
    register()
    if "--gym-packages" not in args:
        args += ["--gym-packages", "modbot_gym"]
    if command == "enjoy":
        from rl_zoo3.enjoy import enjoy as run
    else:
        from rl_zoo3.train import train as run

        args = _train_args(args)
    sys.argv = [f"rl_zoo3.{command}", *args]
    run()


if __name__ == "__main__":
    main()
