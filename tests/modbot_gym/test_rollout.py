"""rollout: a batch of episodes, arrays in and out, as the environment runs them; step_info."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils import seeding

from modbot_gym import ModBotEnv
from modbot_gym.batch import ModBotBatch
from modbot_gym.env import step_info
from modbot_gym.rollout import rollout

BODY = "C[F:H0-B0,Bk:H0-B0]"
CHEAP = {"integrator": "euler", "timestep": 0.002}
STEPS = 6


def targets(sims: int) -> np.ndarray:
    """(sims, STEPS, 2) targets, rad, different for every simulation."""
    return np.sin(np.arange(STEPS)[None, :, None] + np.arange(2 * sims).reshape(sims, 1, 2))


def test_each_episode_is_its_environments_bit_for_bit_and_recorded_as_it_returns():
    env = ModBotEnv(BODY, **CHEAP)
    # the reset noise each environment draws from its seed
    offsets = np.stack([seeding.np_random(seed)[0].uniform(-0.05, 0.05, 2) for seed in (1, 2)])
    episodes = rollout(ModBotBatch(env, 2, nthread=1), targets(2), offsets, episode_steps=STEPS,
                       record=True)  # fmt: skip
    assert episodes.steps.tolist() == [STEPS, STEPS] and not episodes.diverged.any()
    for i in range(2):
        single = ModBotEnv(BODY, reset_noise_scale=0.05, **CHEAP)
        np.testing.assert_array_equal(single.reset(seed=i + 1)[0], episodes.observation[i, 0])
        returns = 0.0
        for t in range(STEPS):
            obs, reward, _, _, info = single.step(targets(2)[i, t])
            returns += reward
            np.testing.assert_array_equal(episodes.observation[i, t + 1], obs)
            np.testing.assert_array_equal(episodes.qpos[i, t + 1], single.data.qpos)
            recorded = step_info(episodes.xy[i, t + 1], episodes.velocity[i, t],
                                 episodes.distance_from_origin[i, t + 1],
                                 episodes.time[i, t + 1], False)  # fmt: skip
            assert recorded == info
        assert episodes.distance[i] == info["distance_from_origin"]
        assert episodes.reward[i].sum() == pytest.approx(returns, abs=1e-15)


def test_a_policy_sees_every_simulation_and_a_diverged_one_stops_at_zero():
    core = ModBotBatch(ModBotEnv(BODY, **CHEAP), 3, nthread=1)
    seen = []

    def policy(obs: np.ndarray) -> np.ndarray:
        seen.append(obs.shape[0])
        if len(seen) == 3:  # simulation 1 blows up in step 2 (from 0)
            core.qvel[1, 0] = np.nan
        return np.full((3, 2), 0.5)

    episodes = rollout(core, policy, episode_steps=STEPS, record=True)
    assert seen == [3] * STEPS
    assert episodes.steps.tolist() == [STEPS, 3, STEPS]
    assert episodes.diverged.tolist() == [False, True, False]
    assert episodes.distance[1] == 0.0 and episodes.distance[0] > 0.0
    assert (episodes.ctrl[1, 3:] == 0).all() and (episodes.distance_from_origin[1, 3:] == 0).all()
    np.testing.assert_array_equal(episodes.observation[1, 3:], episodes.observation[1, 2:-1])


def test_rows_after_every_simulation_diverged_repeat_the_last():
    core = ModBotBatch(ModBotEnv(BODY, **CHEAP), 2, nthread=1)

    def policy(obs: np.ndarray) -> np.ndarray:
        core.qvel[:, 0] = np.nan
        return np.zeros((2, 2))

    episodes = rollout(core, policy, episode_steps=STEPS, record=True)
    assert episodes.steps.tolist() == [1, 1] and episodes.diverged.all()
    for row in range(2, STEPS + 1):
        np.testing.assert_array_equal(episodes.qpos[:, row], episodes.qpos[:, 1])
        np.testing.assert_array_equal(episodes.time[:, row], episodes.time[:, 1])


def test_without_record_only_the_episodes_outcome_and_bad_targets_are_named():
    core = ModBotBatch(ModBotEnv(BODY, **CHEAP), 2, nthread=1)
    episodes = rollout(core, targets(2), episode_steps=STEPS)
    assert episodes.observation is None and episodes.qpos is None
    assert episodes.distance.shape == episodes.steps.shape == (2,)
    with pytest.raises(ValueError, match=r"targets must have shape \(2, T, 2\)"):
        rollout(core, targets(3), episode_steps=STEPS)
    with pytest.raises(ValueError, match="targets hold 6 steps, the episodes 7"):
        rollout(core, targets(2), episode_steps=STEPS + 1)
    with pytest.raises(ValueError, match="episode_steps must be an integer >= 1"):
        rollout(core, targets(2), episode_steps=0)


def test_step_info_is_one_environments_or_a_batchs_alike():
    xy, velocity = np.array([[0.1, -0.2], [0.3, 0.4]]), np.array([[1.0, 2.0], [3.0, 4.0]])
    distance, time = np.array([0.5, 0.0]), np.array([0.2, 0.0])
    batch = step_info(xy, velocity, distance, time, np.array([False, True]))
    for i in range(2):
        one = step_info(xy[i], velocity[i], distance[i], time[i], bool(i))
        assert {key: type(value) for key, value in one.items()} == {
            **dict.fromkeys(batch, float),
            "diverged": bool,
        }
        assert one == {key: value[i].item() for key, value in batch.items()}
    assert batch["speed_cm_s"].tolist() == [250.0, 0.0]  # 0 at the reset
