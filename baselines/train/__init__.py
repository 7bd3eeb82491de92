"""Train one of the paper's frameworks on one robot, with a run folder and TensorBoard.

    python -m baselines.train --algo revde --policy cpg              # CPG + RevDE, spider
    python -m baselines.train --algo revde --policy ann --robot gecko
    python -m baselines.train --algo ppo --robot snake --video       # DRL + PPO
    python -m baselines.train --algo cmaes --policy cpg --body "C[F:H0-B0,Bk:H0-B0]"
    python -m baselines.train --algo revde --policy cpg -params population_size:20 f:0.7
    python -m baselines.train --algo revde --env-kwargs torque_limit:0.948013269

The budget is exactly ``--evaluations`` 30 s episodes (the paper's 1000; a diverged one
counts as one): RevDE runs 34 generations, PPO 100 updates of 10 episodes (a budget
that is not a whole number of PPO updates is refused). ``-params`` and ``--env-kwargs``
take RL Zoo's ``key:value`` syntax. Before it starts, the run prints its estimated wall
time; Ctrl-C (or SIGTERM) saves the best so far and marks ``config.json`` incomplete.
Each run writes
``<log-dir>/<algo>_<policy>/<Name>_<N>/`` (the robot's name, ``Body-<hash>`` for a
custom body, or ``--name``):

=====================  =====================================================
file                   what it holds
=====================  =====================================================
``config.json``        the command line, every resolved hyperparameter and
                       environment argument, and what ran (``ran``)
``model.zip``          the final model, loadable by the algorithm's ``load``
``best_params.npy``    the best parameter vector found
``checkpoints/``       ``evaluation_<n>.npy``: the controller learned by evaluation n,
                       for n of 100, 200, 600, 1000 within the budget and the budget
                       (RevDE, CMA-ES: the best so far; PPO: its policy after that
                       update), each written as it is reached
``population.npz``     RevDE, CMA-ES: the search's final population, ``params``
                       (k, P) and ``fitness`` (m; CMA-ES: its mean, fitness NaN)
``evaluations.csv``    every evaluation: index, timestep, fitness (m, cm/s),
                       each row on disk as the evaluation ends
``progress.csv``       the SB3 logger's table, one row per generation/update
``events.out.*``       TensorBoard: ``fitness/*``, ``fitness_by_evaluation/*``,
                       ``train/*`` (PPO), the HParams tab, the best gait (--video)
``best_gait.gif``      with ``--video``: the best controller's episode
=====================  =====================================================

``python -m baselines.enjoy --run <folder>`` replays the best controller. Every file but
SB3's logger's is written whole or not at all (a file beside, renamed over it) and never
through a link (:mod:`modbot_gym.files`); the run folder itself is new, made by
``mkdir``, so nothing can be planted in it beforehand.

The package, one job per module: :mod:`~baselines.train.config` (:class:`TrainConfig`,
the run as objects, checked once; saved as plain JSON), :mod:`~baselines.train.params`
(RL Zoo's ``key:value`` syntax, read without evaluating anything, and the
hyperparameters' checks), :mod:`~baselines.train.args` (:class:`TrainArgs`, the command
line), :mod:`~baselines.train.run_folder` (the run folder's files),
:mod:`~baselines.train.model` (the model and its environments) and
:mod:`~baselines.train.loop` (:func:`train` and :func:`main`). Every name is also here.
"""

from baselines.train.args import TrainArgs, build_parser, make_config
from baselines.train.config import (
    ENV_FIELDS,
    LONGEST_EPISODE,
    MAX_EVALUATIONS,
    MODEL_FIELDS,
    RUN_NAME,
    TrainConfig,
    check_env_kwargs,
    physics_record,
    run_physics,
)
from baselines.train.loop import main, train
from baselines.train.model import (
    build_model,
    checked_model,
    deterministic_speed,
    duration,
    estimate_seconds,
    hyperparameters,
    make_env,
    policy_model,
    record_best,
    time_control_step,
)
from baselines.train.params import (
    DICT_PARAMS,
    PARAM_CHECKS,
    PPO_ENV_PARAMS,
    SCHEDULE_KEYS,
    VEC_ENVS,
    check_params,
    check_ppo_budget,
    param_names,
    parse_params,
    parse_value,
    resolve_schedules,
)
from baselines.train.run_folder import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    POPULATION_FILE,
    checkpoint_path,
    new_run_dir,
    run_name,
    write_best_params,
    write_checkpoint,
    write_config,
    write_population,
)
from modbot_gym.cli import FieldError

__all__ = [
    "CHECKPOINT_DIR",
    "CONFIG_FILE",
    "DICT_PARAMS",
    "ENV_FIELDS",
    "LONGEST_EPISODE",
    "MAX_EVALUATIONS",
    "MODEL_FIELDS",
    "PARAM_CHECKS",
    "POPULATION_FILE",
    "PPO_ENV_PARAMS",
    "RUN_NAME",
    "SCHEDULE_KEYS",
    "VEC_ENVS",
    "FieldError",
    "TrainArgs",
    "TrainConfig",
    "build_model",
    "build_parser",
    "check_env_kwargs",
    "check_params",
    "check_ppo_budget",
    "checked_model",
    "checkpoint_path",
    "deterministic_speed",
    "duration",
    "estimate_seconds",
    "hyperparameters",
    "main",
    "make_config",
    "make_env",
    "new_run_dir",
    "param_names",
    "parse_params",
    "parse_value",
    "physics_record",
    "policy_model",
    "record_best",
    "resolve_schedules",
    "run_name",
    "run_physics",
    "time_control_step",
    "train",
    "write_best_params",
    "write_checkpoint",
    "write_config",
    "write_population",
]
