"""ModBotBatch: the batched stepping core steps any subset and follows ModBotEnv exactly."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils import seeding

from modbot_gym import ModBotEnv
from modbot_gym.batch import ModBotBatch

BODY = "C[F:H0-B0,Bk:H0-B0]"
CHEAP = {"integrator": "euler", "timestep": 0.002}


def test_each_simulation_follows_its_own_environment_bit_for_bit():
    core = ModBotBatch(ModBotEnv(BODY, **CHEAP), 2, nthread=1)
    # the reset noise each environment draws from its seed
    offsets = np.stack([seeding.np_random(seed)[0].uniform(-0.05, 0.05, 2) for seed in (1, 2)])
    core.reset(hinge_offsets=offsets)
    singles = [ModBotEnv(BODY, reset_noise_scale=0.05, **CHEAP) for _ in range(2)]
    for seed, single in zip((1, 2), singles):
        np.testing.assert_array_equal(single.reset(seed=seed)[0], core.observations()[seed - 1])
    actions = np.sin(np.arange(10)[:, None, None] + np.arange(4).reshape(1, 2, 2))
    for action in actions:
        result = core.step(action)
        for i, single in enumerate(singles):
            obs, reward, terminated, _, info = single.step(action[i])
            np.testing.assert_array_equal(core.observations()[i], obs)
            np.testing.assert_array_equal(core.qpos[i], single.data.qpos)
            assert result.reward[i] == pytest.approx(reward, abs=1e-15)
            assert result.diverged[i] == terminated
            assert core.distance[i] == pytest.approx(info["distance_from_origin"], abs=1e-15)


def test_stepping_a_subset_leaves_the_others_untouched():
    core = ModBotBatch(ModBotEnv(BODY, **CHEAP), 3, nthread=1)
    core.reset()
    before = core.observations()
    qpos = core.qpos.copy()
    result = core.step(np.full((2, 2), 0.5), ids=[0, 2])
    assert result.ids.tolist() == [0, 2] and result.reward.shape == (2,)
    np.testing.assert_array_equal(core.observations()[1], before[1])
    np.testing.assert_array_equal(core.qpos[1], qpos[1])
    np.testing.assert_allclose(core.time, [0.2, 0.0, 0.2], rtol=1e-12)
    assert not np.array_equal(core.qpos[0], qpos[0])


def test_a_diverged_simulation_keeps_its_last_finite_observation_and_scores_zero():
    core = ModBotBatch(ModBotEnv(BODY, **CHEAP), 2, nthread=1)
    core.reset()
    core.step(np.full((2, 2), 0.5))
    last = core.observations()
    core.qvel[1, 0] = np.nan
    result = core.step(np.full((2, 2), 0.5))
    assert result.diverged.tolist() == [False, True]
    np.testing.assert_array_equal(core.observations()[1], last[1])
    assert core.distance[1] == 0.0 and result.velocity[1].tolist() == [0.0, 0.0]
    assert np.isfinite(core.observations()).all()


def test_bad_sizes_are_refused():
    env = ModBotEnv(BODY, **CHEAP)
    with pytest.raises(ValueError, match="num_sims"):
        ModBotBatch(env, 0)
    with pytest.raises(ValueError, match="nthread"):
        ModBotBatch(env, 2, nthread=-1)
    with pytest.raises(TypeError, match="needs a ModBotEnv"):
        ModBotBatch("C[F:H0]", 2)
