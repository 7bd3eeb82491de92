"""RevDE and CMA-ES inside RL Zoo's experiment manager, with this package's files."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import modbot_gym
from baselines import rl_zoo

REPO = Path(__file__).resolve().parents[2]


def skip_without_rl_zoo() -> None:
    # not pytest.importorskip: importing rl_zoo3 patches Gymnasium's TimeLimit for the
    # whole test session, so RL Zoo runs in processes of its own
    if importlib.util.find_spec("rl_zoo3") is None:
        pytest.skip("rl_zoo3 is not installed")


@pytest.mark.parametrize("algo", ["ppo", "paper_ppo", "revde", "cmaes"])
def test_every_hyperparameter_file_covers_every_modbot_robot(algo):
    yaml = pytest.importorskip("yaml")
    table = yaml.safe_load(rl_zoo.hyperparams_file(algo).read_text())
    for name in modbot_gym.SUITE:
        settings = table[modbot_gym.env_id(name)]
        assert settings["n_timesteps"] == 150_000 and "policy" in settings


def test_register_adds_the_algorithms_to_rl_zoo():
    skip_without_rl_zoo()
    code = (
        "from baselines import rl_zoo; rl_zoo.register(); from rl_zoo3.utils import ALGOS; "
        "print(ALGOS['revde'].__name__, ALGOS['cmaes'].__name__)"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split() == ["RevDE", "CMAES"]


@pytest.mark.parametrize("algo", ["revde", "cmaes"])
def test_rl_zoo_trains_and_its_eval_freq_fires(tmp_path, algo):
    skip_without_rl_zoo()
    argv = [sys.executable, "-m", "baselines.rl_zoo", "--algo", algo, "--env"]
    argv += ["ModBot-Gecko-v0", "-n", "24", "--eval-freq", "8", "--eval-episodes", "1"]
    argv += ["-f", str(tmp_path), "--seed", "0", "--env-kwargs", "max_episode_steps:3"]
    argv += ["physics:'fast'"]
    result = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    run = tmp_path / algo / "ModBot-Gecko-v0_1"
    assert (run / "ModBot-Gecko-v0.zip").is_file() and (run / "best_model.zip").is_file()
    np.testing.assert_array_equal(np.load(run / "evaluations.npz")["timesteps"], [8, 16, 24])
    # and RL Zoo's enjoy replays it, and so does baselines.enjoy
    argv = [sys.executable, "-m", "baselines.rl_zoo", "enjoy", "--algo", algo, "--env"]
    argv += ["ModBot-Gecko-v0", "-f", str(tmp_path), "-n", "6", "--no-render"]
    result = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Episode Length 3" in result.stdout
    argv = [sys.executable, "-m", "baselines.enjoy", "--run", str(run), "--draws", "2"]
    result = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert f"{run}: " in result.stdout and "cm/s" in result.stdout


@pytest.mark.parametrize("algo", ["revde", "cmaes"])
def test_rl_zoo_optimizes_the_hyperparameters_with_optuna(tmp_path, algo):
    skip_without_rl_zoo()
    argv = [sys.executable, "-m", "baselines.rl_zoo", "--algo", algo, "--env"]
    argv += ["ModBot-Gecko-v0", "-n", "20", "-f", str(tmp_path), "--seed", "0", "-optimize"]
    argv += ["--n-trials", "2", "--n-evaluations", "2", "--eval-episodes", "1"]
    argv += ["--no-optim-plots", "--env-kwargs", "max_episode_steps:2", "physics:'fast'"]
    result = subprocess.run(argv, cwd=REPO, capture_output=True, text=True, timeout=300)
    log = result.stdout + result.stderr
    assert "Trial 1 finished with value" in log, log[-2000:]
    sampled = rl_zoo.SAMPLERS[algo].__name__  # its parameters, as optuna reports them
    assert {"revde": "'population_size'", "cmaes": "'popsize'"}[algo] in log, sampled
    # RL Zoo writes its report of the trials with pandas (of its "plots" extra)
    assert result.returncode == 0 or "No module named 'pandas'" in log, log[-2000:]


def test_enjoy_refuses_an_rl_zoo_run_that_it_would_have_to_unpickle(tmp_path, capsys):
    from baselines import enjoy

    args = tmp_path / "ModBot-Gecko-v0" / "args.yml"
    args.parent.mkdir()
    for text, message in [
        (
            "!!python/object/apply:collections.OrderedDict\n- - - algo\n    - ppo\n"
            "  - - env\n    - ModBot-Gecko-v0\n",
            "is an RL Zoo run of ppo, whose model file is a pickle: replay it with "
            "python -m rl_zoo3.enjoy",
        ),
        ("!!python/object/apply:os.system [ls]", "is not RL Zoo's plain YAML"),
    ]:
        args.write_text(text)
        with pytest.raises(SystemExit) as exit_:
            enjoy.main(["--run", str(tmp_path)])
        assert exit_.value.code == 2
        assert message in capsys.readouterr().err
