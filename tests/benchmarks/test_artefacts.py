"""The artefacts figure runs one gait under every condition of the screen and draws it."""

import numpy as np

from benchmarks import artefacts, screen


def test_one_gait_under_every_condition_is_drawn(tmp_path, capsys):
    out = tmp_path / "artefacts.png"
    tracks = artefacts.main(["--robot", "gecko", "--gaits", "2", "--integration",
                             "implicitfast:0.004", "--out", str(out)])  # fmt: skip
    assert out.stat().st_size > 10_000
    assert list(tracks) == list(screen.CONDITIONS)
    assert all(xy.shape == (150, 2) for xy in tracks.values())
    # the springs and the damping change the gait's path; nothing else runs it differently
    assert not np.allclose(tracks["paper"], tracks["root-spring"])
    printed = capsys.readouterr().out
    assert "pulls back" in printed and printed.count("m from the start") == 7
