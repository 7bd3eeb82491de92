"""The command lines: every framework writes its run folder, enjoy replays it, bad flags exit 2."""

import csv
import json
from dataclasses import replace

import numpy as np
import pytest
from google.protobuf.json_format import MessageToDict
from stable_baselines3.common.vec_env import DummyVecEnv
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
from tensorboard.backend.event_processing.event_file_loader import EventFileLoader
from tensorboard.plugins.hparams.plugin_data_pb2 import HParamsPluginData

import baselines
from baselines import ModBotVecEnv, enjoy, train
from baselines.frameworks import FRAMEWORKS
from baselines.train import physics_record
from modbot_gym import speed_cm_s
from modbot_gym.files import write_file
from modbot_gym.model import PHYSICS_PRESETS, resolve_physics

TINY = ["--physics", "fast", "--max-episode-steps", "8"]
FILES = ["config.json", "model.zip", "best_params.npy", "evaluations.csv", "progress.csv"]


def scalars(run):
    events = EventAccumulator(str(run), size_guidance={"scalars": 0, "images": 0})
    events.Reload()
    return events


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize(
    ("algo", "policy", "evaluations", "extra"),
    [
        ("revde", "cpg", 40, []),
        ("revde", "ann", 40, []),
        ("cmaes", "cpg", 30, []),
        ("ppo", None, 20, ["-params", "n_envs:2"]),
    ],
)
def test_each_framework_writes_every_artefact(tmp_path, capsys, algo, policy, evaluations, extra):
    argv = ["--algo", algo, "--evaluations", str(evaluations), "--log-dir", str(tmp_path), *TINY]
    argv += ["--policy", policy] if policy else []
    run = train.main(argv + extra)
    assert run == tmp_path / f"{algo}_{policy or 'drl'}" / "Spider_1"
    for name in FILES:
        assert (run / name).is_file(), name
    assert list(run.glob("events.out.tfevents.*"))
    config = json.loads((run / "config.json").read_text())
    assert (
        config["config"]["algo"] == algo and config["config"]["total_timesteps"] == evaluations * 8
    )
    assert config["hyperparameters"]["num_params"] > 0
    rows = read_rows(run / "evaluations.csv")
    assert len(rows) == evaluations  # exactly the budget, for every framework
    assert [int(r["evaluation"]) for r in rows] == list(range(1, len(rows) + 1))
    speeds = np.array([float(r["speed_cm_s"]) for r in rows])
    metres = np.array([float(r["fitness_m"]) for r in rows])
    np.testing.assert_allclose(speeds, 100 * metres / (8 * 0.2), rtol=1e-6)
    timesteps = [int(r["timestep"]) for r in rows]
    assert (
        timesteps == sorted(timesteps)
        and timesteps[-1] <= config["config"]["total_timesteps"] + 8 * 10
    )

    events = scalars(run)
    tags = set(events.Tags()["scalars"])
    expected = ["fitness/best", "fitness/mean", "fitness/best_so_far", "fitness/best_so_far_cm_s"]
    expected += ["fitness_by_evaluation/best_so_far", "fitness_by_evaluation/fitness_cm_s"]
    expected += ["eval/deterministic_speed_cm_s", "eval/best_sampled_speed_cm_s"]
    for tag in expected:
        assert tag in tags, tag
    if algo == "ppo":
        assert {"train/learning_rate_actor", "train/learning_rate_critic", "train/loss"} <= tags
    by_eval = events.Scalars("fitness_by_evaluation/best_so_far")
    assert by_eval[-1].step == len(rows)
    assert by_eval[-1].value == pytest.approx(metres.max(), rel=1e-5)
    last = capsys.readouterr().out.splitlines()[-1]
    assert "what enjoy replays" in last
    assert all(name in last for name in FILES)  # the final line names every file written
    ran = config["ran"]
    assert ran["complete"] and ran["status"] == "complete"
    assert ran["evaluations"] == len(rows) and ran["timesteps"] == timesteps[-1]
    # the speed train reports is the one enjoy replays; PPO's best sampled one beside it
    assert enjoy.main(["--run", str(run)]) == pytest.approx(ran["deterministic_speed_cm_s"])
    if algo == "ppo":
        assert "best sampled episode" in last
    else:
        assert ran["deterministic_speed_cm_s"] == pytest.approx(ran["best_speed_cm_s"])


