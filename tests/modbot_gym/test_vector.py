"""ModBotVectorEnv: Gymnasium's vector API over one MuJoCo batch, equal to separate envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import modbot_gym
from modbot_gym import SUITE, env_id
from modbot_gym.suites import register_suite
from modbot_gym.vector import ModBotVectorEnv

BODY = "C[F:H0-B0,Bk:H0-B0]"
# Euler at 2 ms: 100 MuJoCo steps per control step keep the tests cheap; the reset noise
# makes the seeds matter.
CHEAP = {"integrator": "euler", "timestep": 0.002, "reset_noise_scale": 0.05}
NUM_ENVS = 3
DIVERGING_ENV, DIVERGING_STEP = 1, 2


def actions(steps: int) -> np.ndarray:
    """(steps, NUM_ENVS, 2) sine targets, rad, different in every environment."""
    t = np.arange(steps)[:, None, None]
    phase = np.arange(NUM_ENVS)[None, :, None] + np.arange(2)[None, None, :]
    return (0.8 * np.sin(0.9 * t + phase)).astype(np.float32)


def blow_up(ours: ModBotVectorEnv, sync: SyncVectorEnv | None = None) -> None:
    """Make environment DIVERGING_ENV's next step diverge, in both vector envs alike.

    A NaN velocity is the cheapest deterministic divergence: MuJoCo warns, the NaN
    spreads through the state, and both the batch and the environment must notice.
    """
    ours.core.qvel[DIVERGING_ENV, 0] = np.nan
    if sync is not None:
        sync.envs[DIVERGING_ENV].unwrapped.data.qvel[0] = np.nan


def make_pair(mode: AutoresetMode, max_episode_steps: int = 4):
    kwargs = {"body": BODY, "max_episode_steps": max_episode_steps, **CHEAP}
    ours = gym.make_vec(
        "ModBot-v0",
        NUM_ENVS,
        vectorization_mode="vector_entry_point",
        autoreset_mode=mode,
        **kwargs,
    )
    sync = gym.make_vec(
        "ModBot-v0", NUM_ENVS, vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode}, **kwargs,
    )  # fmt: skip
    return ours, sync


def assert_infos_equal(ours: dict, sync: dict) -> None:
    assert set(ours) == set(sync)
    for key, value in sync.items():
        if key == "final_obs":
            for a, b in zip(ours[key], value):
                assert (a is None) == (b is None)
                if b is not None:
                    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        elif isinstance(value, dict):
            assert_infos_equal(ours[key], value)
        else:
            assert ours[key].dtype == value.dtype, key
            np.testing.assert_allclose(ours[key], value, rtol=0, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_same_actions_give_what_separate_envs_give_through_divergence_and_autoreset(mode):
    ours, sync = make_pair(mode)
    assert isinstance(ours, ModBotVectorEnv) and ours.metadata["autoreset_mode"] is mode
    assert ours.observation_space == sync.observation_space
    assert ours.action_space == sync.action_space
    obs_a, info_a = ours.reset(seed=7)
    obs_b, info_b = sync.reset(seed=7)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert_infos_equal(info_a, info_b)
    diverged = truncated = 0
    for t, action in enumerate(actions(11)):  # 4-step episodes: two autoresets per env
        if t == DIVERGING_STEP:
            blow_up(ours, sync)
        out_a, out_b = ours.step(action), sync.step(action)
        for a, b in zip(out_a[:4], out_b[:4]):
            assert a.dtype == b.dtype and a.shape == b.shape
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        assert_infos_equal(out_a[4], out_b[4])
        diverged += int(out_a[4]["diverged"].sum())
        truncated += int(out_a[3].sum())
        if mode is AutoresetMode.SAME_STEP and out_a[2].any():
            assert out_a[4]["final_info"]["diverged"][DIVERGING_ENV]
    assert diverged == (1 if mode is AutoresetMode.NEXT_STEP else 0)  # SAME_STEP: in final_info
    assert truncated >= NUM_ENVS  # every environment reached the time limit at least once
    ours.close()
    sync.close()


def test_the_diverged_environment_ends_alone_and_scores_zero():
    ours, _ = make_pair(AutoresetMode.NEXT_STEP, max_episode_steps=10)
    ours.reset(seed=0)
    returns = np.zeros(NUM_ENVS)
    for t, action in enumerate(actions(DIVERGING_STEP + 1)):
        if t == DIVERGING_STEP:
            blow_up(ours)
        obs, reward, terminated, _, info = ours.step(action)
        returns += reward
    assert t == DIVERGING_STEP
    assert terminated.tolist() == [i == DIVERGING_ENV for i in range(NUM_ENVS)]
    assert info["diverged"][DIVERGING_ENV] and np.isfinite(obs).all()
    assert returns[DIVERGING_ENV] == pytest.approx(0.0, abs=1e-15)
    assert info["distance_from_origin"][DIVERGING_ENV] == 0.0
    assert (returns[terminated == 0] > 0).all()


def test_disabled_autoreset_wants_a_masked_reset_and_matches_separate_envs():
    ours, sync = make_pair(AutoresetMode.DISABLED, max_episode_steps=3)
    for env in (ours, sync):
        env.reset(seed=[3, None, 5])
    steps = actions(6)
    for action in steps[:3]:
        _, _, terminated, truncated, _ = ours.step(action)
        sync.step(action)
    assert (terminated | truncated).all()
    resets = [
        ([True, False, True], [11, None, 13], r"\[0, 1, 2\]"),
        ([False, True, False], 20, r"\[1\]"),
    ]
    for mask, seeds, ended in resets:
        with pytest.raises(RuntimeError, match=rf"environments {ended} have ended"):
            ours.step(steps[3])
        mask = np.array(mask)
        out_a = ours.reset(seed=seeds, options={"reset_mask": mask})
        out_b = sync.reset(seed=seeds, options={"reset_mask": mask})
        np.testing.assert_array_equal(out_a[0][mask], out_b[0][mask])
    for action in steps[3:]:
        for a, b in zip(ours.step(action)[:4], sync.step(action)[:4]):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_seeds_per_environment_and_reset_noise():
    env = ModBotVectorEnv(NUM_ENVS, BODY, **CHEAP)
    first, _ = env.reset(seed=[5, 6, 7])
    again, _ = env.reset(seed=5)
    np.testing.assert_array_equal(first, again)
    assert env.np_random_seed == (5, 6, 7)
    assert not np.array_equal(first[0], first[1])  # different seeds, different noise
    single = modbot_gym.ModBotEnv(BODY, **CHEAP)
    np.testing.assert_array_equal(single.reset(seed=6)[0], first[1])


def test_every_modbot_id_builds_the_batched_vector_env(tmp_path):
    for name in SUITE:
        assert gym.spec(env_id(name)).vector_entry_point == modbot_gym.VECTOR_ENTRY_POINT
    assert gym.spec("ModBot-v0").vector_entry_point == modbot_gym.VECTOR_ENTRY_POINT
    (tmp_path / "walker.txt").write_text(BODY + "\n")
    (suite_id,) = register_suite(tmp_path, prefix="VecSuite")
    for id_, kwargs in [
        ("ModBot-Gecko-v0", {}),
        ("ModBot-v0", {"body": BODY}),
        (suite_id, {}),
    ]:
        env = gym.make_vec(id_, num_envs=2, physics="fast", **kwargs)  # the default mode
        assert isinstance(env, ModBotVectorEnv)
        assert env.max_episode_steps == modbot_gym.MAX_EPISODE_STEPS
        assert env.observation_space.shape == (2, *env.single_observation_space.shape)
        env.close()


def test_render_returns_each_environments_frame():
    import mujoco  # after modbot_gym, which picks the headless OpenGL back end

    kwargs = {"body": BODY, "render_mode": "rgb_array", "width": 64, "height": 48, **CHEAP}
    ours = gym.make_vec("ModBot-v0", 2, vectorization_mode="vector_entry_point", **kwargs)
    sync = SyncVectorEnv([lambda: gym.make("ModBot-v0", **kwargs) for _ in range(2)])
    ours.reset(seed=0)
    sync.reset(seed=0)
    for action in actions(2)[:, :2]:
        ours.step(action)
        sync.step(action)
    frames = ours.render()
    assert isinstance(frames, tuple) and len(frames) == 2
    for env in sync.envs:
        # after mj_step, MjData's positions are one MuJoCo step old; the vector env
        # renders the state itself
        mujoco.mj_forward(env.unwrapped.model, env.unwrapped.data)
    for a, b in zip(frames, sync.render()):
        assert a.shape == (48, 64, 3) and a.std() > 0
        np.testing.assert_array_equal(a, b)


def test_bad_arguments_are_refused_with_their_name():
    with pytest.raises(ValueError, match="num_envs"):
        ModBotVectorEnv(0, BODY)
    with pytest.raises(ValueError, match="autoreset_mode"):
        ModBotVectorEnv(2, BODY, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="rgb_array"):
        ModBotVectorEnv(2, BODY, render_mode="human")
    env = ModBotVectorEnv(2, BODY, physics="fast")
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros((2, 2)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="2 seeds"):
        ModBotVectorEnv(3, BODY).reset(seed=[1, 2])
