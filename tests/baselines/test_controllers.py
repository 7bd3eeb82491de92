"""The CPG and ANN controllers: equations, parameter layouts, batching."""

import math

import numpy as np
import pytest
import torch

import modbot_gym
from baselines.controllers import AnnController, AnnNetwork, AnnWeights, CpgController
from baselines.evaluation import BatchEvaluator, ClosedLoopController, OpenLoopController
from modbot_gym.body import Body
from modbot_gym.model import PHYSICS_PRESETS

SUITE = {name: Body.parse(spec) for name, spec in modbot_gym.load_suite().items()}
SQRT_HALF = math.sqrt(2) / 2


def _spider_cpg(**kwargs) -> CpgController:
    return CpgController.from_body(SUITE["spider"], **kwargs)


# ------------------------------------------------------------------------------ CPG
@pytest.mark.parametrize("w", [1.0, 2 * math.pi, -3.0])
def test_isolated_oscillator_keeps_amplitude_one_and_follows_the_analytic_solution(w):
    cpg = CpgController(1, [])
    transition = cpg.transition(np.array([w]))
    state = cpg.initial_state()
    t = np.arange(500) * cpg.control_period
    states = []
    for _ in t:
        states.append(state)
        state = transition @ state
    x, y = np.array(states).T
    np.testing.assert_allclose(x**2 + y**2, 1.0, atol=1e-12)
    # x = r sin(w t + phi), y = r cos(w t + phi) with r = 1, phi = pi/4.
    np.testing.assert_allclose(x, np.sin(w * t + math.pi / 4), atol=1e-11)
    np.testing.assert_allclose(y, np.cos(w * t + math.pi / 4), atol=1e-11)


def test_coupled_oscillators_conserve_the_total_energy():
    cpg = _spider_cpg()
    params = cpg.sample_initial_population(np.random.default_rng(0), 5)
    transition = cpg.transition(params)
    np.testing.assert_allclose(
        transition @ transition.transpose(0, 2, 1),
        np.broadcast_to(np.eye(16), (5, 16, 16)),
        atol=1e-12,
    )
    state = cpg.initial_state(5)
    for _ in range(150):
        state = cpg.advance(transition, state)[1]
    np.testing.assert_allclose((state**2).sum(axis=1), cpg.num_hinges, rtol=1e-10)


def test_rk4_is_one_classical_runge_kutta_step_and_close_to_expm_for_small_w_dt():
    rk4, exact = _spider_cpg(integrator="rk4"), _spider_cpg()
    params = 0.3 * np.random.default_rng(1).standard_normal(rk4.num_params)
    a, h, s = rk4.system_matrix(params), rk4.control_period, rk4.initial_state()
    k1 = a @ s
    k2 = a @ (s + h / 2 * k1)
    k3 = a @ (s + h / 2 * k2)
    k4 = a @ (s + h * k3)
    np.testing.assert_allclose(
        rk4.transition(params) @ s, s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), atol=1e-14
    )
    # Local error of RK4 is O((|A| dt)^5): tiny here, and present.
    difference = np.abs(rk4.transition(params) - exact.transition(params)).max()
    assert 0 < difference < 1e-5
    np.testing.assert_allclose(rk4.targets(params, 150), exact.targets(params, 150), atol=1e-4)


def test_rk4_damps_an_isolated_oscillator_below_the_stability_limit():
    cpg = CpgController(1, [], integrator="rk4")
    w_dt = 2 * math.pi * cpg.control_period
    state = cpg.advance(cpg.transition(np.array([2 * math.pi])), cpg.initial_state())[1]
    expected = math.sqrt(1 - w_dt**6 / 72 + w_dt**8 / 576)
    assert np.linalg.norm(state) == pytest.approx(expected, rel=1e-12)
    assert expected < 1


