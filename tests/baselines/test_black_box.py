"""RevDE and CMA-ES as SB3 algorithms: budgets, batched evaluation, save/load, logging."""

import csv
import io
import json
import math
import os
import pickle
import subprocess
import sys
import zipfile

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CheckpointCallback,
    EvalCallback,
    ProgressBarCallback,
    StopTrainingOnMaxEpisodes,
    StopTrainingOnRewardThreshold,
)
from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from torch.nn.utils import parameters_to_vector

import modbot_gym  # noqa: F401  (registers the environments)
from baselines import CMAES, RevDE, make_vec_env
from baselines.callbacks import FitnessLogger
from baselines.evaluation import BatchEvaluator
from baselines.policies import AnnPolicy, CpgPolicy


def short_spider(steps: int = 10, **kwargs):
    return gym.make("ModBot-Spider-v0", physics="fast", max_episode_steps=steps, **kwargs)


def tiny_body(steps: int = 1):
    # one hinge and one-step episodes: a whole RevDE budget in a second or two
    return gym.make("ModBot-v0", body="C[F:H0-B0]", physics="fast", max_episode_steps=steps)


class CountGenerations(BaseCallback):
    """Counts generations (rollouts) and environment steps."""

    def __init__(self):
        super().__init__()
        self.calls = 0
        self.steps = 0
        self.evaluations = []
        self.best = []

    def _on_step(self) -> bool:
        self.steps += 1
        return True

    def _on_rollout_end(self) -> None:
        self.calls += 1
        self.evaluations.append(len(self.locals["candidates"]))
        self.best.append(self.locals["evaluation"].fitness.max())


def test_policy_parameters_are_exactly_the_searched_vector():
    spider = RevDE("CpgPolicy", short_spider(), seed=0)
    assert len(parameters_to_vector(spider.policy.parameters())) == 18
    gecko = RevDE("AnnPolicy", gym.make("ModBot-Gecko-v0"), seed=0)
    assert len(parameters_to_vector(gecko.policy.parameters())) == 3046
    vector = np.arange(18, dtype=float)
    spider.policy.load_from_vector(vector)
    np.testing.assert_array_equal(spider.policy.parameters_to_vector(), vector)


@pytest.mark.parametrize("policy", ["CpgPolicy", "AnnPolicy", "MlpPolicy"])
def test_sb3_vector_api_keeps_every_bit_of_a_float64_vector(policy):
    # SB3's own load_from_vector rounds to float32; the searched vector must survive whole
    model = RevDE(policy, short_spider(), seed=0)
    vector = np.random.default_rng(0).normal(size=model.policy.num_params) / 3
    assert not np.array_equal(vector.astype(np.float32), vector)
    model.policy.load_from_vector(vector)
    back = model.policy.parameters_to_vector()
    assert back.dtype == np.float64
    np.testing.assert_array_equal(back, vector)
    with pytest.raises(ValueError, match=f"expected {vector.size} parameters, got 3"):
        model.policy.load_from_vector(np.zeros(3))


def test_a_budget_of_1000_episodes_is_1000_evaluations_in_34_generations():
    # A ModBot episode is 150 steps, so 150 000 steps are 1000 evaluations; here the
    # episodes are one step long, so that the same count costs a second.
    assert RevDE("CpgPolicy", gym.make("ModBot-Spider-v0"))._episode_steps() == 150
    callback = CountGenerations()
    model = RevDE("CpgPolicy", tiny_body(steps=1), seed=0)
    model.learn(1000, callback=callback)
    assert model.num_timesteps == 1000 == callback.steps
    assert model.num_evaluations == 1000 == model.optimiser.num_evaluations
    assert model.num_generations == 34 == callback.calls
    assert callback.evaluations == [10] + [30] * 33