@pytest.mark.parametrize(("algo", "extra"), [("revde", []), ("ppo", ["-params", "n_envs:2"])])
def test_diverging_episodes_count_one_evaluation_each(tmp_path, algo, extra):
    # every episode diverges within a step or two: a budget of timesteps would run away
    argv = ["--algo", algo, "--evaluations", "12", "--log-dir", str(tmp_path), *TINY]
    argv += ["--physics", "paper", "--timestep", "0.01", "--integrator", "euler"]
    argv += ["--env-kwargs", "kp:1e6"]  # no torque limit under paper: a stiff servo blows up
    run = train.main(argv + extra)
    assert len(read_rows(run / "evaluations.csv")) == 12
    ran = json.loads((run / "config.json").read_text())["ran"]
    assert ran["evaluations"] == 12 and ran["timesteps"] < 12 * 8


@pytest.mark.parametrize(
    ("params", "expected"), [([], ModBotVecEnv), (["vec_env:dummy"], DummyVecEnv)]
)
def test_ppo_steps_its_environments_in_one_batch_unless_told_otherwise(params, expected):
    args = train.TrainArgs(
        algo="ppo",
        physics="fast",
        max_episode_steps=8,
        params=train.parse_params(["n_envs:2", *params]),
    )
    model = train.build_model(args.config())
    assert type(model.get_env()) is expected and model.get_env().num_envs == 2


def test_physics_overrides_reach_the_environment(tmp_path):
    argv = ["--algo", "revde", "--evaluations", "10", "--log-dir", str(tmp_path), *TINY]
    run = train.main([*argv, "--integrator", "euler", "--timestep", "0.002"])
    config = json.loads((run / "config.json").read_text())["config"]
    assert config["physics"] == "fast" and config["env_kwargs"] == {}
    assert config["physics_settings"] == {
        **physics_record(PHYSICS_PRESETS["fast"]), "integrator": "euler", "timestep": 0.002
    }  # fmt: skip
    env = train.make_env(train.TrainConfig.from_dict(config)).unwrapped
    assert env.model.opt.timestep == 0.002 and env.frame_skip == 100


def test_a_generated_suite_can_be_trained_on(tmp_path):
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "tripod.txt").write_text("C[F:H0-B0,L:H90-B0,R:H90-B0]\n")
    argv = ["--algo", "revde", "--evaluations", "10", "--log-dir", str(tmp_path / "logs"), *TINY]
    run = train.main([*argv, "--suite", str(suite), "--robot", "tripod"])
    assert run.name == "Tripod_1"
    config = json.loads((run / "config.json").read_text())["config"]
    assert config["body"] == "C[F:H0-B0,R:H90-B0,L:H90-B0]"
    with pytest.raises(SystemExit) as caught:
        train.main([*argv, "--suite", str(suite), "--robot", "spider"])
    assert caught.value.code == 2


def test_reruns_never_overwrite(tmp_path):
    argv = ["--algo", "revde", "--evaluations", "10", "--log-dir", str(tmp_path), *TINY]
    first, second = train.main(argv), train.main(argv)
    assert first.name == "Spider_1" and second.name == "Spider_2"
    assert (first / "model.zip").is_file() and (second / "model.zip").is_file()


