"""The physics of a robot: its model's settings and their integration, and the presets.

A :class:`Physics` is what :func:`~modbot_gym.model.build_spec` needs besides the body:
the servos' armature and torque limit, the joints' springs and damping, how the core is
weighed, and the integrator and time step. By default every geom carries its nominal
mass, no joint has a spring, the free joint has no damping and the hinges have the
damping of the paper's ANN and PPO runs, 0.05. The artefacts of the paper's runs
(``docs/paper-setup.md``, "The paper's set-up as its code ran it") are fields of
:class:`Physics`, each switchable alone, and together the presets ``"as-run"`` and
``"as-run-cpg"``:

- ``core_density``: the paper's model loader dropped the stated mass of the core's rigid
  body and let MuJoCo recompute it from its geoms at 1000 kg/m^3 (the core 0.478 kg
  instead of 0.250, a brick fixed to the core 0.2385 instead of 0.030, the frame of a
  hinge on the core 0.0158 instead of 0.011);
- ``stiffness`` and ``root_stiffness``: its runners put a spring of stiffness 1 on every
  hinge and on the core's free joint, which pulls the core back to its start position
  and orientation;
- ``damping`` and ``root_damping``: in its CPG runs a damping of 1 on every joint, the
  free joint included (0.05 on the hinges alone in the ANN and PPO runs).

Plain data, no MuJoCo: the model builder (:mod:`modbot_gym.model`) turns an integrator's
name into MuJoCo's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

from modbot_gym.arguments import MAX_TIMESTEP, MAX_VALUES, MIN_TIMESTEP

__all__ = [
    "AS_RUN_CPG_DAMPING",
    "AS_RUN_DENSITY",
    "AS_RUN_STIFFNESS",
    "DEFAULT_PHYSICS",
    "HINGE_DAMPING",
    "INTEGRATORS",
    "PHYSICS_PRESETS",
    "SERVO_ARMATURE",
    "SERVO_KP",
    "SERVO_KV",
    "SERVO_RATED_TORQUE",
    "Physics",
    "resolve_physics",
]

#: The integrators a :class:`Physics` may name, as MuJoCo calls them in lower case.
INTEGRATORS: tuple[str, ...] = ("euler", "rk4", "implicit", "implicitfast")

#: Position gain of each hinge servo by default, N·m/rad.
SERVO_KP = 5.0
#: Velocity gain of each hinge servo by default, N·m·s/rad (its target velocity is 0).
SERVO_KV = 0.05
#: Passive damping of each hinge by default, N·m·s/rad.
HINGE_DAMPING = 0.05
#: The real servo's rated torque, N·m (the v1 hinge's servo).
SERVO_RATED_TORQUE = 0.948013269
#: Rotor inertia a v1 servo's gearbox reflects onto its hinge, kg·m² (Revolve2 1.2.4).
SERVO_ARMATURE = 0.002
#: The density at which the paper's model loader recomputed the core's rigid body, kg/m³
#: (MuJoCo's default geom density).
AS_RUN_DENSITY = 1000.0
#: Stiffness of every joint in the paper's runners: N·m/rad on a hinge; on the free
#: joint N/m for its translation and N·m/rad for its rotation.
AS_RUN_STIFFNESS = 1.0
#: Damping of every joint in the paper's CPG runs, the free joint included.
AS_RUN_CPG_DAMPING = 1.0


@dataclass(frozen=True)
class Physics:
    """A physics preset: the model of the robot and how it is integrated.

    The model (``armature``, ``torque_limit``, ``damping``, ``stiffness``,
    ``root_stiffness``, ``root_damping``, ``core_density``) is part of the robot; the
    integration (``integrator``, ``timestep``) is how MuJoCo advances it. Overriding the
    integration (:meth:`with_integration`, or ``timestep=``/``integrator=`` of the
    environment) never changes the model.

    Attributes:
        integrator: one of ``"euler"``, ``"rk4"``, ``"implicit"``, ``"implicitfast"``.
        timestep: the MuJoCo time step, s.
        armature: rotor inertia added to each hinge, kg·m².
        torque_limit: each servo's torque limit, N·m; ``math.inf`` for none.
        damping: passive damping of each hinge, N·m·s/rad.
        stiffness: a spring on each hinge towards its start angle 0, N·m/rad.
        root_stiffness: a spring on the core's free joint towards its start position
            (N/m) and orientation (N·m/rad).
        root_damping: damping of the core's free joint, N·s/m and N·m·s/rad.
        core_density: None for every geom's nominal mass; a density (kg/m³) to give the
            geoms of the core's rigid body (the core, the bricks fixed to it, the frames
            of the hinges on it) their mass from their volume instead.

    The time step lies in [:data:`~modbot_gym.arguments.MIN_TIMESTEP`,
    :data:`~modbot_gym.arguments.MAX_TIMESTEP`] and each model field within its bound of
    :data:`~modbot_gym.arguments.MAX_VALUES`; else ``ValueError`` names the field.
    """

    integrator: str
    timestep: float
    armature: float = 0.0
    torque_limit: float = math.inf
    damping: float = HINGE_DAMPING
    stiffness: float = 0.0
    root_stiffness: float = 0.0
    root_damping: float = 0.0
    core_density: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.integrator, str) or self.integrator.lower() not in INTEGRATORS:
            raise ValueError(
                f"unknown integrator {self.integrator!r}; choose one of {', '.join(INTEGRATORS)}"
            )
        object.__setattr__(self, "integrator", self.integrator.lower())
        if not (_is_number(self.timestep) and MIN_TIMESTEP <= self.timestep <= MAX_TIMESTEP):
            raise ValueError(
                f"timestep must be in [{_shown(MIN_TIMESTEP)}, {_shown(MAX_TIMESTEP)}] s, "
                f"got {self.timestep!r}"
            )
        for name in _MODEL_FIELDS:
            high, unit = MAX_VALUES[name]
            value = getattr(self, name)
            if not (_is_number(value) and 0 <= value <= high):
                raise ValueError(f"{name} must be a number in [0, {high:g}] {unit}, got {value!r}")
        high, unit = MAX_VALUES["torque_limit"]
        limit = self.torque_limit
        if not (_is_number(limit) and (0 < limit <= high or limit == math.inf)):
            raise ValueError(
                f"torque_limit must be in (0, {high:g}] {unit} (math.inf for none), got {limit!r}"
            )
        high, unit = MAX_VALUES["core_density"]
        if self.core_density is not None and not (
            _is_number(self.core_density) and 0 < self.core_density <= high
        ):
            raise ValueError(
                f"core_density must be a number in (0, {high:g}] {unit} (None: nominal "
                f"masses), got {self.core_density!r}"
            )

    def with_integration(
        self, *, integrator: str | None = None, timestep: float | None = None
    ) -> Physics:
        """The same model under another integrator or time step."""
        return replace(
            self,
            integrator=self.integrator if integrator is None else integrator,
            timestep=self.timestep if timestep is None else timestep,
        )

    def to_dict(self) -> dict[str, Any]:
        """The fields as plain data, for a study's settings and a run's record.

        The integration, ``armature`` and ``torque_limit`` always; the fields added for
        the paper's artefacts only where they differ from their defaults, so that the
        settings of a study made before they existed still match.
        """
        out = {name: getattr(self, name) for name in _ALWAYS_RECORDED}
        for item in fields(self):
            if item.name not in out and getattr(self, item.name) != item.default:
                out[item.name] = getattr(self, item.name)
        return out


def _shown(value: float) -> str:
    """``value`` as people write it: 1e-6, not Python's 1e-06."""
    return f"{value:g}".replace("e-0", "e-").replace("e+0", "e+")


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