def test_system_matrix_is_antisymmetric_with_the_parameters_in_place():
    cpg = _spider_cpg()
    n, pairs = cpg.num_hinges, cpg.pairs
    params = np.arange(1.0, cpg.num_params + 1)
    a = cpg.system_matrix(params)
    np.testing.assert_array_equal(a, -a.T)
    for i in range(n):
        assert a[i, n + i] == params[i]  # dx_i/dt gets  w_i y_i
        assert a[n + i, i] == -params[i]  # dy_i/dt gets -w_i x_i
    for k, (i, j) in enumerate(pairs):
        assert a[i, j] == params[n + k]
        assert a[j, i] == -params[n + k]
    couplings = {(i, j) for i, j in pairs} | {(j, i) for i, j in pairs}
    for i in range(n):
        for j in range(n):
            if i != j and (i, j) not in couplings:
                assert a[i, j] == 0
    assert not a[n:, n:].any()


def test_cpg_targets_start_at_tanh_of_the_initial_state_and_stay_in_range():
    cpg = _spider_cpg()
    params = 3 * cpg.sample_initial_population(np.random.default_rng(2), 30)
    targets = cpg.targets(params, 150)
    assert targets.shape == (30, 150, cpg.num_hinges)
    np.testing.assert_allclose(targets[:, 0], math.tanh(SQRT_HALF), rtol=1e-15)
    assert np.all(np.abs(targets) <= 1)
    assert np.ptp(targets[:, 1:], axis=1).min() > 0  # every hinge moves


def test_batched_cpg_targets_equal_per_candidate_targets_and_steps():
    cpg = _spider_cpg()
    params = cpg.sample_initial_population(np.random.default_rng(3), 4)
    batched = cpg.targets(params, 20)
    for b in range(4):
        np.testing.assert_allclose(cpg.targets(params[b], 20), batched[b], rtol=1e-12)
        state = cpg.initial_state()
        for t in range(20):
            action, state = cpg.step(params[b], state)
            np.testing.assert_allclose(action, batched[b, t], rtol=1e-12)


def test_cpg_published_code_variant_clips_x_from_pi_over_4():
    cpg = _spider_cpg(initial_state=math.pi / 4, output="clip")
    targets = cpg.targets(np.full(cpg.num_params, 2.0), 10)
    np.testing.assert_allclose(targets[0], math.pi / 4)
    assert np.abs(targets).max() == 1.0


@pytest.mark.parametrize(
    "pairs", [[(0, 0)], [(0, 2)], [(0, 1), (1, 0)]], ids=["self", "outside", "twice"]
)
def test_cpg_rejects_invalid_pairs(pairs):
    with pytest.raises(ValueError, match="pair"):
        CpgController(2, pairs)


def test_cpg_rejects_params_of_the_wrong_length():
    with pytest.raises(ValueError, match=r"\(18,\)"):
        _spider_cpg().targets(np.zeros(17), 5)


# ------------------------------------------------------------------------------ ANN
@pytest.mark.parametrize("name", sorted(SUITE))
def test_parameter_counts_of_both_controllers_on_every_zoo_robot(name):
    body = SUITE[name]
    n = body.num_hinges
    cpg, ann = CpgController.from_body(body), AnnController.from_body(body)
    assert cpg.num_params == n + len(body.neighbour_pairs(2))
    assert ann.num_params == 129 * n + 2272
    net = AnnNetwork(n)
    assert len(torch.nn.utils.parameters_to_vector(net.parameters())) == ann.num_params
    assert ann.obs_size == 3 * n + 4


def test_paper_parameter_counts_of_spider_and_gecko():
    assert CpgController.from_body(SUITE["spider"]).num_params == 18
    assert AnnController.from_body(SUITE["gecko"]).num_params == 3046


def test_ann_weights_fields_follow_the_torch_parameter_order():
    names = [
        name.removeprefix("encoder.").replace(".", "_")
        for name, _ in AnnNetwork(3).named_parameters()
    ]
    assert names == list(AnnWeights._fields)