def test_enjoy_reproduces_the_logged_best_fitness_of_a_revde_run(tmp_path, capsys):
    run = train.main(
        [
            "--algo",
            "revde",
            "--policy",
            "ann",
            "--robot",
            "gecko",
            "--evaluations",
            "40",
            "--log-dir",
            str(tmp_path),
            "--video",
            *TINY,
        ]
    )
    best = max(float(r["speed_cm_s"]) for r in read_rows(run / "evaluations.csv"))
    assert (run / "best_gait.gif").stat().st_size > 1000
    assert "video/best_gait" in scalars(run).Tags()["images"]
    speed = enjoy.main(["--run", str(run), "--video", str(tmp_path / "gait.mp4")])
    assert speed == pytest.approx(best, rel=1e-6)
    assert (tmp_path / "gait.mp4").stat().st_size > 1000
    assert f"{best:.3f} cm/s" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("algo", "extra"), [("revde", []), ("cmaes", []), ("ppo", ["-params", "n_envs:2"])]
)
def test_hparams_reach_tensorboard_as_config_json_has_them(tmp_path, algo, extra):
    argv = ["--algo", algo, "--evaluations", "10", "--log-dir", str(tmp_path), *TINY, *extra]
    run = train.main(argv)
    starts = [
        value.metadata.plugin_data.content
        for path in run.glob("events.out.tfevents.*")
        for event in EventFileLoader(str(path)).Load()
        for value in event.summary.value
        if value.tag == "_hparams_/session_start_info"
    ]
    assert len(starts) == 1
    hparams = HParamsPluginData.FromString(starts[0]).session_start_info.hparams
    logged = {key: MessageToDict(value) for key, value in hparams.items()}
    config = json.loads((run / "config.json").read_text())
    written = {**config["hyperparameters"], "algo": algo, "policy": config["config"]["policy"]}
    written["seed"] = 0
    assert logged.keys() == {k for k, v in written.items() if v is not None}  # None: no HParam
    for key, value in logged.items():
        assert value == (float(written[key]) if not isinstance(written[key], str) else written[key])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--algo", "ppo", "--policy", "cpg"],
            "--algo ppo cannot train --policy cpg; choose one of drl",
        ),
        (["--algo", "revde", "--policy", "drl"], "choose one of cpg, ann, mlp"),
        (["--algo", "revde", "--robot", "dog"], "unknown robot 'dog'; choose one of babya"),
        (["--algo", "revde", "--robot", "gekko"], "unknown robot 'gekko'; did you mean 'gecko'?"),
        (["--algo", "ppo", "--evaluations", "3"], "give a multiple of 10: 10"),
        (["--algo", "ppo", "--evaluations", "25"], "give a multiple of 10: 20 or 30"),
        (["--algo", "revde", "--env-kwargs", "bogus:1"], "--env-kwargs: "),
        (["--algo", "revde", "--env-kwargs", "control_frequency:0"], "control_frequency must"),
        (["--algo", "revde", "--env-kwargs", "physics:paper"], "set it with --physics"),
        (["--algo", "ppo", "-params", "learning_rate:exp_3"], "a schedule is lin_<initial"),
        (["--algo", "sac"], "invalid choice: 'sac'"),
        (["--algo", "revde", "--body", "C[F:H0-X]"], "--body: expected a module letter"),
        (
            ["--algo", "revde", "--physics", "warp"],
            "unknown --physics 'warp'; choose one of fast",
        ),
        (["--algo", "revde", "--evaluations", "0"], "--evaluations must be in [1, 1000000]"),
        (["--algo", "revde", "--integrator", "verlet"], "unknown --integrator 'verlet'"),
        (["--algo", "revde", "--timestep", "-1"], "timestep must be in"),
        (["--algo", "revde", "-params", "population_size"], "-params wants key:value"),
        (
            ["--algo", "revde", "-params", "popsize:3"],
            "-params: unknown RevDE hyperparameter 'popsize'; did you mean 'population_size'?",
        ),
        (
            ["--algo", "revde", "--policy", "ann", "-params", "policy_kwargs:dict(hiden_width=3)"],
            "-params: unknown policy_kwargs name 'hiden_width'; did you mean 'hidden_width'?",
        ),
        (["--algo", "revde", "--robot", "gecko", "--body", "C[F:H0]"], "--robot or --body"),
        (["--algo", "ppo", "-params", "vec_env:ray"], "choose one of batched, dummy, subproc"),
        (
            ["--algo", "ppo", "-params", "vec_env:dummy", "nthread:1"],
            "-params nthread: only with vec_env:batched, not dummy",
        ),
    ],
)
def test_bad_flags_exit_2_with_one_line(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as caught:
        train.main([*argv, "--log-dir", str(tmp_path)])
    assert caught.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
    assert not any(tmp_path.rglob("model.zip"))


def test_rl_zoo_value_syntax_in_params():
    assert train.parse_value("dict(width=32, depth=[1, 2])") == {"width": 32, "depth": [1, 2]}
    assert train.parse_value("lin_3e-4") == "lin_3e-4"
    assert train.parse_value("0.7") == 0.7 and train.parse_value("None") is None
    assert train.parse_value("vec_env") == "vec_env"
    assert train.parse_value("__import__('os')") == "__import__('os')"  # never evaluated
    schedule = train.resolve_schedules({"learning_rate": "lin_1e-3"})["learning_rate"]
    assert schedule(1.0) == pytest.approx(1e-3) and schedule(0.5) == pytest.approx(5e-4)


def test_env_kwargs_robot_names_and_custom_body_names(tmp_path):
    argv = ["--algo", "revde", "--evaluations", "10", "--log-dir", str(tmp_path), *TINY]
    run = train.main([*argv, "--robot", "Gecko", "--env-kwargs", "torque_limit:0.948"])
    config = json.loads((run / "config.json").read_text())["config"]
    assert run.name == "Gecko_1" and config["robot"] == "gecko"
    assert config["physics_settings"]["torque_limit"] == 0.948
    env = train.make_env(train.TrainConfig.from_dict(config)).unwrapped
    np.testing.assert_allclose(env.model.actuator_forcerange[:, 1], 0.948)
    body = train.main([*argv, "--body", "C[F:H0-B0]"])
    assert body.name.startswith("Body-") and len(body.name) == len("Body-12345678_1")
    assert json.loads((body / "config.json").read_text())["config"]["body"] == "C[F:H0-B0]"
    named = train.main([*argv, "--body", "C[F:H0-B0]", "--name", "stub"])
    assert named.name == "stub_1"


@pytest.mark.parametrize(("signum", "status"), [("SIGINT", 130), ("SIGTERM", 143)])
def test_ctrl_c_or_sigterm_ends_a_run_cleanly_and_enjoy_and_plot_take_the_folder(
    tmp_path, signum, status
):
    import os
    import signal
    import subprocess
    import sys
    import time

    argv = [sys.executable, "-m", "baselines.train", "--algo", "revde", "--evaluations"]
    argv += ["100000", "--log-dir", str(tmp_path), *TINY]
    # A shell's background job (nohup pytest &) ignores SIGINT, and a child inherits that:
    # Python then installs no KeyboardInterrupt handler. Ctrl-C at a terminal has one.
    process = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    csv_path = tmp_path / "revde_cpg" / "Spider_1" / "evaluations.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (
        not csv_path.is_file() or len(csv_path.read_text().splitlines()) < 3
    ):
        time.sleep(0.2)
    os.kill(process.pid, getattr(signal, signum))
    _, err = process.communicate(timeout=120)
    assert process.returncode == status
    assert len(err.strip().splitlines()) == 1 and "interrupted after" in err, err
    run = csv_path.parent
    assert (run / "model.zip").is_file() and (run / "best_params.npy").is_file()
    ran = json.loads((run / "config.json").read_text())["ran"]
    assert ran["complete"] is False and ran["status"] == "interrupted"
    assert ran["evaluations"] >= 2
    rows = read_rows(csv_path)
    assert len(rows) == ran["evaluations"]  # every evaluation, and only those, on disk
    best = max(float(r["speed_cm_s"]) for r in rows)
    assert enjoy.main(["--run", str(run)]) == pytest.approx(best, rel=1e-6)
    from baselines import plot

    assert plot.read_run(run)[1].endswith(", interrupted")


