"""MuJoCo models of body trees, built in code with :class:`mujoco.MjSpec`.

The numbers are the v1 modules of Revolve2, the framework the paper's experiments ran
in (lengths in m, masses in kg, angles in rad). Each rigid part of the robot is one
MuJoCo body: the core with everything fixed to it (bricks, the frames of the hinges
that hang on it), and one body per hinge holding its two servo boxes and whatever is
fixed beyond it. MuJoCo body ``hinge{i}``,
joint ``hinge{i}`` and actuator ``hinge{i}`` belong to ``body.hinges[i]``.

What the model is built under, a :class:`~modbot_gym.physics.Physics` (the servos, the
joints' springs and damping, how the core is weighed, the integrator and time step) and
its presets, is :mod:`modbot_gym.physics`'s; its names (``Physics``,
``PHYSICS_PRESETS``, ``DEFAULT_PHYSICS``, ``resolve_physics``, the ``SERVO_*`` and
``AS_RUN_*`` constants) are importable from here too, where they were first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from modbot_gym.body import FACE_YAW, Body, Module, check_limits

# Re-exported: the physics' names were defined here before modbot_gym.physics held them.
from modbot_gym.physics import (  # noqa: F401
    AS_RUN_CPG_DAMPING,
    AS_RUN_DENSITY,
    AS_RUN_STIFFNESS,
    DEFAULT_PHYSICS,
    HINGE_DAMPING,
    PHYSICS_PRESETS,
    SERVO_ARMATURE,
    SERVO_KP,
    SERVO_KV,
    SERVO_RATED_TORQUE,
    Physics,
    resolve_physics,
)

__all__ = ["build_model", "build_spec", "diverged"]

# ---------------------------------------------------------------- module geometry (m, kg)
CORE_SIZE = (0.089, 0.089, 0.0603)
CORE_MASS = 0.250
CORE_FACE_OFFSET = 0.0445
BRICK_SIZE = (0.06288625, 0.06288625, 0.0603)
BRICK_MASS = 0.030
BRICK_OFFSET = 0.0314431  # centre from the face it hangs on, and from centre to its faces
HINGE_FRAME = ((0.018, 0.053, 0.0165891), 0.011, 0.009)  # size, mass, centre along x
HINGE_SERVO1 = ((0.0583, 0.0512, 0.020), 0.058, 0.052525)
HINGE_SERVO2 = ((0.002, 0.053, 0.053), 0.020, 0.082675)
HINGE_AXIS = 0.034525
HINGE_SLOT = 0.083675
#: Joint range of every hinge, rad (60 degrees).
JOINT_RANGE = 1.047197551
#: MuJoCo's bound on any state value (mjMAXVAL).
MAX_VALUE = 1e10
#: MuJoCo's arena (its stack, contacts and constraints) for a body of G geoms, bytes:
#: ARENA_BYTES + ARENA_BYTES_PER_GEOM_PAIR * G**2. The collision phase needs about 310
#: bytes per geom pair (measured: a 100-hinge chain of 301 geoms asked for 28 MB on its
#: first step and died, "mj_stackAlloc: out of memory", in MuJoCo's default arena of
#: 20 MB); 512 leaves headroom, and the 16 MiB base what a walking 64-module body uses
#: (under 3 MB) many times over. The spider gets 16.5 MiB, about MuJoCo's default.
ARENA_BYTES = 16 << 20
ARENA_BYTES_PER_GEOM_PAIR = 512
#: A core faster than this (m/s) has been thrown by an instability, not by a gait: these
#: robots walk at cm/s, and even falling from 1 m the core reaches only 4.4 m/s.
MAX_CORE_SPEED = 10.0

#: MuJoCo's integrator of each name of :data:`~modbot_gym.physics.INTEGRATORS`.
_INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


# ------------------------------------------------------------------ rigid transforms
def _yaw(deg: float) -> np.ndarray:
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _roll(deg: float) -> np.ndarray:
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _quat(rot: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
    return quat


@dataclass
class _Frame:
    """A frame relative to the MuJoCo body it lies in, and relative to the world at q = 0."""

    body: mujoco.MjsBody
    pos: np.ndarray
    rot: np.ndarray
    world_pos: np.ndarray
    world_rot: np.ndarray

    def moved(self, offset: np.ndarray, turn: np.ndarray | None = None) -> _Frame:
        turn = np.eye(3) if turn is None else turn
        return _Frame(
            self.body,
            self.pos + self.rot @ offset,
            self.rot @ turn,
            self.world_pos + self.world_rot @ offset,
            self.world_rot @ turn,
        )


class _Builder:
    def __init__(
        self, spec: mujoco.MjSpec, physics: Physics, *, kp: float, kv: float, self_collision: bool
    ):
        self.spec = spec
        self.physics = physics
        self.kp, self.kv = kp, kv
        self.self_collision = self_collision
        self.lowest = np.inf  # lowest point of any geom at q = 0, with the core at z = 0
        self.num_hinges = 0

    def box(self, frame: _Frame, size, mass: float, centre: float, name: str, rgba) -> None:
        half = np.asarray(size, dtype=float) / 2
        if self.physics.core_density is not None and frame.body.name == "core":
            mass = self.physics.core_density * float(np.prod(size))
        at = frame.moved(np.array([centre, 0.0, 0.0]))
        geom = frame.body.add_geom()
        geom.name = name
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = half
        geom.pos = at.pos
        geom.quat = _quat(at.rot)
        geom.mass = mass
        geom.rgba = rgba
        if not self.self_collision:
            # Robot geoms then touch only the floor: (contype & floor's conaffinity).
            geom.contype, geom.conaffinity = 1, 0
        extent = at.world_pos[2] - np.abs(at.world_rot[2]) @ half
        self.lowest = min(self.lowest, float(extent))

    def module(self, module: Module, frame: _Frame, path: str) -> None:
        if module.kind == "core":
            self.box(frame, CORE_SIZE, CORE_MASS, 0.0, path, (0.95, 0.75, 0.1, 1))
            for face, child in module.children:
                slot = _yaw(FACE_YAW[face]) @ np.array([CORE_FACE_OFFSET, 0.0, 0.0])
                self.child(child, frame, face, slot, path)
        elif module.kind == "brick":
            self.box(frame, BRICK_SIZE, BRICK_MASS, BRICK_OFFSET, path, (0.2, 0.45, 0.85, 1))
            centre = frame.moved(np.array([BRICK_OFFSET, 0.0, 0.0]))
            for face, child in module.children:
                slot = _yaw(FACE_YAW[face]) @ np.array([BRICK_OFFSET, 0.0, 0.0])
                self.child(child, centre, face, slot, path)
        else:
            self.hinge(module, frame, path)

    def child(self, child: Module, frame: _Frame, face: str, slot: np.ndarray, path: str):
        turn = _yaw(FACE_YAW[face]) @ _roll(child.rotation)
        self.module(child, frame.moved(slot, turn), f"{path}.{face}")

    def hinge(self, module: Module, frame: _Frame, path: str) -> None:
        size, mass, centre = HINGE_FRAME
        self.box(frame, size, mass, centre, f"{path}/frame", (0.3, 0.3, 0.3, 1))
        index = self.num_hinges
        self.num_hinges += 1
        name = f"hinge{index}"
        body = frame.body.add_body()
        body.name = name
        body.pos = frame.pos
        body.quat = _quat(frame.rot)
        joint = body.add_joint()
        joint.name = name
        joint.type = mujoco.mjtJoint.mjJNT_HINGE
        joint.pos = [HINGE_AXIS, 0.0, 0.0]
        joint.axis = [0.0, 1.0, 0.0]
        joint.range = [-JOINT_RANGE, JOINT_RANGE]
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.damping = [self.physics.damping, 0.0, 0.0]  # linear term only
        joint.stiffness = [self.physics.stiffness, 0.0, 0.0]  # towards the start angle 0
        joint.armature = self.physics.armature
        local = _Frame(body, np.zeros(3), np.eye(3), frame.world_pos, frame.world_rot)
        for part, label in ((HINGE_SERVO1, "servo1"), (HINGE_SERVO2, "servo2")):
            psize, pmass, pcentre = part
            self.box(local, psize, pmass, pcentre, f"{path}/{label}", (0.85, 0.3, 0.25, 1))
        actuator = self.spec.add_actuator()
        actuator.name = name
        actuator.target = name
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.set_to_position(kp=self.kp, kv=self.kv)
        actuator.ctrlrange = [-JOINT_RANGE, JOINT_RANGE]
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        if self.physics.torque_limit < math.inf:
            limit = self.physics.torque_limit
            actuator.forcerange = [-limit, limit]
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        child = module.child("F")
        if child is not None:
            slot = local.moved(np.array([HINGE_SLOT, 0.0, 0.0]), _roll(child.rotation))
            self.module(child, slot, f"{path}.F")


def _add_robot(
    spec: mujoco.MjSpec,
    body: Body,
    physics: Physics,
    *,
    kp: float,
    kv: float,
    self_collision: bool,
) -> float:
    core = spec.worldbody.add_body()
    core.name = "core"
    root_joint = core.add_freejoint()
    root_joint.name = "root"
    # A free joint's spring pulls towards where the body starts (its qpos0): here the
    # start position, with the core on the floor, and the start orientation.
    root_joint.stiffness = [physics.root_stiffness, 0.0, 0.0]
    root_joint.damping = [physics.root_damping, 0.0, 0.0]
    builder = _Builder(spec, physics, kp=kp, kv=kv, self_collision=self_collision)
    root = _Frame(core, np.zeros(3), np.eye(3), np.zeros(3), np.eye(3))
    builder.module(body.root, root, "C")
    height = -builder.lowest
    core.pos = [0.0, 0.0, height]
    spot = core.add_light()  # the shadows' light (see _add_fill_light)
    spot.name = "spot"
    spot.mode = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    spot.type = mujoco.mjtLightType.mjLIGHT_SPOT
    spot.pos = [0.0, 0.0, 4.0]
    spot.dir = [0.0, 0.0, -1.0]
    spot.cutoff = 60.0
    spot.diffuse = [0.55, 0.55, 0.55]
    camera = core.add_camera()
    camera.name = "track"
    camera.mode = mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    eye = np.array([0.55, -0.75, 0.55])
    z = eye / np.linalg.norm(eye)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    camera.pos = eye
    camera.quat = _quat(np.column_stack([x, np.cross(z, x), z]))
    return height


def build_spec(
    body: Body | str,
    *,
    physics: str | Physics = DEFAULT_PHYSICS,
    timestep: float | None = None,
    integrator: str | None = None,
    kp: float = SERVO_KP,
    kv: float = SERVO_KV,
    self_collision: bool = True,
    **model: float | None,
) -> mujoco.MjSpec:
    """The MjSpec of a body on a flat floor.

    Args:
        body: a :class:`~modbot_gym.body.Body` or its one-line spec.
        physics: a preset name of :data:`PHYSICS_PRESETS`, or a :class:`Physics`.
        timestep: overrides the preset's time step, s.
        integrator: overrides the preset's integrator.
        kp: position gain of each hinge servo, N·m/rad.
        kv: velocity gain of each servo, N·m·s/rad (its target velocity is always 0).
        self_collision: whether parts of the robot collide with each other (MuJoCo
            never collides a body with its parent); if False, only with the floor.
        **model: overrides of the preset's model fields (:class:`Physics`: ``damping``,
            ``armature``, ``torque_limit``, ``stiffness``, ``root_stiffness``,
            ``root_damping``, ``core_density``); None keeps the preset's.
    """
    if isinstance(body, str):
        body = Body.parse(body)
    check_limits(body.root)  # a Body made any other way is held to the same limits
    setting = resolve_physics(physics, timestep=timestep, integrator=integrator, **model)
    spec = mujoco.MjSpec()
    spec.modelname = "modbot"
    _set_options(spec, setting)
    _add_floor(spec)
    _add_fill_light(spec)
    _add_robot(spec, body, setting, kp=kp, kv=kv, self_collision=self_collision)
    spec.memory = ARENA_BYTES + ARENA_BYTES_PER_GEOM_PAIR * len(spec.geoms) ** 2
    return spec


def _set_options(spec: mujoco.MjSpec, setting: Physics) -> None:
    """The compiler's units and the integration: time step, integrator, gravity."""
    spec.compiler.degree = False  # every angle here is in rad
    spec.option.timestep = setting.timestep
    spec.option.integrator = _INTEGRATORS[setting.integrator]
    spec.option.gravity = [0.0, 0.0, -9.81]
    # A blown-up simulation must stay visible (see diverged), not restart silently.
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET


