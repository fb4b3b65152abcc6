"""Progress on stderr for the long steps of a command (building the product, solving, evaluating).

:func:`phase` shows a tqdm bar with the step's name and elapsed time on stderr while the step
runs, refreshed twice a second from a helper thread; it appears only once the step has taken
more than ``delay`` seconds, so quick commands stay quiet. The steps have no known length (the
solver's number of strategy evaluations is not known in advance), so the bar counts time. A step
that ends normally clears its line; one that raises leaves it, ended by a newline, so that the
error message after it starts a line of its own.
"""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["phase"]


@contextmanager
def phase(desc: str, *, delay: float = 1.0, interval: float = 0.5, show: bool = True) -> Iterator[None]:
    """Show ``desc`` and the elapsed seconds on stderr while the body runs (after ``delay``);
    nothing when ``show`` is false (``--quiet``)."""
    from tqdm import tqdm

    if not show:
        yield
        return

    bar = tqdm(total=None, desc=desc, file=sys.stderr, delay=delay, leave=False, dynamic_ncols=True,
               bar_format="{desc}: {elapsed}")
    stop = threading.Event()

    def tick() -> None:
        while not stop.wait(interval):
            bar.update(0)  # not refresh(): update shows nothing before `delay`, and close() then knows the line is shown

    t = threading.Thread(target=tick, daemon=True)
    t.start()
    try:
        yield
    except BaseException:
        bar.leave = True  # close() ends the shown line with a newline instead of clearing it
        raise
    finally:
        stop.set()
        t.join()
        bar.close()
