"""Does RK4 hold the damping of the paper's CPG runs, in this MuJoCo and in an older one?

    python -m benchmarks.rk4_damping                                   # this MuJoCo
    python -m venv /tmp/mj237 && /tmp/mj237/bin/pip install mujoco==2.3.7 numpy
    python -m benchmarks.rk4_damping --python /tmp/mj237/bin/python    # and MuJoCo 2.3.7

The paper's CPG runs put a damping of 1 on every joint (``as-run-cpg``). For each robot
the model is written as MJCF (without the attributes newer than MuJoCo 2.3: the floor's
texture, the lights and cameras, which change no dynamics) and stepped for 2 s, open loop
with random targets held for each 0.2 s control period (seeded), under RK4 at 0.5 ms (the
paper's), 0.25 and 0.1 ms and under Euler at 0.5 ms, in the interpreter of ``--python``
(default: this one). It prints, per robot and integration, the time at which the
simulation blew up (a non-finite velocity, an instability warning, or a core faster than
10 m/s, the environment's test), or that it held. Cost: 2 s of simulation per robot and
integration, about a minute for the three robots by default.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from modbot_gym import SUITE_SPECS
from modbot_gym.cli import Parser, add_robots, command
from modbot_gym.model import MAX_CORE_SPEED, build_spec

INTEGRATIONS = (("RK4", 0.0005), ("RK4", 0.00025), ("RK4", 0.0001), ("Euler", 0.0005))
SECONDS = 2.0

#: Stepped in the other interpreter: only mujoco and numpy, nothing of this project.
STEPPER = """
import json, sys
import mujoco, numpy as np
paths, integrations, seconds, max_speed = json.loads(sys.argv[1])
out = {"mujoco": mujoco.__version__, "runs": []}
for path in paths:
    for integrator, timestep in integrations:
        xml = open(path).read()
        xml = xml.replace('integrator="RK4"', f'integrator="{integrator}"')
        xml = xml.replace('timestep="0.0005"', f'timestep="{timestep}"')
        model = mujoco.MjModel.from_xml_string(xml)
        data = mujoco.MjData(model)
        rng = np.random.default_rng(0)
        period = round(0.2 / timestep)
        blew_up = None
        for k in range(round(seconds / timestep)):
            if k % period == 0:
                data.ctrl[:] = rng.uniform(-1.0, 1.0, model.nu)
            mujoco.mj_step(model, data)
            bad = not np.isfinite(data.qvel).all() or np.linalg.norm(data.qvel[:3]) > max_speed
            if bad or data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number:
                blew_up = float(data.time)
                break
        out["runs"].append([path, integrator, timestep, blew_up])
print(json.dumps(out))
"""


def portable_mjcf(robot: str) -> str:
    """The robot's ``as-run-cpg`` model as MJCF that MuJoCo 2.3 reads (RK4 at 0.5 ms)."""
    spec = build_spec(SUITE_SPECS[robot], physics="as-run-cpg", integrator="rk4", timestep=0.0005)
    xml = spec.to_xml()
    xml = re.sub(r"<asset>.*?</asset>", "", xml, flags=re.S)
    xml = re.sub(r"<(light|camera)[^>]*/>", "", xml)
    for attribute in ("material", "input", "autoreset"):
        xml = re.sub(rf' {attribute}="[^"]*"', "", xml)
    return xml.replace("<flag/>", "")


@command
def main(argv: list[str] | None = None) -> dict:
    parser = Parser(prog="python -m benchmarks.rk4_damping", description=__doc__.splitlines()[0])
    add_robots(parser, default=["gecko", "snake", "spider"])
    parser.add_argument("--python", default=sys.executable, help="the interpreter to step in")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        paths = []
        for robot in args.robots:
            path = Path(folder) / f"{robot}.xml"
            path.write_text(portable_mjcf(robot))
            paths.append(str(path))
        request = json.dumps([paths, INTEGRATIONS, SECONDS, MAX_CORE_SPEED])
        done = subprocess.run(
            [args.python, "-c", STEPPER, request], capture_output=True, text=True, check=False
        )
    if done.returncode:
        parser.error(f"{args.python} could not step the models: {done.stderr.strip()[-500:]}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    print(f"MuJoCo {result['mujoco']}, as-run-cpg, random targets, {SECONDS:g} s:")
    for path, integrator, timestep, blew_up in result["runs"]:
        what = f"blew up at t = {blew_up:.4f} s" if blew_up is not None else "held"
        print(f"  {Path(path).stem:<11} {integrator:<6} {timestep * 1000:g} ms: {what}")
    return result


if __name__ == "__main__":
    main()
