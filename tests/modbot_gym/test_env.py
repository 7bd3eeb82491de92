import math
import pickle
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import modbot_gym
from modbot_gym import SUITE, ModBotEnv, env_id
from modbot_gym.arguments import MAX_FRAME_SKIP, MAX_RESET_NOISE, MAX_VALUES

INFO_KEYS = {
    "x_position",
    "y_position",
    "x_velocity",
    "y_velocity",
    "distance_from_origin",
    "speed_cm_s",
    "diverged",
}


def sine_actions(num_hinges: int, steps: int) -> np.ndarray:
    t = np.arange(steps)[:, None] * 0.2
    return np.sin(2 * np.pi * 0.8 * t + np.arange(num_hinges)[None, :])


def test_every_suite_robot_is_registered_and_capitalised():
    assert len(SUITE) == 20
    ids = {env_id(name) for name in SUITE}
    assert {"ModBot-Gecko-v0", "ModBot-Babya-v0", "ModBot-Ww-v0"} <= ids
    assert ids <= set(gym.registry)
    assert gym.spec("ModBot-Gecko-v0").max_episode_steps == 150


@pytest.mark.parametrize("name", SUITE)
def test_check_env_passes_for_every_robot(name):
    env = gym.make(env_id(name))
    assert env.action_space.shape == (env.unwrapped.num_hinges,)
    assert env.observation_space.shape == (3 * env.unwrapped.num_hinges + 4,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker warns about what it finds wrong
        check_env(env.unwrapped, skip_render_check=True)


def test_make_with_module_prefix_and_generic_env_with_a_body():
    env = gym.make("modbot_gym:ModBot-Spider-v0")
    assert env.action_space.shape == (8,)
    generic = gym.make("ModBot-v0", body="C[F:H0-B0,Bk:H90]")
    assert generic.action_space.shape == (2,)
    assert generic.spec.max_episode_steps == 150
    tree = gym.make("ModBot-v0", body=modbot_gym.Body.parse("C[L:H0]"))
    assert tree.action_space.shape == (1,)


def test_unwrapped_exposes_mujoco_model_and_data():
    import mujoco

    env = gym.make("ModBot-Gecko-v0")
    assert isinstance(env.unwrapped.model, mujoco.MjModel)
    assert isinstance(env.unwrapped.data, mujoco.MjData)
    assert env.unwrapped.frame_skip == round(0.2 / env.unwrapped.physics.timestep)


def test_observation_layout_at_reset_and_after_steps():
    env = ModBotEnv(modbot_gym.SUITE_SPECS["gecko"], physics="fast")
    obs, info = env.reset(seed=0)
    n = env.num_hinges
    assert set(info) >= INFO_KEYS
    np.testing.assert_allclose(obs[: 3 * n], 0.0)
    np.testing.assert_allclose(obs[3 * n :], [1, 0, 0, 0])
    actions = sine_actions(n, 3)
    seen = []
    for a in actions:
        obs, *_ = env.step(a)
        seen.append(obs[:n].copy())
    # newest first: now, one and two control steps ago
    np.testing.assert_allclose(obs[n : 2 * n], seen[1])
    np.testing.assert_allclose(obs[2 * n : 3 * n], seen[0])
    np.testing.assert_allclose(np.linalg.norm(obs[3 * n :]), 1.0)
    hinges = env.data.qpos[env.hinge_qposadr]
    np.testing.assert_allclose(obs[:n], hinges)


def test_return_equals_final_displacement_over_a_paper_episode():
    env = gym.make("ModBot-Gecko-v0")  # paper physics: RK4, 0.0005 s
    env.reset(seed=0)
    actions = sine_actions(env.unwrapped.num_hinges, 150)
    total, steps = 0.0, 0
    for a in actions:
        _, reward, terminated, truncated, info = env.step(a)
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert steps == 150 and truncated and not terminated
    xy = np.array([info["x_position"], info["y_position"]])
    assert total == pytest.approx(np.linalg.norm(xy), abs=1e-12)
    assert info["distance_from_origin"] == pytest.approx(total, abs=1e-12)
    assert info["speed_cm_s"] == pytest.approx(100 * total / 30.0)
    assert env.unwrapped.data.time == pytest.approx(30.0)
    assert total > 0.05  # the gait moves the robot (m)


def test_same_seed_and_actions_give_the_same_observations():
    def rollout():
        env = gym.make("ModBot-Spider-v0", physics="fast", reset_noise_scale=0.1)
        obs, _ = env.reset(seed=123)
        out = [obs]
        for a in sine_actions(8, 20):
            out.append(env.step(a)[0])
        return np.array(out)

    first, second = rollout(), rollout()
    np.testing.assert_array_equal(first, second)
    env = gym.make("ModBot-Spider-v0", physics="fast", reset_noise_scale=0.1)
    other, _ = env.reset(seed=124)
    assert not np.array_equal(other, first[0])


def test_divergence_terminates_without_nan():
    # A stiff servo without a torque limit at a coarse explicit time step blows up at once.
    env = gym.make("ModBot-Gecko-v0", physics="paper", kp=1e6, timestep=0.01, integrator="euler")
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.ones(6, dtype=np.float32))
    assert terminated and not truncated
    assert info["diverged"] is True
    assert np.isfinite(obs).all() and np.isfinite(reward)
    assert all(np.isfinite(v) for v in info.values() if isinstance(v, float))
    assert info["distance_from_origin"] == 0.0 and info["speed_cm_s"] == 0.0


