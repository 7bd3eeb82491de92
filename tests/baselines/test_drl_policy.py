"""The DRL policy (baselines.policies.drl) and PPO as the paper ran it (baselines.ppo)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
import torch
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnvWrapper

import modbot_gym
from baselines import ModBotVecEnv
from baselines.controllers import AnnNetwork
from baselines.policies.drl import DrlPolicy
from baselines.ppo import (
    PAPER_N_ENVS,
    PAPER_PPO_KWARGS,
    PAPER_TOTAL_TIMESTEPS,
    PaperPPO,
    make_paper_ppo,
    make_vec_env_for,
)
from modbot_gym.body import Body

SUITE = {name: Body.parse(spec) for name, spec in modbot_gym.load_suite().items()}
SPIDER_HINGES = 8
FAST = {"physics": "fast"}


def drl_policy(num_hinges: int = SPIDER_HINGES, **kwargs) -> DrlPolicy:
    """A DrlPolicy on the spaces of a ModBot env with ``num_hinges`` hinges, no env needed."""
    obs = spaces.Box(-np.pi, np.pi, (3 * num_hinges + 4,), np.float64)
    act = spaces.Box(-1.0, 1.0, (num_hinges,), np.float32)
    return DrlPolicy(obs, act, lambda _: 1e-3, **kwargs)


def spider_env(n_envs: int = 2, seed: int = 0):
    return make_vec_env_for(
        "spider", n_envs=n_envs, seed=seed, vec_env_cls=DummyVecEnv, env_kwargs=FAST
    )


def random_obs(n: int, num_hinges: int = SPIDER_HINGES, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    angles = rng.uniform(-1.0, 1.0, (n, 3 * num_hinges))
    quat = rng.normal(size=(n, 4))
    return np.concatenate([angles, quat / np.linalg.norm(quat, axis=1, keepdims=True)], axis=1)


# --- the policy's structure -----------------------------------------------------------------


def test_spider_encoders_have_the_paper_shapes():
    policy = drl_policy()
    for encoder in (policy.mlp_extractor.actor_encoder, policy.mlp_extractor.critic_encoder):
        assert encoder.hinge_encoder.weight.shape == (32, 3 * SPIDER_HINGES)
        assert encoder.orientation_encoder.weight.shape == (32, 4)
        assert encoder.hidden.weight.shape == (32, 64)
    assert policy.action_net.weight.shape == (SPIDER_HINGES, 32)
    assert policy.value_net.weight.shape == (1, 32)
    assert policy.log_std.shape == (SPIDER_HINGES,)


def test_encoder_widths_are_constructor_arguments():
    policy = drl_policy(hinge_width=16, orientation_width=8, hidden_width=12)
    encoder = policy.mlp_extractor.critic_encoder
    assert encoder.hinge_encoder.weight.shape == (16, 24)
    assert encoder.orientation_encoder.weight.shape == (8, 4)
    assert encoder.hidden.weight.shape == (12, 24)
    assert policy.action_net.weight.shape == (SPIDER_HINGES, 12)
    assert policy.value_net.weight.shape == (1, 12)


@pytest.mark.parametrize("name", sorted(SUITE))
def test_parameter_count_is_226_n_plus_4577(name):
    n = SUITE[name].num_hinges
    policy = drl_policy(n)
    assert sum(p.numel() for p in policy.parameters()) == 226 * n + 4577


def test_actor_and_critic_share_no_tensor_and_cover_every_parameter():
    policy = drl_policy()
    groups = policy.parameter_groups()
    actor = {p.data_ptr() for p in groups["actor"]}
    critic = {p.data_ptr() for p in groups["critic"]}
    assert not actor & critic
    assert actor | critic == {p.data_ptr() for p in policy.parameters()}
    assert sum(p.numel() for p in groups["critic"]) == 96 * SPIDER_HINGES + 2272 + 33


def test_the_value_loss_reaches_only_the_critic_and_the_action_loss_only_the_actor():
    policy = drl_policy()
    obs = torch.as_tensor(random_obs(5), dtype=torch.float32)
    actions = torch.zeros(5, SPIDER_HINGES)
    values, log_prob, _ = policy.evaluate_actions(obs, actions)
    groups = policy.parameter_groups()

    values.sum().backward(retain_graph=True)
    assert all(p.grad is None for p in groups["actor"])
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in groups["critic"])
    policy.zero_grad(set_to_none=True)

    log_prob.sum().backward()
    assert all(p.grad is None for p in groups["critic"])
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in groups["actor"])


def test_log_std_starts_at_zero_and_does_not_depend_on_the_state():
    policy = drl_policy()
    assert torch.equal(policy.log_std.detach(), torch.zeros(SPIDER_HINGES))
    obs = torch.as_tensor(random_obs(2), dtype=torch.float32)
    with torch.no_grad():
        policy.log_std.add_(torch.linspace(-1.0, 1.0, SPIDER_HINGES))
        std = policy.get_distribution(obs).distribution.stddev
    torch.testing.assert_close(std[0], std[1])
    torch.testing.assert_close(std[0], torch.exp(torch.linspace(-1.0, 1.0, SPIDER_HINGES)))


def test_the_deterministic_actor_is_the_ann_controller_with_the_same_weights():
    torch.manual_seed(0)
    policy = drl_policy(ortho_init=False)
    ann = AnnNetwork(SPIDER_HINGES, dtype=torch.float32)
    ann.encoder.load_state_dict(policy.mlp_extractor.actor_encoder.state_dict())
    ann.head.load_state_dict(policy.action_net.state_dict())
    obs = random_obs(64)
    with torch.no_grad():
        policy.action_net.weight.mul_(20.0)  # means beyond [-1, 1], so the clipping shows
        ann.head.weight.mul_(20.0)
        expected = ann(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    actions, _ = policy.predict(obs, deterministic=True)
    assert np.abs(expected).max() == 1.0
    np.testing.assert_allclose(actions, expected, atol=1e-6)


def test_the_policy_rejects_an_observation_that_is_not_3n_plus_4():
    obs = spaces.Box(-1.0, 1.0, (3 * SPIDER_HINGES,))
    act = spaces.Box(-1.0, 1.0, (SPIDER_HINGES,))
    with pytest.raises(ValueError, match="observation"):
        DrlPolicy(obs, act, lambda _: 1e-3)


# --- PPO ----------------------------------------------------------------------------------


def test_paper_kwargs_are_the_papers_ppo_settings():
    kwargs = PAPER_PPO_KWARGS
    assert kwargs["n_steps"] == 150
    assert kwargs["batch_size"] == 750
    assert kwargs["n_epochs"] == 4
    assert (kwargs["gamma"], kwargs["gae_lambda"]) == (0.99, 0.95)
    assert (kwargs["clip_range"], kwargs["ent_coef"], kwargs["vf_coef"]) == (0.2, 0.01, 0.5)
    assert kwargs["max_grad_norm"] == 0.5
    schedule, scales = kwargs["learning_rate"], kwargs["policy_kwargs"]
    for progress in (1.0, 0.5, 0.25, 0.0):
        assert schedule(progress) * scales["actor_lr_scale"] == pytest.approx(1e-2 * progress)
        assert schedule(progress) * scales["critic_lr_scale"] == pytest.approx(5e-4 * progress)
    # One rollout is one 30 s episode of each env, two minibatches; 1000 evaluations.
    assert PAPER_N_ENVS * kwargs["n_steps"] == 2 * kwargs["batch_size"]
    assert PAPER_TOTAL_TIMESTEPS == 1000 * 150 == 100 * PAPER_N_ENVS * kwargs["n_steps"]


def test_paper_ppo_takes_the_drl_policy_by_its_alias():
    env = spider_env(n_envs=1)
    model = PaperPPO("DrlPolicy", env, seed=0)
    assert type(model.policy) is DrlPolicy
    assert [g["name"] for g in model.policy.optimizer.param_groups] == ["actor", "critic"]


class _RecordGroupRates(BaseCallback):
    """The optimizer's group learning rates at each rollout start, i.e. after each update."""

    def __init__(self):
        super().__init__()
        self.rates: list[tuple[float, float]] = []

    def _on_rollout_start(self) -> None:
        groups = self.model.policy.optimizer.param_groups
        self.rates.append((groups[0]["lr"], groups[1]["lr"]))

    def _on_step(self) -> bool:
        return True


