"""The Gymnasium environment of one modular robot walking on a flat floor.

:class:`ModBotEnv` checks its arguments (:mod:`modbot_gym.arguments`), builds its
model (:mod:`modbot_gym.model`, under a :mod:`modbot_gym.physics` preset), and steps,
resets and renders it; its spaces, observation and info are those every form of the
environment shares (:mod:`modbot_gym.spaces`, whose names are importable from here too).
The module is over 400 lines for one reason: the class's docstring, about 150 of them,
is the environment's manual, kept whole beside the code it describes.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from modbot_gym._opengl import has_display
from modbot_gym.arguments import frame_skip as control_frame_skip
from modbot_gym.arguments import validate_env_kwargs
from modbot_gym.body import Body
from modbot_gym.model import build_model, diverged
from modbot_gym.physics import DEFAULT_PHYSICS, SERVO_KP, SERVO_KV, Physics, resolve_physics

# Re-exported: the observation's and the info's functions were defined here before
# modbot_gym.spaces held them.
from modbot_gym.spaces import (  # noqa: F401
    action_space,
    observation,
    observation_size,
    observation_space,
    observation_structure,
    split_observation,
    step_info,
)
from modbot_gym.task import CONTROL_FREQUENCY

__all__ = ["CORE_QUATERNION", "CORE_XY", "UNSTABLE_WARNINGS", "ModBotEnv"]

#: MuJoCo warnings that mean the simulation blew up.
UNSTABLE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
)
#: Where the core's xy position and orientation quaternion (w, x, y, z) lie in ``qpos``:
#: every ModBot model's first joint is the core's free joint.
CORE_XY = slice(0, 2)
CORE_QUATERNION = slice(3, 7)


class ModBotEnv(gym.Env):
    r"""A modular robot of the paper's test suite learning to walk.

    The robot is built from a body tree (:mod:`modbot_gym.body`) as a MuJoCo model
    (:mod:`modbot_gym.model`). Its N hinges are position servos; the task is to get the
    core as far from its start point as possible in 30 s.

    ## Action space

    ``Box(-1, 1, (N,), float32)``: one target angle per hinge, rad, held for one
    control period (0.2 s at the default 5 Hz). Values outside [-1, 1] are clipped; an
    action of any other shape than (N,) raises ``ValueError``, and ``step`` before the
    first ``reset`` raises ``gymnasium.error.ResetNeeded``.
    Hinge ``i`` is ``body.hinges[i]``: depth-first from the core, faces in the order
    F, R, Bk, L (core) and F, R, L (brick).

    ## Observation space

    ``Box(-high, high, (3N + 4,), float64)`` with ``high`` = pi for angles, 1 for the
    quaternion:

    ===============  ==========================================================  =====
    index            observation                                                 unit
    ===============  ==========================================================  =====
    0 .. N-1         hinge angles now                                            rad
    N .. 2N-1        hinge angles one control step ago (zeros before the start)  rad
    2N .. 3N-1       hinge angles two control steps ago (zeros before the start) rad
    3N .. 3N+3       core orientation quaternion (w, x, y, z)
    ===============  ==========================================================  =====

    No velocities, no normalisation (the paper's setting). ``env.observation_structure``
    gives the size of each part, in order, as Gymnasium's MuJoCo environments do; the
    hinges' addresses in ``data.qpos`` and ``data.qvel`` are ``env.hinge_qposadr`` and
    ``env.hinge_qveladr``. Observations are clipped to the space: the joint limits are
    soft, and a coarse step can carry a hinge past pi.

    ## Rewards

    ``reward = d_t - d_{t-1}``, the increase of the core's xy distance from its start
    point over the control step, m. The return of an episode is therefore its final xy
    displacement, and ``info["speed_cm_s"]`` at the end is the paper's fitness.

    ## Starting state

    At the origin, identity orientation, every hinge at 0, the lowest point of the body
    on the floor, at rest. With ``reset_noise_scale > 0`` the hinge angles start
    uniformly within +-``reset_noise_scale`` rad (seeded by ``reset(seed=...)``).

    ## Episode end

    ``gym.make`` truncates at ``max_episode_steps`` = 150 control steps (30 s at 5 Hz).
    The episode terminates only if the simulation diverges (NaN or Inf, or a MuJoCo
    instability warning): then ``terminated=True``, ``info["diverged"] = True``, the
    observation and positions are the last finite ones, and the reward is ``-d_{t-1}``,
    so that the return of a diverged episode (and its ``distance_from_origin`` and
    ``speed_cm_s``) is 0: an evaluation that blew up never ranks above one that stood
    still. No NaN ever reaches the caller.

    ## Physics

    The default preset, ``"paper"``, is the paper's own model: position servos with no
    rotor inertia and no torque limit, integrated by RK4 at 0.5 ms. ``physics="fast"``
    models the real servo instead: the armature its gearbox reflects onto the hinge
    (0.002 kg·m²) and its rated torque as a limit (0.948 N·m), integrated by implicitfast
    at 2 ms, the cheapest integration that agrees with RK4 at 0.25 ms of the same model on
    all 20 robots (``benchmarks/convergence.py``); an evaluation costs about a tenth of
    one under ``"paper"`` (``benchmarks/cost_table.py``). It is a different task, not a
    cheaper copy: the torque limit takes away the super-rated torque that learned
    closed-loop controllers exploit under ``"paper"``, and with it the order of the
    paper's frameworks on most robots (``benchmarks/preset_study.py``; ``docs/preset-check.md`` has
    the figures). ``physics="as-run"`` is the model the paper's code ran its ANN and PPO
    runs on (springs on every joint, the core weighed at 1000 kg/m³), ``"as-run-cpg"``
    that of its CPG runs (a damping of 1 on every joint too); each artefact is also an
    argument of its own (``stiffness``, ``root_stiffness``, ``root_damping``,
    ``core_density``, ``damping``). See :data:`~modbot_gym.physics.PHYSICS_PRESETS`.

    ## Arguments

    ======================  ===========  ===========================================
    argument                default      meaning
    ======================  ===========  ===========================================
    ``body``                (required)   a :class:`~modbot_gym.body.Body` or its one-line spec
    ``physics``             ``"paper"``  a preset of :data:`~modbot_gym.physics.PHYSICS_PRESETS`
    ``timestep``            preset       MuJoCo time step, s
    ``integrator``          preset       ``"rk4"``, ``"euler"``, ``"implicit"``, ``"implicitfast"``
    ``control_frequency``   5.0          control steps per simulated second, Hz
    ``kp``                  5.0          servo position gain, N·m/rad
    ``kv``                  0.05         servo velocity gain, N·m·s/rad
    ``damping``             preset       hinge damping, N·m·s/rad (0.05; 1 in ``"as-run-cpg"``)
    ``armature``            preset       hinge armature, kg·m²
    ``torque_limit``        preset       servo torque limit, N·m (``math.inf``: none)
    ``stiffness``           preset       hinge spring towards angle 0, N·m/rad
    ``root_stiffness``      preset       free-joint spring towards the start pose, N/m
    ``root_damping``        preset       free-joint damping, N·s/m
    ``core_density``        preset       None: nominal masses; else the core's rigid body
                                         weighed at this density, kg/m³
    ``self_collision``      True         whether robot parts collide with each other
    ``reset_noise_scale``   0.0          uniform noise on the start hinge angles, rad
    ``render_mode``         None         ``"rgb_array"``, ``"depth_array"``, ``"rgbd_tuple"``
                                         (headless) or ``"human"``
    ``width``, ``height``   640, 480     size of rendered frames, px
    ``camera_name``         None         a camera of the model; ``"track"`` follows the core
    ``camera_id``           None         a camera by index (-1: the free camera)
    ``default_camera_config``  None       the free camera's ``distance``, ``azimuth``,
                                         ``elevation``, ``lookat``, ``trackbodyid``; with it
                                         and no camera named, frames use the free camera
    ======================  ===========  ===========================================

    Every argument is checked first (:func:`~modbot_gym.arguments.validate_env_kwargs`):
    a wrong type raises ``TypeError``, a value out of range (a NaN, a negative damping,
    a time step under 1e-6 s, a gain or coefficient over its bound of
    :data:`~modbot_gym.arguments.MAX_VALUES`, ``reset_noise_scale`` over a turn, a
    control period over :data:`~modbot_gym.arguments.MAX_FRAME_SKIP` time steps)
    ``ValueError``, each naming the argument.

    ## Rendering

    As Gymnasium's MuJoCo environments: ``"rgb_array"`` gives (height, width, 3) uint8,
    ``"depth_array"`` (height, width) float32 distances from the camera, m, and
    ``"rgbd_tuple"`` both. Without a camera named, frames come from ``"track"``, which
    follows the core from behind and above. The environment pickles, rendered or not
    (the renderer is left out and made again when needed). Gymnasium's ``RecordVideo``
    writes its videos through moviepy, which ``pip install "modbot-gym[video]"``
    installs; ``baselines.train --video`` and ``baselines.enjoy --video`` need no moviepy.

    ## Info

    Written by :func:`~modbot_gym.spaces.step_info`: ``x_position``, ``y_position`` (core, m),
    ``x_velocity``, ``y_velocity`` (over the last control step, m/s),
    ``distance_from_origin`` (xy distance from the start point, m), ``speed_cm_s`` (100 ·
    distance / elapsed simulated s), ``diverged``.
    """

    metadata = {
        "render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"],
        "render_fps": CONTROL_FREQUENCY,
    }

    def __init__(
        self,
        body: Body | str,
        *,
        physics: str | Physics = DEFAULT_PHYSICS,
        timestep: float | None = None,
        integrator: str | None = None,
        control_frequency: float = CONTROL_FREQUENCY,
        kp: float = SERVO_KP,
        kv: float = SERVO_KV,
        damping: float | None = None,
        armature: float | None = None,
        torque_limit: float | None = None,
        stiffness: float | None = None,
        root_stiffness: float | None = None,
        root_damping: float | None = None,
        core_density: float | None = None,
        self_collision: bool = True,
        reset_noise_scale: float = 0.0,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera_name: str | None = None,
        camera_id: int | None = None,
        default_camera_config: dict[str, Any] | None = None,
    ):
        overrides = {  # of the preset's model fields; None keeps the preset's value
            "damping": damping,
            "armature": armature,
            "torque_limit": torque_limit,
            "stiffness": stiffness,
            "root_stiffness": root_stiffness,
            "root_damping": root_damping,
            "core_density": core_density,
        }
        validate_env_kwargs(
            physics=physics,
            timestep=timestep,
            integrator=integrator,
            control_frequency=control_frequency,
            kp=kp,
            kv=kv,
            **overrides,
            self_collision=self_collision,
            reset_noise_scale=reset_noise_scale,
            width=width,
            height=height,
            camera_name=camera_name,
            camera_id=camera_id,
            default_camera_config=default_camera_config,
        )
        self.body = body if isinstance(body, Body) else Body.parse(body)
        self.physics = resolve_physics(
            physics, timestep=timestep, integrator=integrator, **overrides
        )
        self._set_control(control_frequency, reset_noise_scale, render_mode, width, height)
        self._build(kp, kv, self_collision, camera_name, camera_id, default_camera_config)
        self._address_hinges()
        self._clear()

    def _set_control(
        self,
        control_frequency: float,
        reset_noise_scale: float,
        render_mode: str | None,
        width: int,
        height: int,
    ) -> None:
        """The control step, the start noise and the rendering's settings (and frame rate).

        Raises:
            ValueError: a control period that is no whole number of the resolved time
                step (:func:`~modbot_gym.arguments.frame_skip`), or an unknown render mode.
        """
        period = 1.0 / control_frequency
        frame_skip = control_frame_skip(control_frequency, self.physics.timestep)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}"
            )
        self.frame_skip = frame_skip
        self.control_period = period
        self.reset_noise_scale = reset_noise_scale
        self.render_mode = render_mode
        self.width, self.height = width, height
        self.metadata = {**self.metadata, "render_fps": control_frequency}

    def _build(
        self,
        kp: float,
        kv: float,
        self_collision: bool,
        camera_name: str | None,
        camera_id: int | None,
        default_camera_config: dict[str, Any] | None,
    ) -> None:
        """The MuJoCo model and its data, and the camera frames are drawn from.

        Raises:
            ValueError: a camera the model lacks.
        """
        self.model = build_model(
            self.body, physics=self.physics, kp=kp, kv=kv, self_collision=self_collision
        )
        self.data = mujoco.MjData(self.model)
        self.default_camera_config = dict(default_camera_config or {})
        self.camera = self._camera(camera_name, camera_id)

    def _address_hinges(self) -> None:
        """The hinges' addresses in the state, the observation's parts and the spaces."""
        n = self.body.num_hinges
        self.num_hinges = n
        joint_ids = [self.model.joint(f"hinge{i}").id for i in range(n)]
        #: (N,) index of each hinge's angle in ``data.qpos``, in action order.
        self.hinge_qposadr: np.ndarray = self.model.jnt_qposadr[joint_ids]
        #: (N,) index of each hinge's angular velocity in ``data.qvel``, in action order.
        self.hinge_qveladr: np.ndarray = self.model.jnt_dofadr[joint_ids]
        #: The parts of the observation and their sizes, in order.
        self.observation_structure: dict[str, int] = observation_structure(n)
        self.action_space = action_space(n)
        self.observation_space = observation_space(n)

    def _clear(self) -> None:
        """The state before the first reset: no episode yet, no renderer, no viewer."""
        n = self.num_hinges
        self._history = np.zeros((3, n))
        self._start_xy = np.zeros(2)
        self._xy = np.zeros(2)
        self._distance = 0.0
        self._obs = np.zeros(observation_size(n))
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        self._needs_reset = True

    # ----------------------------------------------------------------- gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._needs_reset = False
        mujoco.mj_resetData(self.model, self.data)
        if self.reset_noise_scale > 0:
            noise = self.np_random.uniform(
                -self.reset_noise_scale, self.reset_noise_scale, self.num_hinges
            )
            self.data.qpos[self.hinge_qposadr] += noise
        mujoco.mj_forward(self.model, self.data)
        self._start_xy = self.data.qpos[CORE_XY].copy()
        self._xy = self._start_xy.copy()
        self._distance = 0.0
        self._history[:] = 0.0
        self._history[0] = self.data.qpos[self.hinge_qposadr]
        self._obs = self._observation()
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), self._info(np.zeros(2), diverged=False)

    def step(self, action):
        # Actions are float32, the action space's dtype, whatever the caller passes: a
        # batched evaluator rounds the same way and drives the very same targets.
        if self._needs_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
        action = np.asarray(action, dtype=np.float32)
        if action.shape != (self.num_hinges,):
            raise ValueError(
                f"action must have shape ({self.num_hinges},), one target per hinge; "
                f"got shape {action.shape}"
            )
        self.data.ctrl[:] = np.clip(np.nan_to_num(action, nan=0.0), -1.0, 1.0)
        before = [self.data.warning[w].number for w in UNSTABLE_WARNINGS]
        xy_before = self._xy.copy()
        try:
            mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
            failed = False
        except mujoco.FatalError:  # e.g. a blow-up's thousands of contacts fill the arena
            failed = True
        warned = any(self.data.warning[w].number > b for w, b in zip(UNSTABLE_WARNINGS, before))
        if failed or warned or diverged(self.data.qpos, self.data.qvel):
            # The score of a diverged episode is 0: this reward cancels what came before.
            reward = -self._distance
            self._distance = 0.0
            return self._obs.copy(), reward, True, False, self._info(np.zeros(2), diverged=True)

        self._history = np.roll(self._history, 1, axis=0)
        self._history[0] = self.data.qpos[self.hinge_qposadr]
        self._xy = self.data.qpos[CORE_XY].copy()
        distance = float(np.linalg.norm(self._xy - self._start_xy))
        reward = distance - self._distance
        self._distance = distance
        self._obs = self._observation()
        velocity = (self._xy - xy_before) / self.control_period
        if self.render_mode == "human":
            self.render()
        return self._obs.copy(), reward, False, False, self._info(velocity, diverged=False)

    def _observation(self) -> np.ndarray:
        return observation(self._history, self.data.qpos[CORE_QUATERNION])

    def _info(self, velocity: np.ndarray, *, diverged: bool) -> dict[str, Any]:
        return step_info(self._xy, velocity, self._distance, self.data.time, diverged)

    # --------------------------------------------------------------- rendering
    @property
    def dt(self) -> float:
        """Simulated seconds per ``step``: the control period, s (Gymnasium's ``dt``)."""
        return self.model.opt.timestep * self.frame_skip

    def _camera(self, name: str | None, index: int | None) -> int | str | mujoco.MjvCamera:
        """What ``Renderer.update_scene`` takes: a camera of the model or the free camera."""
        if name is not None:
            if mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, name) < 0:
                cameras = [self.model.camera(i).name for i in range(self.model.ncam)]
                raise ValueError(f"no camera {name!r} in the model; it has {cameras}")
            return name
        if index is not None and index >= 0:
            if index >= self.model.ncam:
                raise ValueError(
                    f"camera_id must be in [-1, {self.model.ncam - 1}] (the model has "
                    f"{self.model.ncam} cameras; -1: the free camera), got {index}"
                )
            return index
        if index is None and not self.default_camera_config:
            return "track"
        camera = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(self.model, camera)
        for key, value in self.default_camera_config.items():  # keys checked first
            if key == "trackbodyid" and value >= self.model.nbody:
                raise ValueError(
                    f"default_camera_config['trackbodyid'] must be in [-1, "
                    f"{self.model.nbody - 1}] (the model's bodies), got {value}"
                )
            if isinstance(value, np.ndarray | list | tuple):
                getattr(camera, key)[:] = value
            else:
                setattr(camera, key, value)
        return camera

    def render(self):
        if self.render_mode in ("rgb_array", "depth_array", "rgbd_tuple"):
            if self._renderer is None:
                try:
                    self._renderer = mujoco.Renderer(self.model, self.height, self.width)
                except mujoco.FatalError as exc:
                    raise RuntimeError(
                        f"{exc}: without a display, set MUJOCO_GL=egl (or osmesa) before "
                        "anything imports mujoco (importing modbot_gym first does it)"
                    ) from None
            renderer = self._renderer
            renderer.update_scene(self.data, camera=self.camera)
            if self.render_mode == "rgb_array":
                return renderer.render()
            renderer.enable_depth_rendering()
            depth = renderer.render()
            renderer.disable_depth_rendering()
            if self.render_mode == "depth_array":
                return depth
            return renderer.render(), depth
        if self.render_mode == "human":
            if self._viewer is None:
                if not has_display():  # else GLFW fails in C, and that ends the process
                    raise RuntimeError(
                        "render_mode='human' opens a window, and this machine has no display "
                        "(DISPLAY and WAYLAND_DISPLAY are unset): render headless with "
                        "render_mode='rgb_array'"
                    )
                from mujoco import viewer  # needs a display; imported only when asked

                self._viewer = viewer.launch_passive(self.model, self.data)
                self._viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                self._viewer.cam.trackbodyid = self.model.body("core").id
                self._viewer.cam.distance = 1.2
            self._viewer.sync()
        return None

    def __getstate__(self) -> dict[str, Any]:
        # an OpenGL context or a viewer window does not pickle; render() makes a new one
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_viewer"] = None
        return state

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
