"""The date and the machine's load, printed by every benchmark that times something.

A timing says little without the load it was taken under: on a shared machine the
absolute seconds are upper bounds, and only ratios measured side by side in one run
compare. Each timing benchmark prints :func:`machine_line` before it starts and again
when it ends, so its stored output carries both.
"""

from __future__ import annotations

import os
import time


def machine_line(when: str = "at the start") -> str:
    """``2026-12-18 10:58 UTC, 2 cores, load average 1.52 / 1.60 / 1.71 (1, 5, 15 min)
    at the start``."""
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    loads = " / ".join(f"{value:.2f}" for value in os.getloadavg())
    return f"{stamp}, {os.cpu_count()} cores, load average {loads} (1, 5, 15 min) {when}"
