"""enjoy replays run folders from anyone: nothing in them is unpickled, bad files exit 2."""

import base64
import json
import pickle
import zipfile

import numpy as np
import pytest

from baselines import enjoy, evaluate, train
from baselines.ppo import PaperPPO

TINY = ["--physics", "fast", "--max-episode-steps", "8"]


def evil_pickle(marker) -> bytes:
    """A pickle that writes ``marker`` when it is loaded: what a doctored file carries."""

    class Evil:
        def __reduce__(self):
            return (exec, (f"open({str(marker)!r}, 'w').write('ran')",))

    return pickle.dumps(Evil())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    logs = tmp_path_factory.mktemp("logs")
    revde = train.main(["--algo", "revde", "--evaluations", "10", "--log-dir", str(logs), *TINY])
    ppo_argv = ["--algo", "ppo", "--evaluations", "4", "--log-dir", str(logs), *TINY]
    ppo = train.main([*ppo_argv, "-params", "n_envs:2", "vec_env:dummy"])
    return {"revde": revde, "ppo": ppo}


def copy_run(run, to):
    to.mkdir()
    for path in run.iterdir():
        if path.is_file():
            (to / path.name).write_bytes(path.read_bytes())
    return to


def rewrite_member(zip_path, name, data: bytes):
    with zipfile.ZipFile(zip_path) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    members[name] = data
    with zipfile.ZipFile(zip_path, "w") as archive:
        for n, content in members.items():
            archive.writestr(n, content)


def other_body(run, body: str) -> None:
    """config.json says another body than the one model.zip was trained on."""
    config = json.loads((run / "config.json").read_text())
    config["config"]["body"] = body
    (run / "config.json").write_text(json.dumps(config))


def enjoy_fails(run, capsys) -> str:
    with pytest.raises(SystemExit) as caught:
        enjoy.main(["--run", str(run)])
    assert caught.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_a_doctored_ppo_model_zip_is_replayed_without_running_its_code(runs, tmp_path, capsys):
    run = copy_run(runs["ppo"], tmp_path / "run")
    marker = tmp_path / "ran"
    with zipfile.ZipFile(run / "model.zip") as archive:
        data = json.loads(archive.read("data"))
    payload = base64.b64encode(evil_pickle(marker)).decode()
    data["doctored"] = {":type:": "<class 'NoneType'>", ":serialized:": payload}
    rewrite_member(run / "model.zip", "data", json.dumps(data).encode())

    speed = enjoy.main(["--run", str(run)])

    assert np.isfinite(speed) and not marker.exists()
    PaperPPO.load(run / "model.zip")  # SB3's own loader unpickles it: the code runs
    assert marker.read_text() == "ran"


def test_doctored_policy_weights_are_refused_in_one_line(runs, tmp_path, capsys):
    run = copy_run(runs["ppo"], tmp_path / "run")
    marker = tmp_path / "ran"
    rewrite_member(run / "model.zip", "policy.pth", evil_pickle(marker))
    err = enjoy_fails(run, capsys)
    assert "model.zip: its policy weights do not load" in err and not marker.exists()


def test_a_pickled_black_box_model_is_refused_in_one_line(runs, tmp_path, capsys):
    run = copy_run(runs["revde"], tmp_path / "run")
    marker = tmp_path / "ran"
    with zipfile.ZipFile(run / "model.zip", "w") as archive:
        archive.writestr("data", json.dumps({"x": 1}))
        archive.writestr("pytorch_variables.pth", evil_pickle(marker))
    err = enjoy_fails(run, capsys)
    assert "model.zip: no state.json in it" in err and not marker.exists()


def test_a_pickled_best_params_is_refused_without_running_it(runs, tmp_path, capsys):
    run = copy_run(runs["revde"], tmp_path / "run")
    marker = tmp_path / "ran"
    (run / "best_params.npy").write_bytes(evil_pickle(marker))
    assert "best_params.npy is not a readable array" in enjoy_fails(run, capsys)
    assert not marker.exists()


@pytest.mark.parametrize(
    ("doctor", "message"),
    [
        (
            lambda run: (run / "config.json").write_text('{"config": {"algo": "rev'),
            "not readable JSON",
        ),
        (lambda run: (run / "config.json").write_text('{"config": {}}'), "is not a run's config"),
        (lambda run: (run / "best_params.npy").unlink(), "holds no best_params.npy"),
        (lambda run: np.save(run / "best_params.npy", np.full(18, np.nan)), "non-finite values"),
        (lambda run: np.save(run / "best_params.npy", np.zeros(3)), "not the policy's 18"),
        (lambda run: (run / "model.zip").write_bytes(b"PK\x03\x04broken"), "not a readable zip"),
        (lambda run: other_body(run, "C[F:H0-B0]"), "spaces"),
    ],
)
def test_a_damaged_run_folder_gets_one_line_naming_the_file(
    runs, tmp_path, capsys, doctor, message
):
    run = copy_run(runs["revde"], tmp_path / "run")
    doctor(run)
    assert message in enjoy_fails(run, capsys)


@pytest.mark.parametrize("algo", ["revde", "ppo"])
def test_draws_score_the_controller_as_evaluate_does(runs, algo, capsys):
    speed = enjoy.main(["--run", str(runs[algo]), "--draws", "3"])
    out = capsys.readouterr().out.splitlines()
    assert out[1].startswith("3 draws under implicitfast:0.002, cm/s: ")
    shown = [float(v.split()[0]) for v in out[1].split("cm/s: ")[1].split(", ")]
    config = enjoy.read_config(runs[algo])
    env = train.make_env(config)
    model = enjoy.load_model(config, runs[algo], env)
    model.policy.load_from_vector(enjoy.read_best(config, model, runs[algo]))
    score = evaluate(model, env, 3, nthread=1)
    np.testing.assert_allclose(shown, score.speeds, atol=0.005)
    assert not np.allclose(shown, speed, atol=0.005)  # perturbed: not the one episode
    assert out[2] == f"perturbed starts: {score}; {score.mean / speed:.0%} of the episode " + (
        "from the start state"
    )


@pytest.mark.parametrize("draws", ["0", "1"])
def test_draws_below_two_are_refused_in_one_line(runs, capsys, draws):
    with pytest.raises(SystemExit) as caught:
        enjoy.main(["--run", str(runs["revde"]), "--draws", draws])
    assert caught.value.code == 2
    message = f"--draws must be in [2, 10000] (an interval needs two), got {draws}"
    assert capsys.readouterr().err.strip().endswith(message)


def test_video_alone_writes_the_gait_into_the_run_folder(runs, tmp_path, capsys):
    run = copy_run(runs["revde"], tmp_path / "run")
    speed = enjoy.main(["--run", str(run), "--video"])
    assert (run / enjoy.DEFAULT_VIDEO).read_bytes()[:6] == b"GIF89a"
    named = tmp_path / "gait.webp"
    assert enjoy.main(["--video", str(named), "--run", str(run)]) == speed
    assert named.read_bytes()[8:12] == b"WEBP"
    assert capsys.readouterr().out.splitlines()[-1] == f"wrote {named}"
