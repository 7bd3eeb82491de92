import math

import mujoco
import mujoco.batch
import numpy as np
import pytest

from modbot_gym.body import MAX_DEPTH, Body, BodySpecError, brick, core
from modbot_gym.env import ModBotEnv
from modbot_gym.model import (
    BRICK_MASS,
    CORE_MASS,
    DEFAULT_PHYSICS,
    PHYSICS_PRESETS,
    SERVO_ARMATURE,
    SERVO_RATED_TORQUE,
    Physics,
    build_model,
    build_spec,
    diverged,
    resolve_physics,
)
from zoo import load_suite

SUITE = load_suite()
HINGE_MASS = 0.011 + 0.058 + 0.020


@pytest.mark.parametrize("name", sorted(SUITE))
def test_total_mass_is_the_sum_of_nominal_module_masses(name):
    body = Body.parse(SUITE[name])
    kinds = [m.kind for m in body.modules.values()]
    nominal = CORE_MASS + BRICK_MASS * kinds.count("brick") + HINGE_MASS * kinds.count("hinge")
    model = build_model(body)
    assert model.body_mass.sum() == pytest.approx(nominal, abs=1e-9)
    # The core's own mass is its nominal 0.25 kg plus what is fixed to it, not the
    # density-1000 value (0.478 kg) of the paper's loader.
    assert model.body("core").mass[0] < 0.478


@pytest.mark.parametrize("name", ["gecko", "babyb", "snake"])
def test_start_pose_puts_the_lowest_point_on_the_floor(name):
    model = build_model(SUITE[name])
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    lowest = np.inf
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0:
            continue
        rot = data.geom_xmat[g].reshape(3, 3)
        lowest = min(lowest, data.geom_xpos[g][2] - np.abs(rot[2]) @ model.geom_size[g])
    assert lowest == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(data.qpos[3:7], [1, 0, 0, 0])


def test_gecko_core_starts_at_the_documented_height():
    model = build_model(SUITE["gecko"])
    assert model.qpos0[2] == pytest.approx(0.03015)


def test_joints_and_actuators_follow_the_body_hinge_order():
    body = Body.parse(SUITE["spider"])
    model = build_model(body)
    assert model.nu == body.num_hinges == 8
    names = [model.joint(j).name for j in range(1, model.njnt)]
    assert names == [f"hinge{i}" for i in range(8)]
    # hinge i hangs where body.hinges[i] says: the first hinge is on the core's front.
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.xanchor[model.joint("hinge0").id][0] > 0.04  # +x: the front face
    assert data.xanchor[model.joint("hinge2").id][1] < -0.04  # -y: the right face


def test_servo_and_hinge_constants():
    model = build_model(SUITE["gecko"], kp=5.0, kv=0.05, damping=0.05)
    np.testing.assert_allclose(model.actuator_gainprm[:, 0], 5.0)
    np.testing.assert_allclose(model.actuator_biasprm[:, 1:3], [[-5.0, -0.05]] * 6)
    np.testing.assert_allclose(model.dof_damping[6:], 0.05)
    np.testing.assert_allclose(model.dof_damping[:6], 0.0)  # no damping on the free joint
    np.testing.assert_allclose(model.jnt_range[1:], [[-1.047197551, 1.047197551]] * 6)
    # the paper's runners put a spring on every joint; this model has none
    assert not model.jnt_stiffness.any()


