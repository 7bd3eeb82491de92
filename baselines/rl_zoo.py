"""RevDE, CMA-ES and the paper's PPO inside RL Zoo's experiment manager.

    python -m baselines.rl_zoo --algo revde --env ModBot-Spider-v0
    python -m baselines.rl_zoo --algo cmaes --env ModBot-Gecko-v0 -n 30000 --eval-freq 3000
    python -m baselines.rl_zoo --algo paper_ppo --env ModBot-Snake-v0

``rl_zoo3.train`` with every one of its flags (``-n``, ``--eval-freq``, ``-f``,
``--env-kwargs``, ``--seed``, ...), after :func:`register` has added ``revde``,
``cmaes`` and ``paper_ppo`` to RL Zoo's algorithms. Unless given, ``--gym-packages
modbot_gym`` and ``-conf`` with this package's hyperparameter file of the algorithm
(``baselines/hyperparams/<algo>.yml``, every ModBot robot in it) are added. RL Zoo's
evaluations (``--eval-freq``, counted in environment steps), checkpoints and progress
bar work with RevDE and CMA-ES, which call SB3's callbacks once per environment step.

RL Zoo's own algorithms read the same files: ``python -m rl_zoo3.train --algo ppo --env
ModBot-Spider-v0 --gym-packages modbot_gym -conf baselines/hyperparams/ppo.yml``.
"""

from __future__ import annotations

import sys
from pathlib import Path

from baselines import frameworks

__all__ = ["ALGORITHMS", "HYPERPARAMS", "hyperparams_file", "main", "register"]

#: The algorithms this project adds to RL Zoo, by RL Zoo's ``--algo`` name: those of
#: :data:`baselines.frameworks.ALGORITHMS`, PPO as ``paper_ppo`` beside RL Zoo's ``ppo``.
ALGORITHMS = {
    "paper_ppo" if name == "ppo" else name: algorithm
    for name, algorithm in frameworks.ALGORITHMS.items()
}
#: The folder of the RL Zoo hyperparameter files shipped with the package.
HYPERPARAMS = Path(__file__).resolve().parent / "hyperparams"


def register() -> None:
    """Add :data:`ALGORITHMS` to ``rl_zoo3``'s algorithms (its ``ALGOS``, in place)."""
    from rl_zoo3.utils import ALGOS

    ALGOS.update(ALGORITHMS)


def hyperparams_file(algo: str) -> Path:
    """This package's RL Zoo hyperparameter file of ``algo`` (``ppo.yml`` for RL Zoo's PPO)."""
    return HYPERPARAMS / f"{algo}.yml"


def main(argv: list[str] | None = None) -> None:
    """``rl_zoo3.train`` on ``argv`` with this project's algorithms and files."""
    from rl_zoo3.train import train

    args = list(sys.argv[1:] if argv is None else argv)
    register()
    if "--gym-packages" not in args:
        args += ["--gym-packages", "modbot_gym"]
    if "-conf" not in args and "--conf-file" not in args and "--algo" in args:
        algo = args[args.index("--algo") + 1]
        if hyperparams_file(algo).is_file():
            args += ["-conf", str(hyperparams_file(algo))]
    sys.argv = ["rl_zoo3.train", *args]
    train()


if __name__ == "__main__":
    main()
