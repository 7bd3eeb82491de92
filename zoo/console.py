"""The console scripts of the zoo (``[project.scripts]``), beside ``python -m``.

=========================  ==============================
command                    the same as
=========================  ==============================
``modbot-zoo-generate``    ``python -m zoo.generate``
``modbot-zoo-draw``        ``python -m zoo.draw``
``modbot-zoo-descriptors`` ``python -m zoo.descriptors``
=========================  ==============================

Each takes its command line from ``sys.argv`` and returns exit status 0 (2 for a bad
command line, as the ``python -m`` form): the ``main`` functions return what they made,
which a console script would print as an error.
"""

from __future__ import annotations

__all__ = ["descriptors", "draw", "generate"]


def generate() -> int:
    """``modbot-zoo-generate``: :func:`zoo.generate.main`."""
    from zoo.generate import main

    main()
    return 0


def draw() -> int:
    """``modbot-zoo-draw``: :func:`zoo.draw.main`."""
    from zoo.draw import main

    main()
    return 0


def descriptors() -> int:
    """``modbot-zoo-descriptors``: :func:`zoo.descriptors.main`."""
    from zoo.descriptors import main

    main()
    return 0