def test_each_evaluation_is_on_disk_as_it_ends(tmp_path):
    # RevDE and CMA-ES end an evaluation in a step that carries candidate_fitness: its
    # row must be flushed there, not when the 8 KiB buffer fills or training ends.
    from types import SimpleNamespace

    from baselines.callbacks import FitnessLogger

    path = tmp_path / "evaluations.csv"
    log = FitnessLogger(path, 30.0)
    policy = SimpleNamespace(parameters_to_vector=lambda: np.zeros(2))
    model = SimpleNamespace(
        policy=policy, logger=SimpleNamespace(output_formats=[]), num_timesteps=0
    )
    log.init_callback(model)
    log.on_training_start({"candidate_fitness": None}, {})
    for fitness in (0.3, 0.6):
        log.update_locals({"candidate_fitness": fitness})
        log.on_step()
    assert [row["fitness_m"] for row in read_rows(path)] == ["0.3", "0.6"]  # before the end
    log.on_training_end()


def test_enjoy_rejects_a_folder_that_is_not_a_run(tmp_path, capsys):
    with pytest.raises(SystemExit) as caught:
        enjoy.main(["--run", str(tmp_path)])
    assert caught.value.code == 2
    assert "is not a run folder" in capsys.readouterr().err


def test_plot_draws_the_learning_curves_of_runs(tmp_path):
    from baselines import plot

    run = train.main(["--algo", "revde", "--evaluations", "10", "--log-dir", str(tmp_path), *TINY])
    framework, label, speeds = plot.read_run(run)
    assert framework is FRAMEWORKS["cpg-revde"]
    assert label == "CPG+RevDE (spider, seed 0, Spider_1)" and len(speeds) == 10
    out = plot.plot_runs([run], tmp_path / "curve.png")
    assert out.stat().st_size > 5000


