"""The one registry of frameworks: what train accepts, what the study, report and plot show."""

import pytest

from baselines import train
from baselines.frameworks import (
    ALGORITHMS,
    DEFAULT_FRAMEWORKS,
    FRAMEWORKS,
    POLICIES,
    VALID_POLICIES,
    find,
)
from modbot_gym.cli import from_args

TINY = ["--physics", "fast", "--max-episode-steps", "8"]


def test_each_algorithm_trains_the_policies_it_did_its_default_first():
    assert VALID_POLICIES == {
        "revde": ("cpg", "ann", "mlp"),
        "cmaes": ("cpg", "ann", "mlp"),
        "ppo": ("drl",),
    }
    assert DEFAULT_FRAMEWORKS == ("cpg-revde", "ann-revde", "drl-ppo")
    assert set(DEFAULT_FRAMEWORKS) <= set(FRAMEWORKS)


def test_names_labels_and_colours_tell_the_frameworks_apart():
    for attribute in ("label", "colour"):
        values = [getattr(f, attribute) for f in FRAMEWORKS.values()]
        assert len(set(values)) == len(values), attribute
    pairs = {(f.algo, f.policy) for f in FRAMEWORKS.values()}
    assert len(pairs) == len(FRAMEWORKS)
    assert all(name == FRAMEWORKS[name].name for name in FRAMEWORKS)


@pytest.mark.parametrize("name", FRAMEWORKS)
def test_every_framework_builds_its_algorithm_with_its_policy(name):
    framework = FRAMEWORKS[name]
    algorithm = ALGORITHMS[framework.algo]
    policy_class = algorithm.policy_aliases[POLICIES[framework.policy]]  # SB3's aliases
    args = ["--algo", framework.algo, "--policy", framework.policy, *TINY]
    args += ["-params", "n_envs:2"] if framework.algo == "ppo" else []
    parser = train.build_parser()
    config = from_args(train.TrainArgs, parser.parse_args(args), parser).config()
    model = train.build_model(config)
    assert type(model) is algorithm and type(model.policy) is policy_class
    assert find(framework.algo, framework.policy) is framework


@pytest.mark.parametrize(
    ("algo", "policy", "message"),
    [
        ("ppo", "cpg", "algo 'ppo' cannot train policy 'cpg'; choose one of drl"),
        ("sac", "mlp", "unknown algo 'sac'; choose one of revde, cmaes, ppo"),
    ],
)
def test_an_unknown_pair_is_refused_with_the_choices(algo, policy, message):
    with pytest.raises(ValueError, match=message):
        find(algo, policy)
