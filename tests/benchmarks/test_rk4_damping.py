"""The RK4 damping check steps the CPG runs' model, written portably, in an interpreter."""

import mujoco
import numpy as np

from benchmarks import rk4_damping
from modbot_gym import SUITE_SPECS
from modbot_gym.model import build_model


def test_the_portable_model_has_the_dynamics_of_the_built_one():
    portable = mujoco.MjModel.from_xml_string(rk4_damping.portable_mjcf("gecko"))
    built = build_model(
        SUITE_SPECS["gecko"], physics="as-run-cpg", integrator="rk4", timestep=0.0005
    )
    for name in ("dof_damping", "jnt_stiffness", "body_mass", "actuator_gainprm", "geom_size"):
        np.testing.assert_allclose(getattr(portable, name), getattr(built, name), atol=1e-6)
    assert portable.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert portable.opt.timestep == 0.0005


def test_rk4_at_the_papers_step_blows_up_under_the_cpg_runs_damping_and_euler_holds(capsys):
    result = rk4_damping.main(["--robots", "snake"])
    held = {(i, t): blew_up is None for _, i, t, blew_up in result["runs"]}
    assert held == {("RK4", 0.0005): False, ("RK4", 0.00025): False, ("RK4", 0.0001): True,
                    ("Euler", 0.0005): True}  # fmt: skip
    assert "snake       RK4    0.5 ms: blew up" in capsys.readouterr().out
