"""baselines.evaluate: each draw is the environment's episode from its seeded start, the
score is their mean with a t-interval, a diverged draw scores 0, any SB3 model works."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from scipy import stats
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from baselines import CMAES, RevDE, evaluate, train
from baselines.scoring import NOISE_RAD, start_offsets
from modbot_gym import SUITE_SPECS, ModBotEnv, speed_cm_s

STEPS = 5
SECONDS = STEPS * 0.2


def spider(**kwargs):
    return gym.make("ModBot-Spider-v0", physics="fast", max_episode_steps=STEPS, **kwargs)


@pytest.fixture(scope="module")
def cpg():
    return RevDE("CpgPolicy", spider(), seed=0, nthread=1).learn(STEPS * 20)


@pytest.fixture(scope="module")
def mlp_ppo():
    """Plain SB3 PPO on a ModBot environment, trained a little."""
    return PPO("MlpPolicy", spider(), n_steps=16, batch_size=16, n_epochs=1, seed=0).learn(32)


class PredictOnly:
    """A model that shows only ``predict``: it runs the path of every other SB3 model."""

    def __init__(self, model):
        self.model = model

    def predict(self, *args, **kwargs):
        return self.model.predict(*args, **kwargs)


def single_episode(model, k: int, noise: float, seed: int) -> float:
    """Draw k as one ModBotEnv plays it: its own reset noise, from the generator of the
    draws advanced past the first k rows; the speed, cm/s."""
    env = ModBotEnv(SUITE_SPECS["spider"], physics="fast", reset_noise_scale=noise)
    rng = np.random.default_rng(seed)
    rng.uniform(-noise, noise, size=(k, env.num_hinges))
    env.np_random = rng
    obs, _ = env.reset()
    for _ in range(STEPS):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, _, info = env.step(action)
        assert not terminated
    env.close()
    return speed_cm_s(info["distance_from_origin"], SECONDS)


def test_each_draw_is_the_environments_episode_from_its_seeded_start(mlp_ppo):
    score = evaluate(mlp_ppo, spider(), draws=3, seed=7, nthread=1)
    for k in range(3):
        assert score.speeds[k] == pytest.approx(single_episode(mlp_ppo, k, NOISE_RAD, 7), rel=1e-6)
    assert len(set(score.speeds.tolist())) == 3  # three starts, three episodes


def test_twenty_draws_their_mean_and_the_t_interval(cpg):
    score = evaluate(cpg, spider(), nthread=1)
    assert score.draws == len(score.speeds) == len(score.diverged) == 20
    assert score.mean == pytest.approx(score.speeds.mean())
    low, high = stats.t.interval(0.95, 19, loc=score.speeds.mean(), scale=stats.sem(score.speeds))
    assert (score.low, score.high) == pytest.approx((low, high))
    assert score.low < score.mean < score.high
    assert (score.noise, score.seed, score.num_diverged) == (NOISE_RAD, 0, 0)
    assert "[" in str(score) and "20 starts ±0.01 rad" in str(score)


def test_the_same_seed_gives_the_same_score_and_another_seed_another(cpg):
    first = evaluate(cpg, spider(), draws=4, seed=3, nthread=1)
    again = evaluate(cpg, spider(), draws=4, seed=3, nthread=1)
    other = evaluate(cpg, spider(), draws=4, seed=4, nthread=1)
    np.testing.assert_array_equal(first.speeds, again.speeds)
    assert not np.array_equal(first.speeds, other.speeds)
    more = evaluate(cpg, spider(), draws=6, seed=3, nthread=1)
    np.testing.assert_array_equal(more.speeds[:4], first.speeds)  # more draws extend


def test_the_noise_sets_how_far_the_starts_are_perturbed(cpg):
    offsets = start_offsets(1000, 8, noise=0.01, seed=0)
    assert offsets.shape == (1000, 8) and np.abs(offsets).max() <= 0.01
    assert np.abs(offsets).max() > 0.0099  # uniform over the whole interval
    still = evaluate(cpg, spider(), draws=3, noise=0.0, nthread=1)
    assert np.ptp(still.speeds) == 0  # unperturbed: three times the same episode
    assert np.ptp(evaluate(cpg, spider(), draws=3, nthread=1).speeds) > 0


def test_the_cpg_runs_its_batched_targets_which_are_its_predict(cpg):
    batched = evaluate(cpg, spider(), draws=3, nthread=1)
    predicted = evaluate(PredictOnly(cpg), spider(), draws=3, nthread=1)
    np.testing.assert_array_equal(batched.speeds, predicted.speeds)


def test_a_cma_es_ann_and_the_papers_ppo_are_scored():
    ann = CMAES("AnnPolicy", spider(), seed=0, nthread=1).learn(STEPS * 8)
    batched = evaluate(ann, spider(), draws=2, nthread=1)
    predicted = evaluate(PredictOnly(ann), spider(), draws=2, nthread=1)
    np.testing.assert_allclose(batched.speeds, predicted.speeds, rtol=1e-9)
    config = train.TrainArgs(
        algo="ppo", physics="fast", max_episode_steps=STEPS, evaluations=2,
        params=train.parse_params(["n_envs:2", "vec_env:dummy"]),
    ).config()  # fmt: skip
    drl = train.build_model(config)
    score = evaluate(drl, train.make_env(config), draws=2, nthread=1)
    assert np.isfinite(score.speeds).all() and score.speeds.min() > 0


def test_a_stochastic_policy_is_sampled_seeded_and_leaves_torchs_generator_alone(mlp_ppo):
    torch.manual_seed(123)
    expected_next = torch.rand(1)
    torch.manual_seed(123)
    sampled = evaluate(mlp_ppo, spider(), draws=3, deterministic=False, seed=5, nthread=1)
    assert torch.rand(1) == expected_next
    again = evaluate(mlp_ppo, spider(), draws=3, deterministic=False, seed=5, nthread=1)
    mean_action = evaluate(mlp_ppo, spider(), draws=3, deterministic=True, seed=5, nthread=1)
    np.testing.assert_array_equal(sampled.speeds, again.speeds)
    assert not np.allclose(sampled.speeds, mean_action.speeds)  # std 1 rad: other actions


def test_a_diverged_draw_scores_0(cpg):
    # a stiff servo under explicit Euler at 10 ms blows up within a step or two
    env = gym.make("ModBot-Spider-v0", physics="paper", timestep=0.01, integrator="euler",
                   kp=1e6, max_episode_steps=STEPS)  # fmt: skip
    score = evaluate(cpg, env, draws=3, nthread=1)
    assert score.num_diverged == 3 and score.diverged.all()
    np.testing.assert_array_equal(score.speeds, 0.0)
    assert score.mean == score.low == score.high == 0.0


def test_an_environment_id_and_its_time_limit(cpg):
    by_id = evaluate(cpg, "ModBot-Spider-v0", draws=2, episode_steps=STEPS, nthread=1)
    made = evaluate(cpg, gym.make("ModBot-Spider-v0", max_episode_steps=STEPS), draws=2, nthread=1)
    np.testing.assert_array_equal(by_id.speeds, made.speeds)


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (lambda m: evaluate(m, spider(), draws=1), ValueError, "draws must be an integer >= 2"),
        (lambda m: evaluate(m, spider(), draws=2.5), ValueError, "draws must be an integer"),
        (lambda m: evaluate(m, spider(), noise=-0.1), ValueError, "noise must be a finite"),
        (lambda m: evaluate(m, spider(), seed=-1), ValueError, "seed must be an integer >= 0"),
        (lambda m: evaluate(m, spider(), episode_steps=0), ValueError, "episode_steps must be"),
        (lambda m: evaluate(m, gym.make("Pendulum-v1")), TypeError, "env must be a ModBot"),
        (lambda m: evaluate(m, DummyVecEnv([spider])), TypeError, "not DummyVecEnv"),
        (lambda m: evaluate(object(), spider()), TypeError, "model must be an SB3 model"),
        (
            lambda m: evaluate(m, gym.make("ModBot-Gecko-v0")),
            ValueError,
            "model's observation_space has shape (28,), the body's (22,)",
        ),
        (  # the snake has the spider's 8 hinges, but not its CPG's couplings
            lambda m: evaluate(m, gym.make("ModBot-Snake-v0")),
            ValueError,
            f"model's controller is of the body {SUITE_SPECS['spider']}, the env's is C[L:",
        ),
    ],
)
def test_bad_arguments_are_refused_naming_them(cpg, call, error, message):
    with pytest.raises(error) as caught:
        call(cpg)
    assert message in str(caught.value)