def test_a_config_is_checked_by_the_library_naming_the_field():
    with pytest.raises(ValueError, match=r"^evaluations must be in \[1, 1000000\], got 0$"):
        train.TrainArgs(algo="revde", evaluations=0).config()
    with pytest.raises(ValueError, match="unknown RevDE hyperparameter 'popsize'"):
        train.TrainArgs(algo="revde", params={"popsize": 3}).config()
    config = train.TrainArgs(algo="revde", physics="fast", timestep=0.004).config()
    assert config.env_kwargs == {} and config.physics.timestep == 0.004
    assert config.physics == resolve_physics("fast", timestep=0.004)
    with pytest.raises(ValueError, match=r"^physics_settings: timestep must be in"):
        train.TrainConfig.from_dict({**config.to_dict(), "physics_settings": {
            "integrator": "euler", "timestep": -1}})  # fmt: skip
    before = {**config.to_dict(), "env_kwargs": {"physics": "fast", "timestep": -1}}
    del before["physics_settings"]  # as written before the physics was an object
    with pytest.raises(ValueError, match=r"^timestep must be in"):
        train.TrainConfig.from_dict(before)
    with pytest.raises(ValueError, match=r"^seed must be in"):
        replace(config, seed=-1)
    with pytest.raises(ValueError, match=r"^timestep: the control period 0.2 s is not a whole"):
        replace(config, physics=config.physics.with_integration(timestep=0.003))
    with pytest.raises(TypeError, match=r"body must be a modbot_gym\.body\.Body"):
        replace(config, body="C[F:H0-B0]")


def test_a_genuine_error_while_building_the_model_is_not_called_a_bad_hyperparameter(monkeypatch):
    config = train.TrainArgs(algo="revde", physics="fast").config()

    def broken(*args, **kwargs):
        raise TypeError("a bug, not a flag")

    monkeypatch.setattr(train.model, "make_env", broken)  # where build_model finds it
    with pytest.raises(TypeError, match="a bug, not a flag"):
        train.build_model(config)


def checkpoint_files(run):
    return sorted(p.name for p in (run / "checkpoints").iterdir())


def test_a_revde_run_keeps_its_best_so_far_at_the_checkpoints_and_its_population(tmp_path):
    argv = ["--algo", "revde", "--log-dir", str(tmp_path), *TINY]
    run = train.main([*argv, "--evaluations", "200"])
    assert checkpoint_files(run) == ["evaluation_100.npy", "evaluation_200.npy"]
    fitness = np.array([float(r["fitness_m"]) for r in read_rows(run / "evaluations.csv")])
    assert fitness[:100].max() < fitness.max()  # the best moved after 100: the test can tell
    final = np.load(run / "checkpoints" / "evaluation_200.npy")
    np.testing.assert_array_equal(final, np.load(run / "best_params.npy"))
    # the checkpoint at 100 is the best of the first 100: the best a 100-evaluation run finds
    short = train.main([*argv, "--evaluations", "100"])
    early = np.load(run / "checkpoints" / "evaluation_100.npy")
    np.testing.assert_array_equal(early, np.load(short / "best_params.npy"))
    config = enjoy.read_config(run)
    model = train.build_model(config)
    seconds = 8 * 0.2
    assert train.deterministic_speed(model, config, early) == pytest.approx(
        speed_cm_s(fitness[:100].max(), seconds)
    )
    with np.load(run / "population.npz", allow_pickle=False) as population:
        params, kept = population["params"], population["fitness"]
    assert params.shape == (10, 18) and kept.shape == (10,)
    assert kept[0] == baselines.RevDE.load(run / "model.zip").best_fitness
    assert (np.diff(kept) <= 0).all()  # best first
    np.testing.assert_array_equal(params[0], final)
    # survivors are evaluated candidates (evaluations.csv has 9 digits)
    assert np.abs(kept[:, None] - fitness[None]).min(axis=1).max() < 1e-8