#: The model's fields that are a number >= 0 (their bounds and units: MAX_VALUES).
_MODEL_FIELDS = ("armature", "damping", "stiffness", "root_stiffness", "root_damping")
#: What :meth:`Physics.to_dict` gives whatever their values.
_ALWAYS_RECORDED = ("integrator", "timestep", "armature", "torque_limit")
#: The paper's runs as its code ran them, less the damping of the CPG runs.
_AS_RUN = {
    "stiffness": AS_RUN_STIFFNESS,
    "root_stiffness": AS_RUN_STIFFNESS,
    "core_density": AS_RUN_DENSITY,
}


#: Named physics presets.
#:
#: - ``"fast"``: the real servo (the armature its gearbox reflects and its
#:   rated torque as a limit), integrated by the cheapest integrator and step that
#:   converge on all 20 robots (``python -m benchmarks.convergence``).
#: - ``"paper"`` (the default): what the paper's text describes: no armature, no torque
#:   limit, nominal masses, no springs, RK4 at 0.5 ms.
#: - ``"as-run"``: the paper's runs as its code ran them, the model of its ANN and PPO
#:   runs: ``"paper"`` with a spring of 1 on every joint, the free joint included, and
#:   the core's rigid body weighed at 1000 kg/m³ (:data:`AS_RUN_DENSITY`).
#: - ``"as-run-cpg"``: the model of its CPG runs: ``"as-run"`` with a damping of 1 on
#:   every joint, the free joint included. RK4 blows up under that damping (``docs/paper-setup.md``
#:   says why), so it is integrated by Euler, whose damping is implicit, at 0.25 ms: the
#:   cheapest integration measured that converges on all 20 robots under this model
#:   (``docs/convergence.md``; Euler at 0.5 ms fails 7 of them on violent gaits).
#: - ``"revolve2"``: the standard model of Revolve2 1.2.4 (the framework the paper ran
#:   in): armature, no torque limit, RK4 at 1 ms.
PHYSICS_PRESETS: dict[str, Physics] = {
    "fast": Physics(
        "implicitfast", 0.002, armature=SERVO_ARMATURE, torque_limit=SERVO_RATED_TORQUE
    ),
    "paper": Physics("rk4", 0.0005),
    "as-run": Physics("rk4", 0.0005, **_AS_RUN),
    "as-run-cpg": Physics(
        "euler",
        0.00025,
        damping=AS_RUN_CPG_DAMPING,
        root_damping=AS_RUN_CPG_DAMPING,
        **_AS_RUN,
    ),
    "revolve2": Physics("rk4", 0.001, armature=SERVO_ARMATURE),
}
#: The preset of ``gym.make``, ``baselines.train``, ``baselines.study`` and ``zoo.generate``.
#: ``"paper"``, because the study-level check (``benchmarks/preset_study.py``) found that
#: ``"fast"``'s torque limit changes which framework wins: ``"fast"`` is a task of its own.
DEFAULT_PHYSICS = "paper"