def _add_floor(spec: mujoco.MjSpec) -> None:
    """The floor: a plane under a checked grid, and the model's extent."""
    texture = spec.add_texture()
    texture.name = "grid"
    texture.type = mujoco.mjtTexture.mjTEXTURE_2D
    texture.builtin = mujoco.mjtBuiltin.mjBUILTIN_CHECKER
    texture.rgb1 = [0.82, 0.84, 0.86]
    texture.rgb2 = [0.7, 0.72, 0.75]
    texture.width = texture.height = 256
    material = spec.add_material()
    material.name = "grid"
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    # The floor is drawn 100 m across, with a check of 0.5 m, so that a 30 s episode
    # never walks off it in a video (the plane collides everywhere, whatever its size).
    # The model's extent, which MuJoCo reckons from the plane too and by which it
    # scales cameras, clipping and shadows, stays at 2.0 m, what it reckoned for the 20 m
    # floor the model once had (for all robots of the suite but the snake, 2.19).
    material.texrepeat = [100, 100]
    floor = spec.worldbody.add_geom()
    floor.name = "floor"
    floor.type = mujoco.mjtGeom.mjGEOM_PLANE
    floor.size = [50.0, 50.0, 0.05]
    floor.material = "grid"
    spec.stat.extent = 2.0