def test_presets_name_the_servo_model_and_the_integration():
    assert PHYSICS_PRESETS["paper"] == Physics("rk4", 0.0005, armature=0.0, torque_limit=math.inf)
    assert PHYSICS_PRESETS["revolve2"] == Physics("rk4", 0.001, armature=0.002)
    fast = PHYSICS_PRESETS["fast"]
    assert (fast.armature, fast.torque_limit) == (SERVO_ARMATURE, SERVO_RATED_TORQUE)
    assert DEFAULT_PHYSICS == "paper"  # fast's torque limit changes the study's verdict
    model = build_model(SUITE["gecko"], physics="revolve2")
    assert model.opt.timestep == 0.001
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_allclose(model.dof_armature[6:], 0.002)
    assert not model.actuator_forcelimited.any()
    model = build_model(SUITE["gecko"], physics="fast")  # the real servo
    np.testing.assert_allclose(model.dof_armature[6:], SERVO_ARMATURE)
    np.testing.assert_allclose(
        model.actuator_forcerange, [[-SERVO_RATED_TORQUE, SERVO_RATED_TORQUE]] * 6
    )
    model = build_model(SUITE["gecko"])  # the default: the paper's servo
    np.testing.assert_allclose(model.dof_armature[6:], 0.0)
    assert not model.actuator_forcelimited.any()


def test_integration_overrides_never_change_the_model():
    model = build_model(SUITE["gecko"], physics="fast", timestep=0.0005, integrator="rk4")
    assert model.opt.timestep == 0.0005
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    np.testing.assert_allclose(model.dof_armature[6:], SERVO_ARMATURE)
    assert model.actuator_forcelimited.all()
    paper = resolve_physics("paper", integrator="implicitfast")
    assert paper == Physics("implicitfast", 0.0005)
    assert PHYSICS_PRESETS["fast"].with_integration(timestep=0.001).armature == SERVO_ARMATURE


def test_servo_model_overrides():
    unlimited = build_model(SUITE["gecko"], physics="fast", torque_limit=math.inf)
    assert not unlimited.actuator_forcelimited.any()
    assert resolve_physics("paper", armature=0.001).armature == 0.001


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"physics": "ludicrous"}, "unknown physics preset 'ludicrous'"),
        ({"integrator": "verlet"}, "unknown integrator 'verlet'"),
        ({"timestep": -0.001}, "timestep must be in"),
    ],
)
def test_bad_physics_names_the_setting(kwargs, message):
    with pytest.raises(ValueError, match=message):
        build_model(SUITE["gecko"], **kwargs)


def test_torque_limit_is_optional():
    assert not build_model(SUITE["gecko"], physics="paper").actuator_forcelimited.any()
    limited = build_model(SUITE["gecko"], physics="paper", torque_limit=0.948013269)
    np.testing.assert_allclose(limited.actuator_forcerange[:, 1], 0.948013269)


LARGEST = {
    "deepest chain": "C[F:" + "-".join(["H90"] * MAX_DEPTH) + "]",
    "most modules": "C[F:" + "-".join(["H90"] * 31) + ",Bk:" + "-".join(["H90"] * 32) + "]",
}


@pytest.mark.parametrize("spec", LARGEST.values(), ids=LARGEST)
def test_the_largest_allowed_bodies_build_and_step_alone_and_in_mujoco_batch(spec):
    # A 100-module chain used to die on its first step: "mj_stackAlloc: out of memory".
    env = ModBotEnv(spec, physics="revolve2")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(3):
        obs, _, terminated, _, _ = env.step(rng.uniform(-1, 1, env.num_hinges).astype(np.float32))
        assert np.isfinite(obs).all() and not terminated
    batch = mujoco.batch.Batch(env.model, nsim=2, nthread=1)
    batch.reset()
    qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
    for _ in range(3):
        ctrl[:] = rng.uniform(-1, 1, ctrl.shape)
        batch.step(nstep=env.frame_skip)
    assert not diverged(qpos, qvel).any()


def test_the_builder_enforces_the_body_limits_too():
    deep = brick(0)
    for _ in range(MAX_DEPTH + 1):
        deep = brick(0, F=deep)
    body = object.__new__(Body)  # a Body that skipped its own checks
    object.__setattr__(body, "root", core(F=deep))
    with pytest.raises(BodySpecError, match="MAX_DEPTH"):
        build_spec(body)


# ------------------------------------------------------- the paper's runs as its code ran them
def _volume(size) -> float:
    return float(np.prod(size))