def resolve_physics(
    physics: str | Physics = DEFAULT_PHYSICS,
    *,
    timestep: float | None = None,
    integrator: str | None = None,
    **model: float | None,
) -> Physics:
    """A preset by name (or a :class:`Physics`), with explicit overrides applied.

    ``None`` keeps the preset's value. ``timestep`` and ``integrator`` change only the
    integration; every other keyword is a model field of :class:`Physics` (``armature``,
    ``torque_limit``, ``damping``, ``stiffness``, ``root_stiffness``, ``root_damping``,
    ``core_density``; ``torque_limit=math.inf`` removes the limit).

    Raises:
        ValueError: an unknown preset, or a value out of its field's range.
        TypeError: ``physics`` neither a name nor a :class:`Physics`, or an unknown field.
    """
    if isinstance(physics, str):
        if physics not in PHYSICS_PRESETS:
            raise ValueError(
                f"unknown physics preset {physics!r}; choose one of {', '.join(PHYSICS_PRESETS)}"
            )
        physics = PHYSICS_PRESETS[physics]
    elif not isinstance(physics, Physics):
        raise TypeError(f"physics must be a preset name or a Physics, not {type(physics).__name__}")
    known = {item.name for item in fields(Physics)} - {"integrator", "timestep"}
    for name in model:
        if name not in known:
            raise TypeError(f"{name!r} is no field of the model; choose one of {sorted(known)}")
    changed = {key: value for key, value in model.items() if value is not None}
    return replace(physics, **changed).with_integration(integrator=integrator, timestep=timestep)