def test_actor_and_critic_rates_decay_linearly_from_1e_2_and_5e_4(tmp_path):
    env = spider_env()
    model = make_paper_ppo(env, seed=0, n_steps=30, batch_size=30, n_epochs=1)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    record = _RecordGroupRates()
    # 3 updates of 60 timesteps: after update k, progress remaining is 1 - k/3.
    model.learn(180, callback=record)

    assert record.rates[0] == pytest.approx((1e-2, 5e-4))
    expected = [(1e-2 * (1 - k / 3), 5e-4 * (1 - k / 3)) for k in (1, 2)]
    for rates, want in zip(record.rates[1:], expected):
        assert rates == pytest.approx(want)
    with open(tmp_path / "progress.csv") as f:
        logged = [row for row in csv.DictReader(f) if row.get("train/learning_rate_actor")]
    # SB3 dumps the logs before each update: the rows show updates 1 and 2.
    assert [float(row["train/learning_rate_actor"]) for row in logged] == pytest.approx(
        [a for a, _ in expected]
    )
    assert [float(row["train/learning_rate_critic"]) for row in logged] == pytest.approx(
        [c for _, c in expected]
    )


class _RecordActions(VecEnvWrapper):
    def __init__(self, venv):
        super().__init__(venv)
        self.actions: list[np.ndarray] = []

    def step_async(self, actions):
        self.actions.append(np.array(actions))
        self.venv.step_async(actions)

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        return self.venv.step_wait()