def test_as_run_weighs_the_cores_rigid_body_at_the_loaders_density():
    from modbot_gym.model import BRICK_SIZE, CORE_SIZE, HINGE_FRAME

    # gecko: the core carries the frames of its three hinges and nothing else
    model = build_model(SUITE["gecko"], physics="as-run")
    frame = 1000 * _volume(HINGE_FRAME[0])
    assert model.body("core").mass[0] == pytest.approx(1000 * _volume(CORE_SIZE) + 3 * frame)
    assert 1000 * _volume(CORE_SIZE) == pytest.approx(0.4776, abs=1e-4)  # not 0.250
    assert 1000 * _volume(BRICK_SIZE) == pytest.approx(0.2385, abs=1e-4)  # not 0.030
    nominal = build_model(SUITE["gecko"])
    # only the core's rigid body changes: every hinge body keeps its nominal mass
    np.testing.assert_allclose(model.body_mass[2:], nominal.body_mass[2:])
    # blokky's core carries a brick: it weighs 0.2385 kg, not 0.030
    blokky = build_model(SUITE["blokky"], core_density=1000.0)
    gain = blokky.body("core").mass[0] - build_model(SUITE["blokky"]).body("core").mass[0]
    assert gain > 0.2385 - BRICK_MASS


def test_as_run_springs_pull_the_core_back_to_its_start_pose():
    model = build_model(SUITE["gecko"], physics="as-run")
    np.testing.assert_allclose(model.jnt_stiffness, 1.0)  # the free joint and every hinge
    np.testing.assert_allclose(model.dof_damping[:6], 0.0)
    np.testing.assert_allclose(model.dof_damping[6:], 0.05)  # the ANN and PPO runs'
    data = mujoco.MjData(model)
    data.qpos[0] += 2.0  # 2 m along x
    data.qpos[model.jnt_qposadr[model.joint("hinge0").id]] = 0.5
    mujoco.mj_forward(model, data)
    assert data.qfrc_spring[0] == pytest.approx(-2.0)  # 1 N/m
    assert data.qfrc_spring[6] == pytest.approx(-0.5)  # 1 N·m/rad on hinge0
    cpg = build_model(SUITE["gecko"], physics="as-run-cpg")
    np.testing.assert_allclose(cpg.dof_damping, 1.0)  # every joint, the free joint too


@pytest.mark.parametrize(
    ("field", "value", "check"),
    [
        ("stiffness", 1.0, lambda m: m.jnt_stiffness[1:].all() and m.jnt_stiffness[0] == 0),
        (
            "root_stiffness",
            1.0,
            lambda m: m.jnt_stiffness[0] == 1 and not m.jnt_stiffness[1:].any(),
        ),
        ("root_damping", 1.0, lambda m: (m.dof_damping[:6] == 1).all()),
        ("damping", 1.0, lambda m: (m.dof_damping[6:] == 1).all() and not m.dof_damping[:6].any()),
        ("core_density", 1000.0, lambda m: m.body("core").mass[0] > 0.478),
    ],
)
def test_each_artefact_switches_on_alone(field, value, check):
    env = ModBotEnv(SUITE["gecko"], **{field: value})
    assert check(env.model)
    paper = PHYSICS_PRESETS["paper"]
    assert env.physics == Physics(paper.integrator, paper.timestep, **{field: value})


def test_a_study_made_before_the_artefacts_keeps_its_physics_settings():
    # study databases store Physics.to_dict(); it must not change for the old presets
    assert PHYSICS_PRESETS["paper"].to_dict() == {
        "integrator": "rk4",
        "timestep": 0.0005,
        "armature": 0.0,
        "torque_limit": math.inf,
    }
    assert PHYSICS_PRESETS["as-run"].to_dict()["core_density"] == 1000.0


def test_an_unknown_or_bad_model_field_is_named():
    with pytest.raises(TypeError, match="springiness"):
        resolve_physics("paper", springiness=1.0)
    with pytest.raises(ValueError, match="root_damping"):
        resolve_physics("paper", root_damping=-1.0)
    with pytest.raises(ValueError, match="core_density"):
        ModBotEnv(SUITE["gecko"], core_density=0.0)