def _random_obs(ann: AnnController, rng: np.random.Generator, *batch: int) -> np.ndarray:
    obs = rng.uniform(-1.0, 1.0, (*batch, ann.obs_size))
    quat = rng.standard_normal((*batch, 4))
    obs[..., -4:] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
    return obs


def _torch_actions(net: AnnNetwork, obs: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return net(torch.as_tensor(obs)).numpy()


def test_numpy_ann_matches_the_torch_module_for_a_population():
    ann = AnnController.from_body(SUITE["gecko"])
    rng = np.random.default_rng(4)
    params = ann.sample_initial_population(rng, 30)
    obs = _random_obs(ann, rng, 30)
    actions = ann.forward(ann.unpack(params), obs)
    assert actions.shape == (30, ann.num_hinges)
    expected = np.stack(
        [_torch_actions(ann.network(p), o) for p, o in zip(params, obs, strict=True)]
    )
    np.testing.assert_allclose(actions, expected, atol=1e-6)
    # Not trivially equal: a good share of the outputs are inside the clipping range.
    assert (np.abs(expected) < 1).mean() > 0.2


def test_numpy_ann_matches_torch_for_one_vector_on_a_batch_and_on_one_observation():
    ann = AnnController(5)
    rng = np.random.default_rng(5)
    params = 0.3 * ann.sample_initial_population(rng, 1)[0]
    net = ann.network(params)
    obs = _random_obs(ann, rng, 7)
    np.testing.assert_allclose(
        ann.forward(ann.unpack(params), obs), _torch_actions(net, obs), atol=1e-6
    )
    np.testing.assert_allclose(
        ann.forward(ann.unpack(params), obs[0]), _torch_actions(net, obs[0]), atol=1e-6
    )


def test_numpy_ann_matches_a_float32_torch_module_to_float32_precision():
    ann = AnnController(4)
    rng = np.random.default_rng(6)
    params = ann.sample_initial_population(rng, 1)[0]
    obs = _random_obs(ann, rng, 10)
    net = ann.network(params, dtype=torch.float32)
    with torch.no_grad():
        expected = net(torch.as_tensor(obs, dtype=torch.float32)).numpy()
    np.testing.assert_allclose(ann.forward(ann.unpack(params), obs), expected, atol=1e-5)


def test_ann_unpack_gives_views_in_the_torch_layout():
    ann = AnnController(2)
    params = np.arange(float(ann.num_params))
    weights = ann.unpack(params)
    net = ann.network(params)
    for field, (name, tensor) in zip(weights, net.named_parameters(), strict=True):
        np.testing.assert_array_equal(field, tensor.detach().numpy(), err_msg=name)
        assert np.shares_memory(field, params)
    assert weights.hinge_encoder_weight.shape == (32, 6)
    assert weights.hinge_encoder_weight[0, 1] == 1  # row-major (out, in)


def test_ann_outputs_are_clipped_to_one_radian():
    ann = AnnController(3)
    params = 50 * ann.sample_initial_population(np.random.default_rng(7), 10)
    actions = ann.forward(ann.unpack(params), _random_obs(ann, np.random.default_rng(8), 10))
    assert np.abs(actions).max() == 1.0


def test_ann_widths_are_constructor_arguments():
    ann = AnnController(3, hinge_width=8, orientation_width=4, hidden_width=16)
    assert ann.num_params == (9 * 8 + 8) + (4 * 4 + 4) + (12 * 16 + 16) + (16 * 3 + 3)
    net = ann.network()
    assert len(torch.nn.utils.parameters_to_vector(net.parameters())) == ann.num_params


def test_initial_populations_follow_the_paper():
    rng = np.random.default_rng(9)
    cpg = _spider_cpg().sample_initial_population(rng, 2000)
    ann = AnnController(6).sample_initial_population(rng, 30)
    assert cpg.shape == (2000, 18) and ann.shape == (30, 3046)
    assert abs(cpg.mean()) < 0.02 and abs(cpg.std() - 1) < 0.02
    assert ann.min() >= -1 and ann.max() <= 1 and ann.std() == pytest.approx(1 / 3**0.5, rel=0.02)


def test_ann_rejects_observations_of_the_wrong_size():
    ann = AnnController(2)
    with pytest.raises(ValueError, match="10 values"):
        ann.forward(ann.unpack(np.zeros(ann.num_params)), np.zeros(9))


def test_the_cpg_is_an_open_loop_controller_and_the_ann_a_closed_loop_one():
    cpg, ann = _spider_cpg(), AnnController(SUITE["spider"].num_hinges)
    for controller, protocol in ((cpg, OpenLoopController), (ann, ClosedLoopController)):
        declared = [name for name in dir(protocol) if not name.startswith("_")]
        assert {"open_loop", "num_hinges"} < set(declared) | set(protocol.__annotations__)
        assert all(callable(getattr(controller, name)) for name in declared)
        assert controller.open_loop == (protocol is OpenLoopController)


# ------------------------------------------------------------------ periodic gaits
def test_periodic_gait_is_a_sine_per_hinge_sampled_at_the_control_steps():
    from baselines.controllers import PeriodicController

    gait = PeriodicController(2, control_period=0.2)
    params = np.array([1.25, 0.5, 1.0, 0.0, math.pi / 2])  # f, a0, a1, phi0, phi1
    targets = gait.targets(params, 5)
    t = np.arange(5) * 0.2
    np.testing.assert_allclose(targets[:, 0], 0.5 * np.sin(2 * math.pi * 1.25 * t))
    np.testing.assert_allclose(targets[:, 1], np.cos(2 * math.pi * 1.25 * t), atol=1e-12)
    population = gait.sample_initial_population(np.random.default_rng(0), 200)
    assert population.shape == (200, 5)
    assert gait.targets(population, 150).shape == (200, 150, 2)
    assert 0.4 <= population[:, 0].min() and population[:, 0].max() <= 1.6
    assert 0.25 <= population[:, 1:3].min() and population[:, 1:3].max() <= 1.0
    # the evaluator runs it as the open-loop controller it is: its targets, step by step
    env = modbot_gym.ModBotEnv("C[F:H0-B0,Bk:H90-B0]", physics="fast")
    evaluator = BatchEvaluator(env, episode_steps=5)
    result = evaluator.evaluate(gait, population[:3], record=True)
    np.testing.assert_allclose(result.record.ctrl, gait.targets(population[:3], 5), atol=1e-6)


# ------------------------------------------------------- the paper's set-up as its code ran it
def test_as_run_gives_the_cpg_its_own_model_and_oscillators_and_the_rest_theirs():
    from baselines.controllers.cpg import AS_RUN
    from baselines.train import TrainArgs

    def config(algo, policy, **params):
        args = TrainArgs(algo=algo, policy=policy, robot="gecko", physics="as-run", params=params)
        return args.config()

    cpg = config("revde", "cpg")
    assert cpg.preset == "as-run-cpg" and cpg.physics == PHYSICS_PRESETS["as-run-cpg"]
    assert (
        cpg.params["policy_kwargs"]
        == AS_RUN
        == {
            "integrator": "rk4",
            "initial_state": math.pi / 4,
            "output": "clip",
        }
    )
    # one setting of the CPG given on the command line wins over the as-run one
    tanh = config("revde", "cpg", policy_kwargs={"output": "tanh"})
    assert tanh.params["policy_kwargs"]["output"] == "tanh"
    assert tanh.params["policy_kwargs"]["integrator"] == "rk4"
    for algo, policy in (("revde", "ann"), ("ppo", "drl")):
        other = config(algo, policy)
        assert other.preset == "as-run" and "policy_kwargs" not in other.params
        assert other.physics == PHYSICS_PRESETS["as-run"]
