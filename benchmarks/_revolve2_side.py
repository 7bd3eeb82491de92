"""The revolve2 side of ``benchmarks/revolve2_peer.py``; runs in revolve2 1.2.4's own venv.

    <venv>/bin/python benchmarks/_revolve2_side.py      # started by the peer, not by hand

It reads one JSON request per line on stdin and answers each with one JSON line on the
stdout it was started with; anything else written to stdout (revolve2, MuJoCo, GLFW) is
sent to stderr, so that it cannot garble the answers. Requests (times in s, rates in Hz):

- ``{"cmd": "info"}``: versions, revolve2's standard simulation settings, and its gecko:
  the mass it states, the mass MuJoCo gives the model revolve2 builds, its hinges and
  actuators.
- ``{"cmd": "evaluate", "timestep", "control_frequency", "robots", "processes", "seed"}``:
  ``robots`` 30 s gecko evaluations, each with the same random CPG brain (revolve2's
  ``BrainCpgNetworkNeighborRandom``, seeded), through ``LocalSimulator(headless=True,
  num_simulators=processes)``, revolve2's own loop. Answers the wall time of the
  simulator's batch, the model building inside it (``scene_to_model``, timed in each
  worker) and before it (body to multi-body system).
- ``{"cmd": "bare", "timestep", "control_frequency", "targets"}``: the model revolve2 builds,
  stepped in a plain ``mj_step(model, data, nstep)`` loop with the given position targets
  (rad, one row per control step): the raw cost of that model in this MuJoCo.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import sys
import time
import warnings

import mujoco
import numpy as np
import revolve2.simulators.mujoco_simulator._local_simulator as local_simulator
import revolve2.simulators.mujoco_simulator._simulate_scene as simulate_scene_module
from revolve2.modular_robot import ModularRobot
from revolve2.modular_robot.body.base import ActiveHinge, Brick
from revolve2.modular_robot.brain.cpg import BrainCpgNetworkNeighborRandom
from revolve2.modular_robot_simulation import ModularRobotScene
from revolve2.simulation.simulator import Batch
from revolve2.simulators.mujoco_simulator import LocalSimulator
from revolve2.standards import simulation_parameters, terrains
from revolve2.standards.modular_robots_v1 import gecko_v1

WATER_DENSITY = 1000.0  # kg/m^3, MuJoCo's default geom density

_ORIGINAL_SCENE_TO_MODEL = simulate_scene_module.scene_to_model
_ORIGINAL_SIMULATE_SCENE = local_simulator.simulate_scene
_build_times: list[float] = []


def _timed_scene_to_model(*args, **kwargs):
    start = time.perf_counter()
    result = _ORIGINAL_SCENE_TO_MODEL(*args, **kwargs)
    _build_times.append(time.perf_counter() - start)
    return result


def _timed_simulate_scene(scene_id, scene, *args, **kwargs):
    """revolve2's ``simulate_scene``, answering its model-building time (s) instead of states.

    A module-level function, so that the simulator's worker processes (forked) find it.
    """
    _build_times.clear()
    _ORIGINAL_SIMULATE_SCENE(scene_id, scene, *args, **kwargs)
    return sum(_build_times)


# revolve2's simulator looks both names up in its modules' globals at call time.
simulate_scene_module.scene_to_model = _timed_scene_to_model
local_simulator.simulate_scene = _timed_simulate_scene


def gecko_scene(seed: int) -> ModularRobotScene:
    """revolve2's standard v1 gecko on its flat terrain, with a seeded random CPG brain."""
    body = gecko_v1()
    brain = BrainCpgNetworkNeighborRandom(body, np.random.default_rng(seed))
    scene = ModularRobotScene(terrain=terrains.flat())
    scene.add_robot(ModularRobot(body, brain))
    return scene


def batch_parameters(timestep: float, control_frequency: float):
    """revolve2's standard batch parameters with the time step and control rate replaced."""
    return simulation_parameters.make_standard_batch_parameters(
        simulation_timestep=timestep, control_frequency=control_frequency
    )