def test_a_diverged_episode_scores_zero():
    env = ModBotEnv("C[F:H0-B0,Bk:H0-B0]", physics="fast", torque_limit=math.inf)
    env.reset(seed=0)
    total = 0.0
    for a in sine_actions(2, 10):
        total += env.step(a)[1]
    assert total > 0
    env.model.actuator_gainprm[:, 0] = 1e9  # make the next step blow up
    env.model.actuator_biasprm[:, 1] = -1e9
    env.model.opt.integrator = 0  # Euler
    _, reward, terminated, _, info = env.step(np.ones(2))
    assert terminated and info["diverged"]
    assert total + reward == pytest.approx(0.0)


def test_actions_outside_the_box_are_clipped():
    env = ModBotEnv(modbot_gym.SUITE_SPECS["spider"], physics="fast")
    env.reset(seed=0)
    env.step(np.full(8, 5.0))
    np.testing.assert_allclose(env.data.ctrl, 1.0)


def test_bad_arguments_name_the_problem():
    with pytest.raises(ValueError, match="whole number of time steps"):
        ModBotEnv("C[F:H0]", timestep=0.003)
    with pytest.raises(ValueError, match="render_mode"):
        ModBotEnv("C[F:H0]", render_mode="ascii")
    with pytest.raises(modbot_gym.BodySpecError, match="position 4"):
        gym.make("ModBot-v0", body="C[F:Z0]")


