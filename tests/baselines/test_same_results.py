"""Same seed, same results: short runs of every framework against recorded ones.

The fitness of every evaluation and the hyperparameters of config.json, as
``baselines.train`` wrote them (``evaluations.csv``, 9 significant digits) before the
frameworks, hyperparameters and best-so-far moved to one place each. A change that
alters any result for a seed fails here.
"""

import csv
import json

import pytest

from baselines import train

TINY = ["--physics", "fast", "--max-episode-steps", "8", "--seed", "3"]

# fmt: off
#: framework -> (its command line, the fitness of each evaluation, m, its hyperparameters)
RECORDED = {
    "revde-cpg": (
        ["--algo", "revde", "--policy", "cpg", "--evaluations", "20"],
        [0.111726752, 0.0668825549, 0.0820151887, 0.0492976231, 0.146449747, 0.143561242,
         0.00991151131, 0.10716204, 0.0310012993, 0.0970228171, 0.0681049821, 0.04668383,
         0.0575236847, 0.0777515908, 0.0512437049, 0.0746218133, 0.0883297659, 0.0452840764,
         0.0522092933, 0.0664041961],
        {"population_size": 10, "f": 0.5, "cr": 0.9, "n_eval_episodes": 1, "n_envs": 1,
         "num_params": 18},
    ),
    "revde-ann": (
        ["--algo", "revde", "--policy", "ann", "--evaluations", "20"],
        [0.02127477, 0.236402675, 0.304891716, 0.263154295, 0.155442975, 0.34036821,
         0.049557501, 0.123974083, 0.218526738, 0.0498493029, 0.0807781789, 0.135070065,
         0.0519438649, 0.201016506, 0.0888461012, 0.137165439, 0.112045662, 0.19818083,
         0.228907504, 0.0393928313],
        {"population_size": 10, "f": 0.5, "cr": 0.9, "n_eval_episodes": 1, "n_envs": 1,
         "num_params": 3304},
    ),
    "revde-mlp": (
        ["--algo", "revde", "--policy", "mlp", "--evaluations", "10"],
        [0.104379596, 0.131563351, 0.0833608894, 0.150809342, 0.118553435, 0.186231143,
         0.074671233, 0.142912902, 0.156696035, 0.308963533],
        {"population_size": 10, "f": 0.5, "cr": 0.9, "n_eval_episodes": 1, "n_envs": 1,
         "num_params": 600},
    ),
    "cmaes-cpg": (
        ["--algo", "cmaes", "--policy", "cpg", "--evaluations", "12"],
        [0.122989383, 0.0285364094, 0.0452899427, 0.115963682, 0.0483602554, 0.00873975716,
         0.0114559068, 0.106000344, 0.0932295039, 0.022357605, 0.102961071, 0.0170525466],
        {"popsize": 12, "sigma0": None, "n_eval_episodes": 1, "n_envs": 1, "num_params": 18},
    ),
    "cmaes-ann": (
        ["--algo", "cmaes", "--policy", "ann", "--evaluations", "12",
         "-params", "popsize:6", "sigma0:0.3"],
        [0.0358013806, 0.21949571, 0.053488462, 0.0998179004, 0.220426609, 0.155939211,
         0.189469124, 0.312735984, 0.143121194, 0.0556433587, 0.0214419961, 0.0980861075],
        {"popsize": 6, "sigma0": 0.3, "n_eval_episodes": 1, "n_envs": 1, "num_params": 3304},
    ),
    "ppo-drl": (
        ["--algo", "ppo", "--evaluations", "4", "-params", "n_envs:2"],
        [0.155615032, 0.166903425, 0.266532453, 0.0724591188],
        {"n_steps": 8, "batch_size": 8, "n_epochs": 4, "gamma": 0.99, "gae_lambda": 0.95,
         "ent_coef": 0.01, "vf_coef": 0.5, "max_grad_norm": 0.5, "n_envs": 2, "clip_range": 0.2,
         "learning_rate": 0.01, "learning_rate_actor": 0.01, "learning_rate_critic": 0.0005,
         "num_params": 6385},
    ),
}
# fmt: on


@pytest.mark.parametrize("name", RECORDED)
def test_a_seed_gives_the_recorded_fitness_and_hyperparameters(tmp_path, name):
    argv, fitness, hyperparameters = RECORDED[name]
    run = train.main([*argv, *TINY, "--log-dir", str(tmp_path)])
    with open(run / "evaluations.csv") as f:
        written = [float(row["fitness_m"]) for row in csv.DictReader(f)]
    assert written == pytest.approx(fitness, rel=1e-6, abs=1e-12)
    config = json.loads((run / "config.json").read_text())
    assert list(config["hyperparameters"].items()) == list(hyperparameters.items())