@pytest.mark.parametrize("algo", [RevDE, CMAES])
def test_a_budget_inside_a_generation_cuts_it_short_and_tells_only_those(algo):
    model = algo("CpgPolicy", tiny_body(steps=2), seed=0)
    callback = CountGenerations()
    model.learn(2 * 25, callback=callback)
    assert model.num_evaluations == 25 == model.optimiser.num_evaluations
    size = 30 if algo is RevDE else model.optimiser.popsize
    first = 10 if algo is RevDE else size
    whole = [first] + [size] * ((25 - first) // size)
    assert callback.evaluations == [*whole, 25 - sum(whole)]
    # the optimiser is ready for the next generation: learning goes on from there
    model.learn(2 * 5, callback=callback)
    assert model.num_evaluations == 30


def test_diverged_candidates_count_one_evaluation_each():
    kwargs = {"kp": 1e6, "timestep": 0.01, "integrator": "euler", "torque_limit": math.inf}
    model = RevDE("CpgPolicy", short_spider(steps=5, **kwargs), seed=0)
    model.learn(5 * 12)
    assert model.num_evaluations == 12
    assert model.num_timesteps < 5 * 12  # each episode ended at its divergence


@pytest.mark.parametrize("policy", ["CpgPolicy", "AnnPolicy"])
def test_batched_fitness_equals_stepping_the_environment(policy):
    batched = RevDE(policy, short_spider(steps=12), seed=1)
    sequential = RevDE(policy, short_spider(steps=12), seed=1, batched=False)
    assert batched.evaluator is not None and sequential.evaluator is None
    candidates = batched.policy.sample_initial_population(np.random.default_rng(3), 4)
    fast = batched.evaluate_population(candidates)
    slow = sequential.evaluate_population(candidates)
    # the VecEnv hands rewards over as float32: their sum agrees to ~1e-8 m
    np.testing.assert_allclose(fast.fitness, slow.fitness, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(fast.steps, slow.steps)
    assert (fast.fitness > 0).all()


def test_diverged_candidates_score_zero_in_both_paths():
    kwargs = {"kp": 1e6, "timestep": 0.01, "integrator": "euler", "torque_limit": math.inf}
    batched = RevDE("CpgPolicy", short_spider(steps=5, **kwargs), seed=0)
    sequential = RevDE("CpgPolicy", short_spider(steps=5, **kwargs), seed=0, batched=False)
    candidates = batched.policy.sample_initial_population(np.random.default_rng(0), 3)
    fast = batched.evaluate_population(candidates)
    slow = sequential.evaluate_population(candidates)
    assert fast.diverged.all()
    np.testing.assert_array_equal(fast.fitness, 0.0)
    np.testing.assert_array_equal(slow.fitness, 0.0)
    np.testing.assert_array_equal(fast.steps, slow.steps)


def test_short_learning_run_on_the_spider_improves_on_its_initial_population():
    model = RevDE("CpgPolicy", short_spider(steps=10), seed=0)
    model.learn(10 * 10)  # generation 0: the initial population
    assert model.num_generations == 1
    initial_best = model.best_fitness
    model.learn(10 * 30 * 2, reset_num_timesteps=False)
    assert model.best_fitness > initial_best
    # predict uses the best parameters found
    np.testing.assert_array_equal(model.policy.parameters_to_vector(), model.best_params)
    again = model.evaluate_population(model.best_params[None])
    assert again.fitness[0] == pytest.approx(model.best_fitness, abs=1e-12)


def test_same_seed_same_run_different_seed_different_run():
    def run(seed):
        model = RevDE("AnnPolicy", short_spider(steps=5), seed=seed)
        model.learn(5 * 40)
        return model.best_fitness, model.best_params

    (f1, p1), (f2, p2), (f3, _) = run(7), run(7), run(8)
    assert f1 == f2
    np.testing.assert_array_equal(p1, p2)
    assert f3 != f1


@pytest.mark.parametrize(
    ("algo", "policy"), [(RevDE, "CpgPolicy"), (RevDE, "AnnPolicy"), (CMAES, "CpgPolicy")]
)
def test_save_load_round_trip_acts_identically(tmp_path, algo, policy):
    env = short_spider(steps=5)
    model = algo(policy, env, seed=0)
    model.learn(5 * 40)
    model.save(tmp_path / "model.zip")
    loaded = algo.load(tmp_path / "model.zip", env=short_spider(steps=5))
    np.testing.assert_array_equal(
        loaded.policy.parameters_to_vector(), model.policy.parameters_to_vector()
    )
    assert loaded.best_fitness == model.best_fitness
    obs, _ = env.reset(seed=0)
    state_a = state_b = None
    for _ in range(5):
        a, state_a = model.predict(obs, state=state_a, deterministic=True)
        b, state_b = loaded.predict(obs, state=state_b, deterministic=True)
        np.testing.assert_array_equal(a, b)
        obs, *_ = env.step(a)
    # the optimiser's state came along: both continue identically
    model.learn(5 * 30, reset_num_timesteps=False)
    loaded.learn(5 * 30, reset_num_timesteps=False)
    np.testing.assert_array_equal(loaded.best_params, model.best_params)


def test_cpg_predict_carries_the_oscillator_state():
    model = RevDE("CpgPolicy", short_spider(), seed=0)
    policy: CpgPolicy = model.policy
    obs = np.zeros((2, 28))
    first, state = policy.predict(obs)
    np.testing.assert_allclose(first, np.tanh(np.sqrt(2) / 2), rtol=1e-6)
    second, state2 = policy.predict(obs, state=state, episode_start=np.array([False, True]))
    targets = policy.controller.targets(policy.parameters_to_vector(), 2)
    np.testing.assert_allclose(second[0], targets[1], rtol=1e-6)  # advanced one period
    np.testing.assert_allclose(second[1], targets[0], rtol=1e-6)  # restarted episode
    assert state2.shape == (2, 16)


def test_generation_scalars_reach_the_sb3_logger(tmp_path):
    model = RevDE("CpgPolicy", short_spider(steps=5), seed=0)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(5 * 40)
    with open(tmp_path / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2
    for key in [
        "fitness/best",
        "fitness/mean",
        "fitness/best_so_far",
        "fitness/best_so_far_cm_s",
        "time/evaluations",
        "time/fps",
        "rollout/ep_rew_mean",
    ]:
        assert key in rows[-1], key
    last = rows[-1]
    assert float(last["time/evaluations"]) == 40
    assert float(last["fitness/best_so_far"]) == pytest.approx(model.best_fitness)
    # cm/s over the episode's 1 s (5 steps of 0.2 s)
    assert float(last["fitness/best_so_far_cm_s"]) == pytest.approx(100 * model.best_fitness / 1.0)


@pytest.mark.parametrize("algo", [RevDE, CMAES])
def test_mlp_policy_learns_pendulum_episode_by_episode(algo):
    env = gym.make("Pendulum-v1", max_episode_steps=50)
    model = algo("MlpPolicy", env, seed=0)
    assert model.evaluator is None
    callback = CountGenerations()
    model.learn(50 * 100, callback=callback)
    assert model.num_timesteps >= 5000 and callback.calls >= 3
    assert model.best_fitness == max(callback.best)
    assert model.best_fitness > callback.best[0]  # better than the first generation


@pytest.mark.parametrize("batched", [True, False])
def test_the_logger_derives_the_best_the_algorithm_keeps(batched):
    model = RevDE("AnnPolicy", short_spider(steps=3), seed=4, batched=batched)
    logger = FitnessLogger(None, episode_seconds=0.6)
    model.learn(3 * 40, callback=logger)
    assert logger.best_so_far == model.best_fitness == max(logger.fitness)
    np.testing.assert_array_equal(logger.best_parameters, model.best_params)
    assert logger.best_parameters.dtype == np.float64


@pytest.mark.parametrize("batched", [True, False])
def test_a_callback_can_stop_learning_at_any_step(batched):
    class StopAfter(BaseCallback):
        def _on_step(self) -> bool:
            return self.n_calls < 12  # the 2nd step of the 3rd candidate

    model = RevDE("CpgPolicy", short_spider(steps=5), seed=0, batched=batched)
    model.learn(10_000, callback=StopAfter())
    assert model.num_timesteps == 12
    assert model.num_evaluations == 2 == model.optimiser.num_evaluations
    assert model.num_generations == 1


def test_batch_evaluator_rejects_a_controller_for_another_body():
    env = short_spider()
    evaluator = BatchEvaluator(env.unwrapped, episode_steps=5)
    gecko = AnnPolicy(
        gym.make("ModBot-Gecko-v0").observation_space, gym.make("ModBot-Gecko-v0").action_space
    )
    with pytest.raises(ValueError, match="6 hinges, the body has 8"):
        evaluator.evaluate(gecko.batch_controller, np.zeros((1, gecko.num_params)))


# --------------------------------------------------------------- SB3's own callbacks
both_algorithms = pytest.mark.parametrize("algo", [RevDE, CMAES])


@both_algorithms
def test_eval_callback_evaluates_every_eval_freq_steps(tmp_path, algo):
    eval_callback = EvalCallback(
        Monitor(tiny_body(steps=2)), eval_freq=7, n_eval_episodes=1, log_path=str(tmp_path)
    )
    model = algo("CpgPolicy", tiny_body(steps=2), seed=0)
    model.learn(2 * 20, callback=eval_callback)
    assert model.num_timesteps == 40
    assert list(eval_callback.evaluations_timesteps) == [7, 14, 21, 28, 35]
    # it evaluates the best parameters so far, which the policy always holds
    assert eval_callback.best_mean_reward <= model.best_fitness + 1e-6


@both_algorithms
def test_checkpoint_callback_saves_every_save_freq_steps(tmp_path, algo):
    model = algo("CpgPolicy", tiny_body(steps=2), seed=0)
    model.learn(2 * 20, callback=CheckpointCallback(save_freq=10, save_path=str(tmp_path)))
    saved = sorted(p.name for p in tmp_path.glob("*.zip"))
    assert saved == [f"rl_model_{n}_steps.zip" for n in (10, 20, 30, 40)]
    assert algo.load(tmp_path / saved[-1]).best_fitness == model.best_fitness


@both_algorithms
def test_stop_training_on_max_episodes_stops_after_that_many_evaluations(algo):
    model = algo("CpgPolicy", tiny_body(steps=2), seed=0)
    model.learn(10_000, callback=StopTrainingOnMaxEpisodes(max_episodes=5))
    assert model.num_evaluations == 5 == model.optimiser.num_evaluations
    assert model.num_timesteps == 10


@both_algorithms
def test_stop_training_on_reward_threshold_through_eval_callback(algo):
    stop = StopTrainingOnRewardThreshold(reward_threshold=-1.0)  # any fitness is above it
    eval_callback = EvalCallback(
        Monitor(tiny_body(steps=2)), eval_freq=6, callback_on_new_best=stop, verbose=0
    )
    model = algo("CpgPolicy", tiny_body(steps=2), seed=0)
    model.learn(10_000, callback=eval_callback)
    assert model.num_timesteps == 6
    assert model.num_evaluations == 3


@both_algorithms
def test_progress_bar_counts_every_step_up_to_its_total(algo):
    bar = ProgressBarCallback()
    model = algo("CpgPolicy", tiny_body(steps=2), seed=0)
    model.learn(2 * 15, callback=bar)
    assert bar.pbar.total == 30 == bar.pbar.n == model.num_timesteps


def test_batched_steps_replay_what_the_environment_returns():
    # the per-step locals of a batched generation are those of stepping the env itself
    class Record(BaseCallback):
        def __init__(self):
            super().__init__()
            self.steps = []

        def _on_step(self) -> bool:
            keys = ("new_obs", "actions", "rewards", "dones")
            self.steps.append([self.locals[k].copy() for k in keys] + [self.locals["infos"][0]])
            return True

    batched, sequential = Record(), Record()
    RevDE("AnnPolicy", short_spider(steps=4), seed=2).learn(4 * 3, callback=batched)
    RevDE("AnnPolicy", short_spider(steps=4), seed=2, batched=False).learn(
        4 * 3, callback=sequential
    )
    assert len(batched.steps) == len(sequential.steps) == 12
    for fast, slow in zip(batched.steps, sequential.steps):
        for a, b in zip(fast[:4], slow[:4]):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-6)
        # the same info, bit for bit: one function writes it (modbot_gym.env.step_info)
        info = ("x_position", "y_position", "x_velocity", "y_velocity")
        for key in (*info, "distance_from_origin", "speed_cm_s", "diverged"):
            assert fast[4][key] == slow[4][key], key
        if fast[3][0]:
            np.testing.assert_allclose(
                fast[4]["terminal_observation"], slow[4]["terminal_observation"], atol=1e-6
            )


def test_a_saved_model_holds_only_json_and_plain_arrays(tmp_path):
    model = CMAES("CpgPolicy", short_spider(steps=5), seed=0)
    model.learn(5 * 24)
    model.save(tmp_path / "model.zip")
    with zipfile.ZipFile(tmp_path / "model.zip") as archive:
        assert sorted(archive.namelist()) == ["params.npz", "state.json"]
        json.loads(archive.read("state.json"))
        with np.load(io.BytesIO(archive.read("params.npz")), allow_pickle=False) as npz:
            assert all(not npz[name].dtype.hasobject for name in npz.files)


def test_a_loaded_cmaes_continues_identically_in_another_process(tmp_path):
    # another process, another salt of Python's hashes (pycma keys its archives by
    # hash(bytes)): the saved state holds none of them, and the run goes on identically
    model = CMAES("CpgPolicy", short_spider(steps=5), seed=0)
    model.learn(5 * 24)
    model.save(tmp_path / "model.zip")
    model.learn(5 * 36, reset_num_timesteps=False)
    script = (
        "import sys, gymnasium as gym, numpy as np, modbot_gym\n"
        "from baselines import CMAES\n"
        "env = gym.make('ModBot-Spider-v0', physics='fast', max_episode_steps=5)\n"
        "m = CMAES.load(sys.argv[1], env=env)\n"
        "m.learn(5 * 36, reset_num_timesteps=False)\n"
        "np.save(sys.argv[2], m.best_params)\n"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345", "PYTHONPATH": os.getcwd()}
    out = tmp_path / "best.npy"
    subprocess.run(
        [sys.executable, "-c", script, str(tmp_path / "model.zip"), str(out)], env=env, check=True
    )
    np.testing.assert_array_equal(np.load(out), model.best_params)


def evil_pickle(marker) -> bytes:
    """A pickle that writes ``marker`` when it is loaded: what a doctored file carries."""

    class Evil:
        def __reduce__(self):
            return (exec, (f"open({str(marker)!r}, 'w').write('ran')",))

    return pickle.dumps(Evil())


def test_a_pickled_model_file_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "ran"
    with zipfile.ZipFile(tmp_path / "model.zip", "w") as archive:
        archive.writestr("data", json.dumps({"x": {":serialized:": "AAAA"}}))
        archive.writestr("state.json", json.dumps({"format": "x"}))
        archive.writestr("params.npz", evil_pickle(marker))
    with pytest.raises(ValueError, match=r"model\.zip: params\.npz is not an archive"):
        RevDE.load(tmp_path / "model.zip")
    buffer = io.BytesIO()
    np.save(buffer, np.array([object()], dtype=object), allow_pickle=True)
    with zipfile.ZipFile(tmp_path / "objects.zip", "w") as archive:
        archive.writestr("state.json", "{}")
        npz = io.BytesIO()
        with zipfile.ZipFile(npz, "w") as inner:
            inner.writestr("a0.npy", buffer.getvalue())
        archive.writestr("params.npz", npz.getvalue())
    with pytest.raises(ValueError, match=r"objects\.zip: params\.npz"):
        RevDE.load(tmp_path / "objects.zip")
    assert not marker.exists()


def test_a_state_with_string_cma_options_is_refused():
    # cma evaluates string options as Python: a file could run code through them
    optimiser = CMAES("CpgPolicy", short_spider(steps=5), seed=0).optimiser
    state = optimiser.state_dict()
    state["settings"]["cma_options"] = {"popsize": "__import__('os').getpid()"}
    with pytest.raises(ValueError, match="cma option 'popsize'"):
        optimiser.load_state_dict(state)


def learned_on(venv, algo, policy, **kwargs):
    # 12 evaluations of n_eval_episodes episodes of 4 steps
    model = algo(policy, venv, seed=1, **kwargs).learn(12 * 4 * kwargs.get("n_eval_episodes", 1))
    venv.close()
    return model.num_evaluations, model.num_timesteps, model.best_fitness


@pytest.mark.parametrize("algo", [RevDE, CMAES])
@pytest.mark.parametrize(
    ("policy", "kwargs"),
    [
        ("CpgPolicy", {}),
        ("AnnPolicy", {}),
        ("MlpPolicy", {}),
        ("CpgPolicy", {"batched": False}),
        ("AnnPolicy", {"batched": False, "n_eval_episodes": 3}),
        ("MlpPolicy", {"n_eval_episodes": 2}),
    ],
)
def test_a_budget_counts_the_same_on_a_modbot_vec_env_as_on_a_dummy_vec_env(algo, policy, kwargs):
    """12 evaluations of 4 steps on 1 or 4 environments, batched or not: the same
    evaluations, timesteps and best fitness; the CPG reads its body off either."""
    env_kwargs = {"body": "C[F:H0-B0]", "physics": "fast", "max_episode_steps": 4}
    dummy = sb3_make_vec_env("ModBot-v0", 1, seed=0, env_kwargs=env_kwargs)
    ours = make_vec_env("ModBot-v0", 4, seed=0, env_kwargs=env_kwargs)
    expected = learned_on(dummy, algo, policy, **kwargs)
    assert expected[:2] == (12, 12 * 4 * kwargs.get("n_eval_episodes", 1))
    assert learned_on(ours, algo, policy, **kwargs) == expected


def test_a_cpg_without_a_body_to_read_names_the_argument():
    with pytest.raises(TypeError, match=r"CpgPolicy needs body.*policy_kwargs"):
        RevDE("CpgPolicy", gym.make("Pendulum-v1"))
