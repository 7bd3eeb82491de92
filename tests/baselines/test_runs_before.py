"""Run folders that ``baselines.train`` wrote before its configuration held objects.

``tests/data/runs_before_config`` holds two run folders made by the code of commit
bc38a66 (``python -m baselines.train --algo revde --policy cpg --evaluations 4
--max-episode-steps 5`` and ``--algo ppo --evaluations 2 --max-episode-steps 2 -params
n_envs:2``; TensorBoard's event files left out) and the ``config.json`` of a third
(``--algo cmaes --policy ann --body "C[F:H0-B0,Bk:H0-B0]" --timestep 0.001 --env-kwargs
torque_limit:0.9``, whose 50 MB ``model.zip`` is left out). Each must still load,
replay what it says it learned, and plot.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import modbot_gym.env
from baselines import enjoy, plot, train
from modbot_gym.model import resolve_physics

BEFORE = Path(__file__).parent.parent / "data" / "runs_before_config"


@pytest.fixture
def runs(tmp_path):
    """A copy of the old run folders (nothing may be written into the repository's)."""
    shutil.copytree(BEFORE, tmp_path / "runs")
    return tmp_path / "runs"


@pytest.mark.parametrize("name", ["revde_cpg_spider", "ppo_drl_spider"])
def test_an_old_run_folder_replays_what_it_learned(runs, name):
    run = runs / name
    ran = json.loads((run / "config.json").read_text())["ran"]
    assert enjoy.main(["--run", str(run)]) == pytest.approx(
        ran["deterministic_speed_cm_s"], rel=1e-6
    )
    _, label, speeds = plot.read_run(run)
    assert len(speeds) == ran["evaluations"] and label.endswith(f", {name})")


def test_an_old_config_with_overrides_loads_its_body_and_physics(runs):
    config = enjoy.read_config(runs / "cmaes_ann_body")
    assert str(config.body) == "C[F:H0-B0,Bk:H0-B0]" and config.robot is None
    env = train.make_env(config).unwrapped
    assert env.model.opt.timestep == 0.001 and env.frame_skip == 200
    np.testing.assert_allclose(env.model.actuator_forcerange[:, 1], 0.9)
    env.close()


def test_an_old_config_is_read_as_objects_and_round_trips_through_plain_json(runs):
    config = enjoy.read_config(runs / "cmaes_ann_body")
    assert config.preset == "paper" and config.env_kwargs == {}
    assert config.physics == resolve_physics("paper", timestep=0.001, torque_limit=0.9)
    assert config.total_timesteps == 12 and config.params == {"popsize": 4}
    for name in ("revde_cpg_spider", "ppo_drl_spider", "cmaes_ann_body"):
        old = enjoy.read_config(runs / name)
        written = json.loads(json.dumps(old.to_dict(), allow_nan=False))  # plain JSON
        assert train.TrainConfig.from_dict(written) == old


def test_no_model_is_built_to_check_or_load_a_config(runs, monkeypatch):
    def compiled(*args, **kwargs):
        raise AssertionError("a MuJoCo model was built")

    monkeypatch.setattr(modbot_gym.env, "build_model", compiled)
    config = enjoy.read_config(runs / "cmaes_ann_body")
    assert train.TrainConfig.from_dict(config.to_dict()) == config
    args = train.TrainArgs(algo="revde", robot="gecko", timestep=0.001)
    assert args.config().physics.timestep == 0.001
    with pytest.raises(ValueError, match=r"^env_kwargs: control_frequency must be > 0"):
        train.TrainArgs(algo="revde", env_kwargs={"control_frequency": 0}).config()
