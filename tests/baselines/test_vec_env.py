"""ModBotVecEnv: SB3's VecEnv over one MuJoCo batch, equal to DummyVecEnv over ModBotEnvs."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import torch
from gymnasium import make as make_env
from gymnasium.wrappers import TimeLimit
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

import modbot_gym
from baselines import ModBotVecEnv, make_vec_env
from modbot_gym.body import Body

BODY = "C[F:H0-B0,Bk:H0-B0]"
# Euler at 2 ms (100 MuJoCo steps per control step) and short episodes keep it cheap;
# the reset noise makes the seeds matter.
CHEAP = {"integrator": "euler", "timestep": 0.002, "reset_noise_scale": 0.05}
N_ENVS, DIVERGING_ENV, DIVERGING_STEP = 3, 2, 5


def sine(steps: int) -> np.ndarray:
    t = np.arange(steps)[:, None, None]
    phase = np.arange(N_ENVS)[None, :, None] + np.arange(2)[None, None, :]
    return (0.8 * np.sin(0.9 * t + phase)).astype(np.float32)


def test_transitions_equal_dummy_vec_env_through_divergence_and_autoreset():
    kwargs = {**CHEAP, "max_episode_steps": 4}
    ours = make_vec_env(BODY, N_ENVS, seed=3, env_kwargs=kwargs)
    dummy = make_vec_env(BODY, N_ENVS, seed=3, env_kwargs=kwargs, vec_env_cls=DummyVecEnv)
    assert isinstance(dummy, DummyVecEnv)
    assert isinstance(ours, ModBotVecEnv)
    assert ours.observation_space == dummy.observation_space
    assert ours.action_space == dummy.action_space
    np.testing.assert_array_equal(ours.reset(), dummy.reset())
    assert ours.reset_infos == dummy.reset_infos
    ended = 0
    for t, action in enumerate(sine(13)):
        if t == DIVERGING_STEP:  # a NaN velocity: the cheapest deterministic divergence
            ours.venv.core.qvel[DIVERGING_ENV, 0] = np.nan
            dummy.envs[DIVERGING_ENV].unwrapped.data.qvel[0] = np.nan
        obs_a, rew_a, done_a, infos_a = ours.step(action)
        obs_b, rew_b, done_b, infos_b = dummy.step(action)
        np.testing.assert_allclose(obs_a, obs_b, rtol=0, atol=1e-12)
        assert rew_a.dtype == rew_b.dtype == np.float32
        np.testing.assert_allclose(rew_a, rew_b, rtol=0, atol=1e-7)
        np.testing.assert_array_equal(done_a, done_b)
        for a, b in zip(infos_a, infos_b):
            assert set(a) == set(b)
            for key, value in b.items():
                if key == "episode":
                    assert a[key]["l"] == value["l"]
                    assert a[key]["r"] == pytest.approx(value["r"], abs=2e-6)
                elif key == "terminal_observation":
                    np.testing.assert_allclose(a[key], value, rtol=0, atol=1e-12)
                else:
                    assert type(a[key]) is type(value), key
                    assert a[key] == pytest.approx(value, abs=1e-12), key
        for a, b in zip(ours.reset_infos, dummy.reset_infos):
            assert a == pytest.approx(b, abs=1e-12)
        ended += int(done_a.sum())
        if t == DIVERGING_STEP:
            info = infos_a[DIVERGING_ENV]
            assert done_a[DIVERGING_ENV] and info["diverged"]
            assert not info["TimeLimit.truncated"] and info["episode"]["r"] == 0.0
    # 13 steps of 4-step episodes: three ends each (steps 3, 7, 11); the diverging env's
    # are steps 3, 5 (the divergence) and 9
    assert ended == 3 * N_ENVS


def test_ppo_with_mlp_policy_trains_on_it_deterministically():
    def run(seed: int):
        venv = make_vec_env(BODY, 2, seed=seed, env_kwargs={**CHEAP, "max_episode_steps": 8})
        model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, n_epochs=2, seed=seed)
        before = torch.nn.utils.parameters_to_vector(model.policy.parameters()).detach().clone()
        model.learn(32)
        after = torch.nn.utils.parameters_to_vector(model.policy.parameters()).detach()
        return model, before, after

    model, before, after = run(0)
    _, _, again = run(0)
    _, _, other = run(1)
    assert model.num_timesteps == 32
    assert [e["l"] for e in model.ep_info_buffer] == [8] * 4  # 2 envs x 2 rollouts
    assert not torch.equal(before, after)  # it learned something
    assert torch.equal(after, again)  # the same seed, the same run
    assert not torch.equal(after, other)


def test_make_vec_env_takes_ids_names_specs_and_bodies():
    spec = modbot_gym.load_suite()["gecko"]
    for source, kwargs in [
        ("gecko", {}),
        ("ModBot-Gecko-v0", {}),
        ("modbot_gym:ModBot-Gecko-v0", {}),
        (spec, {}),
        (Body.parse(spec), {}),
        ("ModBot-v0", {"body": spec}),
    ]:
        venv = make_vec_env(source, 2, seed=0, env_kwargs={"physics": "fast", **kwargs})
        assert venv.observation_space.shape == (3 * 6 + 4,)
        assert venv.venv.max_episode_steps == 150
        assert venv.reset().shape == (2, 22)
        venv.close()
    with pytest.raises(ValueError, match="ModBot environments only"):
        make_vec_env("Pendulum-v1", 2, vec_env_cls=ModBotVecEnv)
    with pytest.raises(ValueError, match="needs a body"):
        make_vec_env("ModBot-v0", 2)


def test_make_vec_env_is_sb3s_and_hands_per_env_wrappers_to_sb3(tmp_path):
    fast = {"physics": "fast"}
    venv = make_vec_env("gecko", 3, 0, env_kwargs=fast, vec_env_kwargs={"nthread": 1})
    assert isinstance(venv, ModBotVecEnv) and venv.num_envs == 3
    for kwargs in [
        {"monitor_dir": str(tmp_path / "monitor")},
        {"wrapper_class": TimeLimit, "wrapper_kwargs": {"max_episode_steps": 2}},
        {"monitor_kwargs": {"info_keywords": ("x_position",)}},
        {"vec_env_cls": DummyVecEnv},
    ]:
        venv = make_vec_env("gecko", 2, seed=0, env_kwargs={"physics": "fast"}, **kwargs)
        assert isinstance(venv, DummyVecEnv), kwargs
        assert venv.reset().shape == (2, 22)
    assert (tmp_path / "monitor" / "0.monitor.csv").is_file()
    assert isinstance(make_vec_env("Pendulum-v1", 2, seed=0), DummyVecEnv)
    assert isinstance(make_vec_env(lambda: Monitor(make_env("ModBot-Gecko-v0")), 1), DummyVecEnv)
    # SB3's parameters, in SB3's order
    ours = list(inspect.signature(make_vec_env).parameters)
    assert ours == list(inspect.signature(sb3_make_vec_env).parameters)


def test_attributes_methods_and_wrappers_where_they_make_sense():
    venv = make_vec_env(BODY, 2, seed=0, env_kwargs=CHEAP)
    assert venv.get_attr("control_period") == [0.2, 0.2]
    assert venv.get_attr("num_hinges", indices=[1]) == [2]
    assert venv.env_is_wrapped(Monitor) == [True, True]
    assert venv.env_is_wrapped(TimeLimit, indices=0) == [True]
    assert venv.env_is_wrapped(DummyVecEnv) == [False, False]
    venv.set_attr("reset_noise_scale", 0.0)
    np.testing.assert_array_equal(venv.reset()[:, :6], 0.0)  # no noise: every hinge at 0
    with pytest.raises(AttributeError, match="cannot set 'kp'"):
        venv.set_attr("kp", 1.0)
    with pytest.raises(ValueError, match="all its environments at once"):
        venv.set_attr("reset_noise_scale", 0.1, indices=[0])
    with pytest.raises(AttributeError, match="only render"):
        venv.env_method("reset")
    seeds = venv.seed(5)
    assert seeds == [5, 6]
    first = venv.reset()
    venv.seed(5)
    np.testing.assert_array_equal(venv.reset(), first)
