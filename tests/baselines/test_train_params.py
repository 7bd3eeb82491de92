"""``-params``' RL Zoo syntax reads what the shipped RL Zoo files say, and nothing runs."""

import pytest
import yaml

from baselines import rl_zoo, train

#: Each shipped file's algorithm and policy under ``baselines.train``.
FILES = {"revde": ("revde", "cpg"), "cmaes": ("cmaes", "cpg"), "paper_ppo": ("ppo", "drl")}


def paper(name):
    return yaml.safe_load(rl_zoo.hyperparams_file(name).read_text())["paper"]


@pytest.mark.parametrize("name", [*FILES, "ppo"])
def test_every_value_of_the_rl_zoo_files_reads_as_rl_zoo_reads_it(name):
    for key, value in paper(name).items():
        text = value if isinstance(value, str) else repr(value)
        parsed = train.parse_params([f"{key}:{text}"])[key]
        if key == "policy_kwargs" and "nn." not in value:
            assert parsed == eval(value, {"dict": dict})  # RL Zoo's own reading
        else:  # a number, a name, a schedule, or Python that needs torch (kept as written)
            assert parsed == value


@pytest.mark.parametrize("name", FILES)
def test_the_rl_zoo_files_hyperparameters_are_ones_baselines_train_takes(name):
    algo, policy = FILES[name]
    params = {k: v for k, v in paper(name).items() if k not in ("n_timesteps", "policy")}
    params = train.parse_params([f"{k}:{v}" for k, v in params.items()])
    train.check_params(params, algo, policy)
    config = train.TrainArgs(algo=algo, policy=policy, params=params).config()
    assert config.params == params
