"""The frameworks: which algorithm trains which policy, under which name, label and colour.

A framework is a controller and its learner: ``cpg-revde`` is the CPG policy trained by
RevDE. Every pair of ``--algo`` and ``--policy`` that ``baselines.train`` accepts is one of
them, and ``baselines.train``, ``baselines.enjoy``, ``baselines.rl_zoo``, the study (its
runs, report and figures) and ``baselines.plot`` read them here.

=============  ==========  ============  ============  ============  ======================
framework      ``--algo``  ``--policy``  label         colour        policy alias
=============  ==========  ============  ============  ============  ======================
``cpg-revde``  revde       cpg           CPG+RevDE     tab:green     ``CpgPolicy``
``ann-revde``  revde       ann           ANN+RevDE     tab:purple    ``AnnPolicy``
``drl-ppo``    ppo         drl           DRL+PPO       tab:blue      ``DrlPolicy``
``cpg-cmaes``  cmaes       cpg           CPG+CMA-ES    tab:olive     ``CpgPolicy``
``ann-cmaes``  cmaes       ann           ANN+CMA-ES    tab:pink      ``AnnPolicy``
``mlp-revde``  revde       mlp           MLP+RevDE     tab:brown     ``MlpPolicy``
``mlp-cmaes``  cmaes       mlp           MLP+CMA-ES    tab:cyan      ``MlpPolicy``
=============  ==========  ============  ============  ============  ======================

The first three are the paper's (:data:`DEFAULT_FRAMEWORKS`). An algorithm's first
framework names its default policy. Under ``--physics as-run`` each policy gets the set-up
of its own runs in the paper's code (:func:`as_run`): the CPG its model ``as-run-cpg``
and the CPG as that code ran it. The policy alias is the name the algorithm's class
knows the policy by (SB3's ``policy_aliases``): ``RevDE("CpgPolicy", env)``.

The names are read without importing a learner: :data:`ALGORITHMS`, the classes, imports
torch and Stable-Baselines3 when first asked for (a command's ``--help`` needs neither).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm

__all__ = [  # noqa: F822  (ALGORITHMS: made by __getattr__ when first asked for)
    "ALGORITHMS",
    "ALGORITHM_NAMES",
    "DEFAULT_FRAMEWORKS",
    "FRAMEWORKS",
    "POLICIES",
    "VALID_POLICIES",
    "Framework",
    "algorithm",
    "as_run",
    "find",
    "label",
]

#: ``--algo`` name -> the module and name of the algorithm's class.
_CLASSES = {
    "revde": ("baselines.revde", "RevDE"),
    "cmaes": ("baselines.cmaes", "CMAES"),
    "ppo": ("baselines.ppo", "PaperPPO"),
}
#: The ``--algo`` names.
ALGORITHM_NAMES: tuple[str, ...] = tuple(_CLASSES)


def algorithm(name: str) -> type[BaseAlgorithm]:
    """The class of the algorithm ``--algo name`` (imported now: torch and SB3 with it)."""
    module, attribute = _CLASSES[name]
    return getattr(importlib.import_module(module), attribute)


def __getattr__(name: str) -> Any:
    # ALGORITHMS: ``--algo`` name -> the algorithm's class, made when first asked for.
    if name == "ALGORITHMS":
        found = {algo: algorithm(algo) for algo in ALGORITHM_NAMES}
        globals()["ALGORITHMS"] = found
        return found
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: ``--policy`` name -> the policy alias of the algorithms' ``policy_aliases``.
POLICIES: dict[str, str] = {
    "cpg": "CpgPolicy",
    "ann": "AnnPolicy",
    "mlp": "MlpPolicy",
    "drl": "DrlPolicy",
}


@dataclass(frozen=True)
class Framework:
    """A controller and its learner: ``cpg-revde`` is the CPG policy trained by RevDE.

    Attributes:
        name: the study's name of it.
        algo: its ``--algo``, a key of :data:`ALGORITHMS`.
        policy: its ``--policy``, a key of :data:`POLICIES`.
        label: its name in figures and tables.
        colour: its matplotlib colour in figures.
    """

    name: str
    algo: str
    policy: str
    label: str
    colour: str


FRAMEWORKS: dict[str, Framework] = {
    f.name: f
    for f in (
        Framework("cpg-revde", "revde", "cpg", "CPG+RevDE", "tab:green"),
        Framework("ann-revde", "revde", "ann", "ANN+RevDE", "tab:purple"),
        Framework("drl-ppo", "ppo", "drl", "DRL+PPO", "tab:blue"),
        Framework("cpg-cmaes", "cmaes", "cpg", "CPG+CMA-ES", "tab:olive"),
        Framework("ann-cmaes", "cmaes", "ann", "ANN+CMA-ES", "tab:pink"),
        Framework("mlp-revde", "revde", "mlp", "MLP+RevDE", "tab:brown"),
        Framework("mlp-cmaes", "cmaes", "mlp", "MLP+CMA-ES", "tab:cyan"),
    )
}
#: The paper's three frameworks.
DEFAULT_FRAMEWORKS: tuple[str, ...] = ("cpg-revde", "ann-revde", "drl-ppo")
#: The policies each algorithm trains, its default first: those of its frameworks.
VALID_POLICIES: dict[str, tuple[str, ...]] = {
    algo: tuple(f.policy for f in FRAMEWORKS.values() if f.algo == algo) for algo in ALGORITHM_NAMES
}


def find(algo: str, policy: str) -> Framework:
    """The framework in which ``algo`` trains ``policy``.

    Raises:
        ValueError: no framework has them; the message names them and the choices.
    """
    for framework in FRAMEWORKS.values():
        if (framework.algo, framework.policy) == (algo, policy):
            return framework
    if algo not in VALID_POLICIES:
        raise ValueError(f"unknown algo {algo!r}; choose one of {', '.join(ALGORITHM_NAMES)}")
    choices = ", ".join(VALID_POLICIES[algo])
    raise ValueError(f"algo {algo!r} cannot train policy {policy!r}; choose one of {choices}")


def label(name: str) -> str:
    """A framework's name as figures and tables show it (``"cpg-revde"``: ``"CPG+RevDE"``)."""
    return FRAMEWORKS[name].label


def as_run(policy: str, physics: str, params: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """The physics preset and hyperparameters a ``policy``'s runs get under ``physics``.

    Under ``"as-run"`` (the paper's runs as its code ran them) the CPG's runs had a model
    and a controller of their own: a damping of 1 on every joint (``"as-run-cpg"``) and
    the CPG of :data:`baselines.controllers.cpg.AS_RUN`, whose settings ``policy_kwargs``
    in ``params`` may still override. Every other policy and preset is left as it is.
    """
    if physics != "as-run" or policy != "cpg":
        return physics, params
    from baselines.controllers.cpg import AS_RUN as AS_RUN_CPG

    policy_kwargs = {**AS_RUN_CPG, **params.get("policy_kwargs", {})}
    return "as-run-cpg", {**params, "policy_kwargs": policy_kwargs}