def test_headless_rgb_render_is_not_blank():
    env = gym.make("ModBot-Spider-v0", render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # robot, floor and sky, not one flat colour
    # the tracking camera keeps the robot (its orange core) in view
    orange = (frame[..., 0] > 180) & (frame[..., 1] > 120) & (frame[..., 2] < 80)
    assert orange.sum() > 20
    env.close()


def test_human_rendering_without_a_display_is_a_clear_error(monkeypatch):
    # GLFW's failure to open a window would end the whole process, from C
    monkeypatch.setattr("sys.platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make("ModBot-Gecko-v0", render_mode="human")
    with pytest.raises(RuntimeError, match=r"no display .* render_mode='rgb_array'"):
        env.reset(seed=0)  # which renders, in human mode
    env.close()


def test_the_floor_has_no_shadow_speckles_far_from_the_light():
    # a shadow-casting light fixed at the origin once speckled the distant floor black
    env = gym.make("ModBot-Spider-v0", render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    env.unwrapped.data.qpos[0] = 3.0  # 3 m from the origin
    mujoco.mj_forward(env.unwrapped.model, env.unwrapped.data)
    horizon = env.render()[:80].astype(int).sum(axis=2)  # the top third: floor only
    assert horizon.min() > 3 * 100


def test_depth_and_rgbd_render_as_gymnasium_mujoco_envs_do():
    kwargs = {"width": 160, "height": 120}
    depth_env = gym.make("ModBot-Gecko-v0", render_mode="depth_array", **kwargs)
    depth_env.reset(seed=0)
    depth = depth_env.render()
    assert depth.shape == (120, 160) and depth.dtype == np.float32
    assert 0.1 < depth.min() < depth.max() < 50.0  # metres from the camera
    rgbd_env = gym.make("ModBot-Gecko-v0", render_mode="rgbd_tuple", **kwargs)
    rgbd_env.reset(seed=0)
    rgb, depth_too = rgbd_env.render()
    assert rgb.shape == (120, 160, 3) and rgb.dtype == np.uint8
    np.testing.assert_allclose(depth_too, depth, atol=1e-4)


def test_camera_choice_and_dt():
    kwargs = {"render_mode": "rgb_array", "width": 80, "height": 60}
    track = gym.make("ModBot-Gecko-v0", **kwargs)
    by_name = gym.make("ModBot-Gecko-v0", camera_name="track", **kwargs)
    by_id = gym.make("ModBot-Gecko-v0", camera_id=0, **kwargs)
    free = gym.make("ModBot-Gecko-v0", default_camera_config={"distance": 4.0}, **kwargs)
    frames = []
    for env in (track, by_name, by_id, free):
        env.reset(seed=0)
        frames.append(env.render())
    np.testing.assert_array_equal(frames[0], frames[1])
    np.testing.assert_array_equal(frames[0], frames[2])
    assert not np.array_equal(frames[0], frames[3])
    assert track.unwrapped.dt == pytest.approx(0.2)
    with pytest.raises(ValueError, match="no camera 'top'"):
        ModBotEnv("C[F:H0-B0]", camera_name="top")
    with pytest.raises(ValueError, match="not both"):
        ModBotEnv("C[F:H0-B0]", camera_name="track", camera_id=0)
    with pytest.raises(ValueError, match="no 'zoom'"):
        ModBotEnv("C[F:H0-B0]", default_camera_config={"zoom": 2})


def test_an_env_pickles_after_rendering_and_steps_the_same():
    env = gym.make("ModBot-Gecko-v0", render_mode="rgb_array", width=80, height=60)
    env.reset(seed=0)
    env.step(np.full(6, 0.3))
    env.render()
    copy = pickle.loads(pickle.dumps(env))
    a = env.step(np.full(6, -0.2))
    b = copy.step(np.full(6, -0.2))
    np.testing.assert_array_equal(a[0], b[0])
    assert copy.render().shape == (60, 80, 3)


def test_a_robot_flung_off_by_an_instability_counts_as_diverged():
    # linkin's hinge chains blow up under RK4 at 1 ms without the servo's armature, with
    # every number finite: the core leaves at far more than any gait's speed
    env = gym.make("ModBot-Linkin-v0", physics="paper", timestep=0.001)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.zeros(12, dtype=np.float32))
    assert terminated and info["diverged"]
    assert np.isfinite(env.unwrapped.data.qpos).all()  # finite, and still caught
    stable = gym.make("ModBot-Linkin-v0", physics="paper")  # the paper's 0.5 ms
    stable.reset(seed=0)
    assert not stable.step(np.zeros(12, dtype=np.float32))[4]["diverged"]


def test_observation_structure_and_hinge_addresses_describe_the_observation():
    env = ModBotEnv(modbot_gym.SUITE_SPECS["spider"], physics="fast")
    n = env.num_hinges
    assert list(env.observation_structure.values()) == [n, n, n, 4]
    assert sum(env.observation_structure.values()) == env.observation_space.shape[0]
    env.reset(seed=0)
    for a in sine_actions(n, 2):
        obs, *_ = env.step(a)
    parts = np.split(obs, np.cumsum(list(env.observation_structure.values()))[:-1])
    named = dict(zip(env.observation_structure, parts))
    np.testing.assert_array_equal(named["hinge_angles"], env.data.qpos[env.hinge_qposadr])
    np.testing.assert_array_equal(named["core_quaternion"], env.data.qpos[3:7])
    # the velocity addresses point at the same joints as the position addresses
    for i, (qadr, vadr) in enumerate(zip(env.hinge_qposadr, env.hinge_qveladr)):
        joint = env.model.joint(f"hinge{i}")
        assert (joint.qposadr[0], joint.dofadr[0]) == (qadr, vadr)
    batch = modbot_gym.env.observation(np.ones((2, 3, n)), np.zeros((2, 4)))
    assert batch.shape == (2, 3 * n + 4)


def test_observation_helpers_give_the_layout_and_read_it_back_for_numpy_and_torch():
    torch = pytest.importorskip("torch")
    n = 5
    assert (
        modbot_gym.env.observation_structure(n)
        == ModBotEnv("C[F:H0-H0-H0-H0-H0]").observation_structure
    )
    assert modbot_gym.env.observation_size(n) == 3 * n + 4
    history = np.arange(2 * 3 * n, dtype=float).reshape(2, 3, n) / 100
    quaternion = np.array([[1.0, 0.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]])
    obs = modbot_gym.env.observation(history, quaternion)
    angles, quat = modbot_gym.env.split_observation(obs, n)
    np.testing.assert_array_equal(angles, history.reshape(2, -1))
    np.testing.assert_array_equal(quat, quaternion)
    angles_t, quat_t = modbot_gym.env.split_observation(torch.as_tensor(obs[0]), n)
    np.testing.assert_array_equal(angles_t.numpy(), angles[0])
    np.testing.assert_array_equal(quat_t.numpy(), quaternion[0])


def test_speed_is_one_function_of_distance_and_time_for_floats_and_arrays():
    distance = np.array([0.0, 0.1234567, 3.3])
    seconds = np.array([30.0, 7.0, 0.2])
    expected = 100.0 * distance / seconds
    np.testing.assert_array_equal(modbot_gym.speed_cm_s(distance, seconds), expected)
    assert modbot_gym.speed_cm_s(0.1234567, 7.0) == expected[1]
    assert isinstance(modbot_gym.speed_cm_s(0.5, 30.0), float)
    assert modbot_gym.EPISODE_SECONDS == modbot_gym.MAX_EPISODE_STEPS / modbot_gym.CONTROL_FREQUENCY
    env = ModBotEnv(modbot_gym.SUITE_SPECS["gecko"])
    env.reset(seed=0)
    for action in sine_actions(env.num_hinges, 3):
        *_, info = env.step(action)
    assert info["speed_cm_s"] == modbot_gym.speed_cm_s(info["distance_from_origin"], env.data.time)


@pytest.mark.parametrize(
    ("kwargs", "error", "name"),
    [
        ({"timestep": 1e-300}, ValueError, "timestep"),
        ({"timestep": "0.001"}, TypeError, "timestep"),
        ({"integrator": 3}, TypeError, "integrator"),
        ({"physics": 1}, TypeError, "physics"),
        ({"kp": "5"}, TypeError, "kp"),
        ({"kp": float("nan")}, ValueError, "kp"),
        ({"kp": 0.0}, ValueError, "kp"),
        ({"kv": float("inf")}, ValueError, "kv"),
        ({"damping": -0.05}, ValueError, "damping"),
        ({"armature": -1.0}, ValueError, "armature"),
        ({"torque_limit": 0}, ValueError, "torque_limit"),
        ({"torque_limit": True}, TypeError, "torque_limit"),
        ({"self_collision": "no"}, TypeError, "self_collision"),
        ({"control_frequency": 0}, ValueError, "control_frequency"),
        ({"reset_noise_scale": -0.1}, ValueError, "reset_noise_scale"),
        ({"width": 0}, ValueError, "width"),
        ({"height": 480.5}, TypeError, "height"),
        ({"width": 10**6}, ValueError, "width"),
        ({"timestep": 0.5}, ValueError, "timestep"),
        ({"reset_noise_scale": 1e308}, ValueError, "reset_noise_scale"),
        ({"reset_noise_scale": 6.3}, ValueError, "reset_noise_scale"),
        ({"control_frequency": 0.001}, ValueError, "control_frequency"),
        ({"control_frequency": 0.005, "timestep": 0.0005}, ValueError, "control_frequency"),
        ({"kp": 1e308}, ValueError, "kp"),
        ({"kv": 1e7}, ValueError, "kv"),
        ({"damping": 1e308}, ValueError, "damping"),
        ({"armature": 1e308}, ValueError, "armature"),
        ({"stiffness": 1e308}, ValueError, "stiffness"),
        ({"root_stiffness": 1e308}, ValueError, "root_stiffness"),
        ({"root_damping": 1e308}, ValueError, "root_damping"),
        ({"core_density": 1e308}, ValueError, "core_density"),
        ({"torque_limit": 1e308}, ValueError, "torque_limit"),
        ({"camera_id": -5}, ValueError, "camera_id"),
        ({"camera_id": 1}, ValueError, "camera_id"),
        ({"camera_id": 0.0}, TypeError, "camera_id"),
        ({"camera_name": 0}, TypeError, "camera_name"),
        ({"default_camera_config": 5}, TypeError, "default_camera_config"),
        ({"default_camera_config": {"distance": "far"}}, TypeError, "default_camera_config"),
        ({"default_camera_config": {"distance": -1.0}}, ValueError, "default_camera_config"),
        ({"default_camera_config": {"azimuth": math.inf}}, ValueError, "default_camera_config"),
        ({"default_camera_config": {"lookat": [0, 0]}}, TypeError, "default_camera_config"),
        ({"default_camera_config": {"lookat": "abc"}}, TypeError, "default_camera_config"),
        ({"default_camera_config": {"trackbodyid": 1.5}}, TypeError, "default_camera_config"),
        ({"default_camera_config": {"trackbodyid": 99}}, ValueError, "default_camera_config"),
        ({"default_camera_config": {"zoom": 2}}, ValueError, "default_camera_config"),
    ],
)
def test_every_bad_keyword_argument_is_named_at_construction(kwargs, error, name):
    with pytest.raises(error, match=rf"^{name}(\['\w+'\])? must"):  # a dict's key too
        ModBotEnv("C[F:H0]", **kwargs)


def test_the_bounds_are_named_and_each_argument_at_its_bound_steps_without_an_error():
    # The largest value of each bound builds, resets and steps: it may diverge (a
    # terminated episode), never raise, and never give a NaN.
    with pytest.raises(ValueError, match=r"kp must be in \(0.0, 1e\+06\] N·m/rad"):
        ModBotEnv("C[F:H0]", kp=2e6)
    with pytest.raises(ValueError, match=r"reset_noise_scale must be in \[0.0, 6.28\d*\] rad"):
        ModBotEnv("C[F:H0]", reset_noise_scale=7.0)
    cheap = {"integrator": "euler", "timestep": 0.002}
    at_bound = [{name: high} for name, (high, _) in MAX_VALUES.items()]
    at_bound += [
        {"reset_noise_scale": MAX_RESET_NOISE},
        {"control_frequency": 1 / (MAX_FRAME_SKIP * 0.002), "physics": "fast"},  # 0.0025 Hz
        {"default_camera_config": {"distance": 1e6, "lookat": [1e6, -1e6, 0], "trackbodyid": 1}},
    ]
    for kwargs in at_bound:
        env = ModBotEnv("C[F:H0]", **({} if "physics" in kwargs else cheap), **kwargs)
        obs, _ = env.reset(seed=0)
        if "control_frequency" not in kwargs:  # one step of 400 s is 200 000 MuJoCo steps
            obs, reward, *_ = env.step(np.ones(1))
            assert np.isfinite(reward), kwargs
        assert env.frame_skip <= MAX_FRAME_SKIP and np.isfinite(obs).all(), kwargs


def test_an_action_of_the_wrong_shape_is_refused_naming_both_shapes():
    env = ModBotEnv("C[F:H0-B0,Bk:H0-B0,L:H0]", physics="fast")  # 3 hinges
    env.reset(seed=0)
    for bad in (np.zeros((3, 1)), np.zeros(4), np.zeros((1, 3)), 0.5):
        with pytest.raises(ValueError, match=r"shape \(3,\)"):
            env.step(bad)
    env.step(np.zeros(3))  # the right shape still steps


def test_step_before_reset_is_refused():
    env = ModBotEnv("C[F:H0]", physics="fast")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(1))


def test_observations_stay_inside_the_observation_space():
    # Start angles of up to 4 rad lie beyond pi, the space's bound; so may a hinge after a
    # coarse step (implicitfast at 0.05 s): the observation is clipped to the space.
    env = ModBotEnv(
        modbot_gym.SUITE_SPECS["spider"],
        integrator="implicitfast",
        timestep=0.05,
        reset_noise_scale=4.0,
    )
    obs, _ = env.reset(seed=1)
    assert np.abs(env.data.qpos[7:]).max() > np.pi and env.observation_space.contains(obs)
    rng = np.random.default_rng(0)
    for _ in range(50):
        obs, _, terminated, _, _ = env.step(rng.choice([-1.0, 1.0], 8).astype(np.float32))
        assert env.observation_space.contains(obs)
        if terminated:
            break
