"""The console scripts of the package (``[project.scripts]``), beside ``python -m``.

==================  ===================================  ================================
command             the same as                          exit status
==================  ===================================  ================================
``modbot-train``    ``python -m baselines.train``        0; 2 for a bad command line
``modbot-enjoy``    ``python -m baselines.enjoy``        0; 2 for a bad command line
``modbot-study``    ``python -m baselines.study``        1 where a run failed
``modbot-rl-zoo``   ``python -m baselines.rl_zoo``       RL Zoo's
``modbot-plot``     ``python -m baselines.plot``         0; 2 for a bad command line
==================  ===================================  ================================

Each takes its command line from ``sys.argv`` and returns the exit status that the
``python -m`` form exits with (the ``main`` functions return what they made, a run
folder or a speed, which a console script would print as an error).
"""

from __future__ import annotations

__all__ = ["enjoy", "plot", "rl_zoo", "study", "train"]


def train() -> int:
    """``modbot-train``: :func:`baselines.train.main`."""
    from baselines.train import main

    main()
    return 0


def enjoy() -> int:
    """``modbot-enjoy``: :func:`baselines.enjoy.main`."""
    from baselines.enjoy import main

    return 0 if main() is not None else 1


def study() -> int:
    """``modbot-study``: :func:`baselines.study.__main__.main`."""
    from baselines.study.__main__ import main

    return main()


def rl_zoo() -> int:
    """``modbot-rl-zoo``: :func:`baselines.rl_zoo.main`."""
    from baselines.rl_zoo import main

    main()
    return 0


def plot() -> int:
    """``modbot-plot``: :func:`baselines.plot.main`."""
    from baselines.plot import main

    main()
    return 0