def _add_fill_light(spec: mujoco.MjSpec) -> None:
    """The world's light: a shadowless directional fill for the whole floor.

    The shadows come from the spot light that follows the core (:func:`_add_robot`): a
    shadow-casting directional light fixed at the origin speckled the distant floor with
    black shadow-map artefacts.
    """
    light = spec.worldbody.add_light()
    light.pos = [0.0, 0.0, 3.0]
    light.dir = [0.0, 0.0, -1.0]
    light.type = mujoco.mjtLightType.mjLIGHT_DIRECTIONAL
    light.castshadow = False
    light.diffuse = [0.3, 0.3, 0.3]


def diverged(qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray | bool:
    """Whether a state (or each row of a batch of states) has blown up.

    A state has diverged when any value is NaN, Inf or beyond MuJoCo's own bound
    ``mjMAXVAL`` (1e10), or when the core moves faster than :data:`MAX_CORE_SPEED`: an
    explicit integrator at too coarse a step can fling a robot off at hundreds of m/s
    with every number still finite. The models disable MuJoCo's automatic reset on
    instability, so a NaN stays a NaN; the environment and the batched evaluator both
    check after every control step and stop there.

    ``qpos`` and ``qvel`` are those of a ModBot model: the core's free joint first.
    """
    qpos, qvel = np.asarray(qpos), np.asarray(qvel)
    bad = (~(np.abs(qpos) <= MAX_VALUE)).any(axis=-1) | (~(np.abs(qvel) <= MAX_VALUE)).any(axis=-1)
    bad |= ~(np.linalg.norm(qvel[..., :3], axis=-1) <= MAX_CORE_SPEED)
    return bad if bad.ndim else bool(bad)


def build_model(body: Body | str, **kwargs) -> mujoco.MjModel:
    """Compile :func:`build_spec`; the keyword arguments are the same."""
    return build_spec(body, **kwargs).compile()
