"""``python -m baselines.train``: :func:`baselines.train.main`."""

from baselines.train import main

if __name__ == "__main__":
    main()