def test_sampled_actions_are_clipped_to_the_box_before_env_step():
    env = _RecordActions(spider_env())
    # A standard deviation of e^1 rad puts most samples outside [-1, 1].
    model = make_paper_ppo(
        env, seed=0, n_steps=20, batch_size=40, policy_kwargs={"log_std_init": 1.0}
    )
    model.learn(40)
    sent = np.concatenate(env.actions)
    sampled = model.rollout_buffer.actions
    assert np.abs(sampled).max() > 1.5
    assert np.abs(sent).max() == 1.0
    assert np.mean(np.abs(sent) == 1.0) > 0.3


def test_save_and_load_round_trip_keeps_predictions_and_group_rates(tmp_path):
    env = spider_env()
    model = make_paper_ppo(env, seed=0, n_steps=30, batch_size=60, n_epochs=2)
    model.learn(60)
    model.save(tmp_path / "ppo")

    loaded = PaperPPO.load(tmp_path / "ppo", env=spider_env())

    assert type(loaded) is PaperPPO and type(loaded.policy) is DrlPolicy
    obs = random_obs(16)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )

    def group_rates(m):
        return [(g["name"], g["lr_scale"], g["lr"]) for g in m.policy.optimizer.param_groups]

    assert group_rates(loaded) == group_rates(model)
    assert group_rates(loaded)[1][1] == pytest.approx(0.05)


def test_a_short_learn_collects_one_full_episode_per_env_and_update():
    env = spider_env(n_envs=2, seed=1)
    model = make_paper_ppo(env, seed=1, batch_size=150)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(600)

    assert model.num_timesteps == 600
    episodes = list(model.ep_info_buffer)
    assert [e["l"] for e in episodes] == [150] * 4
    assert all(np.isfinite(e["r"]) for e in episodes)
    changed = [not torch.equal(a, b) for a, b in zip(before, model.policy.parameters())]
    assert all(changed)


def test_make_vec_env_for_builds_a_suite_robot_a_body_spec_and_subprocess_envs():
    spec = modbot_gym.load_suite()["gecko"]
    for source in ("gecko", "ModBot-Gecko-v0", spec, SUITE["gecko"]):
        env = make_vec_env_for(source, n_envs=1, seed=0, env_kwargs=FAST)
        assert isinstance(env, ModBotVecEnv)  # the default: one MuJoCo batch
        assert env.observation_space.shape == (3 * 6 + 4,)
        env.close()
    # Worker processes must be able to make the env: the id carries "modbot_gym:".
    env = make_vec_env_for("spider", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv, env_kwargs=FAST)
    assert isinstance(env, SubprocVecEnv)
    try:
        obs = env.reset()
        assert obs.shape == (2, 3 * SPIDER_HINGES + 4)
        env.step(np.zeros((2, SPIDER_HINGES), dtype=np.float32))
    finally:
        env.close()
