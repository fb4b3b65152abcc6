"""Progress on stderr for the long steps of a command (building the product, solving, evaluating).

:func:`phase` shows a tqdm bar with the step's name and elapsed time on stderr while the step
runs, refreshed twice a second from a helper thread; it appears only once the step has taken
more than ``delay`` seconds, so quick commands stay quiet. The steps have no known length (the
solver's number of strategy evaluations is not known in advance), so the bar counts time.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["phase"]


@contextmanager
def phase(desc: str, *, delay: float = 1.0, interval: float = 0.5) -> Iterator[None]:
    """Show ``desc`` and the elapsed seconds on stderr while the body runs (after ``delay``)."""
    from tqdm import tqdm

    bar = tqdm(total=None, desc=desc, file=sys.stderr, delay=delay, leave=False, dynamic_ncols=True,
               bar_format="{desc}: {elapsed}")
    stop = threading.Event()

    def tick() -> None:
        while not stop.wait(interval):
            bar.refresh()

    t = threading.Thread(target=tick, daemon=True)
    t.start()
    try:
        yield
    finally:
        stop.set()
        t.join()
        bar.close()