def test_a_ppo_checkpoint_is_its_policy_after_the_update_that_reaches_it(tmp_path):
    # a constant learning rate: runs of other budgets learn alike up to where they part
    argv = ["--algo", "ppo", "--log-dir", str(tmp_path), *TINY]
    argv += ["-params", "n_envs:2", "learning_rate:0.01"]
    runs = {
        n: train.main([*argv, "--evaluations", str(n), "--name", f"ppo{n}"])
        for n in (110, 102, 100)
    }
    assert checkpoint_files(runs[110]) == ["evaluation_100.npy", "evaluation_110.npy"]
    checkpoint = {n: np.load(train.checkpoint_path(run, n)) for n, run in runs.items()}
    at_100 = np.load(train.checkpoint_path(runs[110], 100))
    # episode 100 ends the 50th rollout; its update runs in the 110 run, not in the 100 run,
    # whose last update is skipped (nothing would see it): the 102 run's final policy
    np.testing.assert_array_equal(at_100, checkpoint[102])
    assert not np.array_equal(at_100, checkpoint[100])
    config = enjoy.read_config(runs[102])
    final = enjoy.load_model(config, runs[102], train.make_env(config))
    np.testing.assert_array_equal(checkpoint[102], final.policy.parameters_to_vector())
    assert not (runs[110] / "population.npz").exists()  # PPO has none


def test_a_cma_es_run_keeps_its_mean_as_its_population(tmp_path):
    argv = ["--algo", "cmaes", "--evaluations", "20", "--log-dir", str(tmp_path), *TINY]
    run = train.main(argv)
    assert checkpoint_files(run) == ["evaluation_20.npy"]
    model = baselines.CMAES.load(run / "model.zip")
    with np.load(run / "population.npz", allow_pickle=False) as population:
        np.testing.assert_array_equal(population["params"], model.optimiser.mean[None])
        assert np.isnan(population["fitness"]).all() and population["fitness"].shape == (1,)


def test_checkpoints_are_written_whole_or_not_at_all(tmp_path, monkeypatch):
    path = tmp_path / "evaluation_1.npy"
    write_file(path, lambda file: np.save(file, np.arange(3.0)))

    def dies_halfway(file):
        file.write(b"\x93NUMPY")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_file(path, dies_halfway)
    np.testing.assert_array_equal(np.load(path), np.arange(3.0))  # the whole old file
    assert [p.name for p in tmp_path.iterdir()] == ["evaluation_1.npy"]  # no partial left


def test_progress_is_a_plain_line_at_a_fixed_interval_when_output_is_not_a_terminal(
    tmp_path, capsys, monkeypatch
):
    # captured output is no terminal: no bar, but a line every interval and one at the end
    import io

    from baselines import callbacks

    argv = ["--algo", "revde", "--evaluations", "20", "--log-dir", str(tmp_path), *TINY]
    train.main(argv)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("progress")]
    assert lines[-1].startswith("progress: 20/20 evaluations (100%), best so far ")
    assert "elapsed" in lines[-1]

    class Log:  # what ProgressLines reads of a FitnessLogger
        count, max_evaluations, best_so_far = 0, 40, 0.3

        def speed(self, fitness):
            return speed_cm_s(fitness, 30.0)

    clock = iter([0.0, 4.0, 10.0, 12.0, 25.0, 26.0])
    monkeypatch.setattr(callbacks.time, "monotonic", lambda: next(clock))
    out, log = io.StringIO(), Log()
    progress = callbacks.ProgressLines(log, interval=10, file=out)
    progress._on_training_start()  # t = 0
    for count in (10, 20, 30, 40):  # steps at t = 4, 10, 12, 25
        log.count = count
        progress._on_step()
    progress._on_training_end()  # t = 26
    assert out.getvalue().splitlines() == [
        "progress: 20/40 evaluations (50%), best so far 1.00 cm/s, 0:10 elapsed, about 0:10 left",
        "progress: 40/40 evaluations (100%), best so far 1.00 cm/s, 0:25 elapsed",
    ]
