"""The peer: revolve2 1.2.4 and modbot-gym evaluating the gecko at the same physics.

    python -m benchmarks.revolve2_peer                   # 1 and 2 cores, both settings
    python -m benchmarks.revolve2_peer --cores 1 --repeats 7
    python -m benchmarks.revolve2_peer --venv /tmp/revolve2-venv --robots 6

revolve2 (``revolve2-standards``, ``-mujoco-simulator`` and ``-modular-robot-simulation``
1.2.4, with the MuJoCo it pins) lives in a virtualenv of its own, made on the first run
(``python -m venv`` and pip, a few minutes) and reused after. Its side is
``benchmarks/_revolve2_side.py``, run in that venv's python as one long-lived subprocess
that answers each request with its wall times as JSON, so that the two sides can take
turns, repeat after repeat, and see the same load.

One evaluation is 30 s of simulated time of the gecko. On revolve2's side: its standard v1
gecko with a random CPG brain (``BrainCpgNetworkNeighborRandom``, seeded), through its own
``LocalSimulator``. On ours: ``ModBotEnv`` of ``SUITE_SPECS["gecko"]`` driven by a random
:class:`~baselines.controllers.CpgController`. The controllers differ, but either costs
little beside the MuJoCo steps (30 000 or 60 000 per evaluation). Two settings:
revolve2's standard one (read from its ``make_standard_batch_parameters`` and the model it
compiles) and the paper's (RK4, 0.0005 s, 5 Hz control), both sides at the same time step,
integrator and control frequency.

- 1 core: one evaluation at a time, single-threaded on both sides; and each side's model
  in a bare ``mj_step(model, data, nstep)`` loop with the same sine targets, which
  separates the cost of the model and MuJoCo version from that of the framework.
- N cores (``--cores 2``): revolve2's simulator with N processes against
  :class:`~baselines.evaluation.BatchEvaluator` with ``nthread=N``, on ``--robots``
  robots; times are per evaluation (the batch's wall time over the robots; on revolve2's
  side that includes the start of its process pool, which it makes for every batch).

Model building is left out of the times and shown on its own: on revolve2's side its
``scene_to_model`` (timed inside each worker) and the conversion of the body before it;
on ours the ``ModBotEnv`` constructor. Prints min / median / max seconds per evaluation
over the repeats, MuJoCo steps per second and the ratio revolve2 / modbot-gym of the
medians, and checks that both geckos have the same mass and actuated joints.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from baselines.controllers import CpgController
from baselines.evaluation import BatchEvaluator
from benchmarks._machine import machine_line
from benchmarks.env_overhead import bare_episode
from modbot_gym import SUITE_SPECS, ModBotEnv, build_model
from modbot_gym.cli import NamesAction, Parser, command

REVOLVE2_VERSION = "1.2.4"
REVOLVE2_PACKAGES = tuple(
    f"revolve2-{name}=={REVOLVE2_VERSION}"
    for name in ("standards", "mujoco-simulator", "modular-robot-simulation")
)
DEFAULT_VENV = Path.home() / ".cache" / "modbot-gym" / "revolve2-venv"
SIDE_SCRIPT = Path(__file__).with_name("_revolve2_side.py")
SIMULATION_TIME = 30.0  # s
#: Runs in the venv: exits 0 only if revolve2 imports at the pinned version.
CHECK_VENV = (
    "import importlib.metadata as m, revolve2.standards, revolve2.simulators.mujoco_simulator, "
    "revolve2.modular_robot_simulation; "
    f"assert all(m.version(p.split('==')[0]) == '{REVOLVE2_VERSION}' for p in {REVOLVE2_PACKAGES})"
)


class PeerError(RuntimeError):
    """Something the peer needs failed: said in one message, without a traceback."""


@dataclass(frozen=True)
class Setting:
    """Physics and control of one comparison: time step s, control frequency Hz."""

    name: str
    integrator: str
    timestep: float
    control_frequency: float

    @property
    def control_steps(self) -> int:
        return round(SIMULATION_TIME * self.control_frequency)

    @property
    def mujoco_steps(self) -> int:
        return round(SIMULATION_TIME / self.timestep)

    def __str__(self) -> str:
        return (
            f"{self.name}: {self.integrator}, {self.timestep:g} s, "
            f"{self.control_frequency:g} Hz control"
        )


PAPER = Setting("paper", "rk4", 0.0005, 5.0)


# ------------------------------------------------------------------ the revolve2 side
def _tail(text: str, lines: int = 15) -> str:
    return "\n".join("    " + line for line in text.strip().splitlines()[-lines:])


def _run(command: list[str], what: str) -> None:
    try:
        result = subprocess.run(command, capture_output=True, text=True)
    except OSError as error:
        raise PeerError(f"{what} failed: {error}") from None
    if result.returncode != 0:
        raise PeerError(
            f"{what} failed (exit {result.returncode}): {' '.join(command)}\n"
            f"{_tail(result.stdout + result.stderr)}"
        )


def ensure_venv(venv: Path, base_python: str) -> Path:
    """The python of a venv with revolve2 installed: ``venv``, made or completed if need be."""
    python = venv / "bin" / "python"
    if python.exists():
        if subprocess.run([python, "-c", CHECK_VENV], capture_output=True).returncode == 0:
            print(f"revolve2 venv: reusing {venv}")
            return python
        print(f"revolve2 venv: {venv} exists but lacks revolve2 {REVOLVE2_VERSION}")
    else:
        print(f"revolve2 venv: creating {venv} with {base_python} -m venv")
        try:
            venv.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise PeerError(f"cannot make the folder of the revolve2 venv: {error}") from None
        _run([base_python, "-m", "venv", str(venv)], "creating the revolve2 venv")
    print(f"revolve2 venv: pip install {' '.join(REVOLVE2_PACKAGES)} (a few minutes)")
    _run(
        [str(python), "-m", "pip", "install", "--disable-pip-version-check", *REVOLVE2_PACKAGES],
        f"installing revolve2 into {venv} (remove the folder or pass --venv to start afresh)",
    )
    _run([str(python), "-c", CHECK_VENV], f"importing revolve2 {REVOLVE2_VERSION} in {venv}")
    return python


class Revolve2Side:
    """``_revolve2_side.py`` in the venv's python: one JSON request, one JSON answer."""

    def __init__(self, python: Path):
        self._stderr = tempfile.TemporaryFile(mode="w+")
        # Single-threaded numerics, as on our side (MuJoCo itself steps on one thread).
        env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
        self._process = subprocess.Popen(
            [str(python), str(SIDE_SCRIPT)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            text=True,
            env=env,
        )

    def request(self, cmd: str, **arguments) -> dict:
        try:
            self._process.stdin.write(json.dumps({"cmd": cmd, **arguments}) + "\n")
            self._process.stdin.flush()
            answer = self._process.stdout.readline()
        except BrokenPipeError:
            answer = ""
        if not answer:
            self._process.wait()
            self._stderr.seek(0)
            raise PeerError(
                f"the revolve2 side died on {cmd!r} (exit {self._process.returncode}):\n"
                f"{_tail(self._stderr.read())}"
            )
        return json.loads(answer)

    def close(self) -> None:
        self._process.stdin.close()
        self._process.wait()
        self._stderr.close()


# --------------------------------------------------------------------- measurements
def sine_targets(setting: Setting, num_hinges: int) -> np.ndarray:
    """(control steps, hinges) targets, rad: a 0.8 Hz sine with a phase shift per hinge."""
    t = np.arange(setting.control_steps)[:, None] / setting.control_frequency
    return np.sin(2 * np.pi * 0.8 * t + np.arange(num_hinges)[None, :])


def summary(times: list[float]) -> tuple[float, float, float]:
    return float(np.min(times)), float(np.median(times)), float(np.max(times))


class Comparison:
    """The sides of one setting and core count: each measurement gives (eval s, build s)."""

    def __init__(
        self, setting: Setting, cores: int, robots: int, side: Revolve2Side, seed: int
    ) -> None:
        self.setting, self.cores, self.robots, self.side = setting, cores, robots, side
        self.seed = seed
        start = time.perf_counter()
        self.env = ModBotEnv(
            SUITE_SPECS["gecko"],
            integrator=setting.integrator,
            timestep=setting.timestep,
            control_frequency=setting.control_frequency,
        )
        self.build_s = time.perf_counter() - start
        self.controller = CpgController.from_body(
            self.env.body, control_period=1.0 / setting.control_frequency
        )
        rng = np.random.default_rng(seed)
        self.params = self.controller.sample_initial_population(rng, robots)
        self.targets = sine_targets(setting, self.env.num_hinges)
        self.data = mujoco.MjData(self.env.model)
        self.evaluator = BatchEvaluator(self.env, setting.control_steps, nthread=cores)
        r2 = f"revolve2 {REVOLVE2_VERSION}"
        if cores == 1:
            # (label, measurement) pairs: revolve2 first, then its modbot-gym counterpart.
            self.pairs = [
                ((f"{r2}: LocalSimulator", self.revolve2), ("modbot-gym: ModBotEnv", self.modbot)),
                (
                    (f"{r2} model: bare mj_step", self.revolve2_bare),
                    ("modbot-gym model: bare mj_step", self.modbot_bare),
                ),
            ]
        else:
            self.pairs = [
                (
                    (f"{r2}: LocalSimulator, {cores} proc.", self.revolve2),
                    (f"modbot-gym: BatchEvaluator, {cores} thr.", self.modbot_batch),
                )
            ]

    def revolve2(self) -> tuple[float, float]:
        s = self.setting
        answer = self.side.request(
            "evaluate",
            timestep=s.timestep,
            control_frequency=s.control_frequency,
            robots=self.robots,
            processes=self.cores,
            seed=self.seed,
        )
        builds = answer["build_s"]
        # Workers build their models in parallel, one scene after another.
        stepping = answer["wall_s"] - sum(builds) / self.cores
        return stepping / self.robots, (answer["convert_s"] + sum(builds)) / self.robots

    def modbot(self) -> tuple[float, None]:
        start = time.perf_counter()
        targets = self.controller.targets(self.params[0], self.setting.control_steps)
        self.env.reset(seed=self.seed)
        for target in targets:
            self.env.step(target)
        return time.perf_counter() - start, None

    def modbot_batch(self) -> tuple[float, None]:
        start = time.perf_counter()
        self.evaluator.evaluate(self.controller, self.params)
        return (time.perf_counter() - start) / self.robots, None

    def revolve2_bare(self) -> tuple[float, None]:
        s = self.setting
        answer = self.side.request(
            "bare",
            timestep=s.timestep,
            control_frequency=s.control_frequency,
            targets=self.targets.tolist(),
        )
        return answer["wall_s"], None

    def modbot_bare(self) -> tuple[float, None]:
        model, data = self.env.model, self.data
        return bare_episode(model, data, self.env.frame_skip, self.targets), None

    def run(self, repeats: int, warmup: int) -> dict[str, tuple[list[float], list[float]]]:
        """Every measurement ``warmup + repeats`` times, in turns; the warm-ups dropped."""
        order = [measure for pair in self.pairs for measure in pair]
        times: dict[str, tuple[list[float], list[float]]] = {label: ([], []) for label, _ in order}
        for repeat in range(warmup + repeats):
            for label, measure in order if repeat % 2 == 0 else order[::-1]:
                seconds, build = measure()
                if repeat >= warmup:
                    times[label][0].append(seconds)
                    times[label][1].append(self.build_s if build is None else build)
        return times


# -------------------------------------------------------------------------- output
def _verdict(same: bool) -> str:
    return "the same" if same else "DIFFERENT"


def mass_check(info: dict) -> None:
    """Prints both geckos' mass (kg), actuated joints and hinge settings, and says if they agree."""
    model = build_model(SUITE_SPECS["gecko"])
    hinge_dofs = model.jnt_dofadr[model.jnt_type == mujoco.mjtJoint.mjJNT_HINGE]
    rows = {
        f"revolve2 {info['revolve2']} (its MuJoCo model)": (
            info["model_mass"],
            info["actuated_joints"],
            info["actuators"],
            info["hinge_armature"],
            info["hinge_damping"],
        ),
        "modbot-gym": (
            float(model.body_mass.sum()),
            len({int(j) for j in model.actuator_trnid[:, 0]}),
            int(model.nu),
            sorted({float(model.dof_armature[d]) for d in hinge_dofs}),
            sorted({float(model.dof_damping[d]) for d in hinge_dofs}),
        ),
    }
    print(
        f"{'gecko':<36}{'mass kg':>9}{'actuated joints':>17}{'actuators':>11}"
        f"{'hinge armature':>16}{'hinge damping':>15}"
    )
    for label, (mass, joints, actuators, armature, damping) in rows.items():
        print(
            f"{label:<36}{mass:9.4f}{joints:17d}{actuators:11d}"
            f"{', '.join(map(str, armature)):>16}{', '.join(map(str, damping)):>15}"
        )
    (theirs, _, _, _, _), (ours, our_joints, _, _, _) = rows.values()
    print(
        f"actuated joints: {_verdict(info['actuated_joints'] == our_joints)} (revolve2 drives "
        "each hinge with a position and a velocity actuator, modbot-gym with one position servo)"
    )
    print(
        f"total mass: {_verdict(abs(theirs - ours) < 1e-6)} ({theirs:.4f} vs {ours:.4f} kg); "
        f"the mass revolve2 states for its modules: {info['stated_mass']:.4f} kg, "
        f"{_verdict(abs(info['stated_mass'] - ours) < 1e-6).lower()} as ours"
    )
    root, at_1000 = info["root_mass"], info["root_mass_at_density_1000"]
    if abs(root - at_1000) < 1e-6:
        print(
            f"  revolve2's loader gives the core's rigid body {root:.4f} kg, its geoms at density "
            f"1000 kg/m^3 (the core box {info['core_box_mass_at_density_1000']:.4f} kg instead of "
            f"{info['stated_core_mass']:.3f}): the density-1000 artefact of the paper's runs"
        )
    print()


def print_table(results: list[tuple[Setting, int, dict]]) -> None:
    header = (
        f"{'setting':<10}{'cores':>5}  {'side':<42}{'build s':>8}{'min s':>8}{'median s':>9}"
        f"{'max s':>8}{'steps/s':>9}{'revolve2/modbot-gym':>21}"
    )
    print(header)
    print("-" * len(header))
    for setting, cores, times in results:
        medians = []
        for label, (seconds, builds) in times.items():
            low, med, high = summary(seconds)
            medians.append(med)
            # On several cores: all robots' steps over the batch's wall time.
            rate = setting.mujoco_steps / med
            ratio = f"{medians[-2] / med:21.2f}" if len(medians) % 2 == 0 else ""
            build = f"{np.median(builds):8.3f}" if "bare" not in label else f"{'-':>8}"
            print(
                f"{setting.name:<10}{cores:>5}  {label:<42}{build}{low:8.3f}{med:9.3f}"
                f"{high:8.3f}{rate:9.0f}{ratio}"
            )


@command
def main(argv: list[str] | None = None) -> None:
    parser = Parser(prog="python -m benchmarks.revolve2_peer", description=__doc__.splitlines()[0])
    parser.add_argument("--venv", type=Path, default=DEFAULT_VENV, help="revolve2's virtualenv")
    parser.add_argument(
        "--python", default=sys.executable, help="the interpreter that makes the venv"
    )
    parser.add_argument(
        "--settings",
        nargs="+",
        action=NamesAction,
        names=("standard", "paper"),
        what="setting",
        default=["standard", "paper"],
        help="standard (revolve2's) and/or paper, a,b or a b (default both)",
    )
    parser.add_argument("--cores", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--robots", type=int, default=4, help="robots per batch on >1 core")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--warmup", type=int, default=1, help="untimed rounds first")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if any(c < 1 for c in args.cores) or args.robots < max(args.cores) or args.repeats < 1:
        parser.error("need cores >= 1, robots >= the most cores, repeats >= 1")

    try:
        python = ensure_venv(args.venv.expanduser(), args.python)
        side = Revolve2Side(python)
        try:
            info = side.request("info")
            standard = info["standard"]
            if standard["simulation_time"] != SIMULATION_TIME:
                raise PeerError(f"revolve2's standard episode is {standard['simulation_time']} s")
            settings = {
                "standard": Setting(
                    "standard",
                    standard["integrator"].removeprefix("mjINT_").lower(),
                    standard["timestep"],
                    standard["control_frequency"],
                ),
                "paper": PAPER,
            }
            print(
                f"revolve2 {info['revolve2']} on MuJoCo {info['mujoco']} (Python "
                f"{info['python']}); modbot-gym on MuJoCo {mujoco.__version__}; "
                f"{os.cpu_count()} cores"
            )
            print(
                f"revolve2's standard: {settings['standard']}, {standard['simulation_time']} s, "
                f"state sampled at {standard['sampling_frequency']:g} Hz (kept in both settings)"
            )
            print(f"the paper's: {PAPER}")
            print(machine_line(), flush=True)
            print()
            mass_check(info)
            results = []
            for name in args.settings:
                for cores in args.cores:
                    robots = 1 if cores == 1 else args.robots
                    comparison = Comparison(settings[name], cores, robots, side, args.seed)
                    times = comparison.run(args.repeats, args.warmup)
                    results.append((settings[name], cores, times))
        finally:
            side.close()
    except PeerError as error:
        sys.exit(f"revolve2_peer: {error}")

    print(
        f"s per 30 s gecko evaluation, {args.repeats} repeats after {args.warmup} warm-up; "
        f"on >1 core, a batch of {args.robots} robots' wall time over {args.robots}; "
        "build s (left out) is per evaluation"
    )
    print_table(results)
    print(machine_line("at the end"))


if __name__ == "__main__":
    main()