def compiled_gecko(timestep: float, seed: int = 0) -> mujoco.MjModel:
    scene, _ = gecko_scene(seed).to_simulation_scene()
    model, _ = _ORIGINAL_SCENE_TO_MODEL(scene, timestep, cast_shadows=False, fast_sim=False)
    return model


def info() -> dict:
    timestep = simulation_parameters.STANDARD_SIMULATION_TIMESTEP
    model = compiled_gecko(timestep)
    body = gecko_v1()
    hinges = body.find_modules_of_type(ActiveHinge)
    bricks = body.find_modules_of_type(Brick)
    stated = body.core.mass + sum(b.mass for b in bricks)
    stated += sum(h.frame_mass + h.servo1_mass + h.servo2_mass for h in hinges)
    # The robot's root body: the first body with a free joint.
    root = int(model.jnt_bodyid[list(model.jnt_type).index(mujoco.mjtJoint.mjJNT_FREE)])
    boxes = [
        g
        for g in range(model.ngeom)
        if model.geom_bodyid[g] == root and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
    ]
    volumes = [8.0 * float(np.prod(model.geom_size[g])) for g in boxes]
    hinge_dofs = model.jnt_dofadr[model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE]
    return {
        "revolve2": importlib.metadata.version("revolve2-modular-robot-simulation"),
        "mujoco": mujoco.__version__,
        "python": sys.version.split()[0],
        "standard": {
            "simulation_time": simulation_parameters.STANDARD_SIMULATION_TIME,
            "timestep": timestep,
            "control_frequency": simulation_parameters.STANDARD_CONTROL_FREQUENCY,
            "sampling_frequency": simulation_parameters.STANDARD_SAMPLING_FREQUENCY,
            "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
        },
        "stated_mass": stated,
        "stated_core_mass": body.core.mass,
        "model_mass": float(model.body_mass.sum()),
        "root_mass": float(model.body_mass[root]),
        "root_mass_at_density_1000": WATER_DENSITY * sum(volumes),
        "core_box_mass_at_density_1000": WATER_DENSITY * max(volumes),
        "hinges": len(hinges),
        "hinge_joints": len(hinge_dofs),
        "actuated_joints": len({int(j) for j in model.actuator_trnid[:, 0]}),
        "actuators": int(model.nu),
        "hinge_armature": sorted({float(model.dof_armature[d]) for d in hinge_dofs}),
        "hinge_damping": sorted({float(model.dof_damping[d]) for d in hinge_dofs}),
        "geoms": int(model.ngeom),
    }


def evaluate(
    timestep: float, control_frequency: float, robots: int, processes: int, seed: int
) -> dict:
    start = time.perf_counter()
    batch = Batch(parameters=batch_parameters(timestep, control_frequency))
    for _ in range(robots):
        scene, _ = gecko_scene(seed).to_simulation_scene()
        batch.scenes.append(scene)
    convert_s = time.perf_counter() - start
    simulator = LocalSimulator(headless=True, num_simulators=processes)
    start = time.perf_counter()
    results = simulator.simulate_batch(batch)
    wall_s = time.perf_counter() - start
    return {
        "wall_s": wall_s,
        "convert_s": convert_s,
        "build_s": results,
    }


def bare(timestep: float, control_frequency: float, targets: list[list[float]]) -> dict:
    model = compiled_gecko(timestep)
    data = mujoco.MjData(model)
    position = [
        i
        for i in range(model.nu)
        if model.actuator(i).name.split("/")[-1].startswith("actuator_position")
    ]
    frame_skip = round(1.0 / (control_frequency * timestep))
    actions = np.asarray(targets, dtype=float)
    mujoco.mj_forward(model, data)
    start = time.perf_counter()
    for action in actions:
        data.ctrl[position] = action
        mujoco.mj_step(model, data, nstep=frame_skip)
    return {"wall_s": time.perf_counter() - start, "steps": frame_skip * len(actions)}


COMMANDS = {"info": info, "evaluate": evaluate, "bare": bare}


def main() -> None:
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w", buffering=1)
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    warnings.simplefilter("ignore")
    for line in sys.stdin:
        request = json.loads(line)
        command = COMMANDS[request.pop("cmd")]
        answers.write(json.dumps(command(**request)) + "\n")


if __name__ == "__main__":
    main()
