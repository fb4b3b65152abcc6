"""The ``secplan`` command line in a fresh process, as a user runs it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def secplan(*args: str, cwd: Path | str | None = None, timeout: float = 600,
            check: bool = False) -> subprocess.CompletedProcess[str]:
    """Run ``secplan ARGS...`` (``python -m secplan.reports.cli``, the installed package) with the
    Agg backend; ``check=True`` fails the test with both streams when the exit status is not 0."""
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "-m", "secplan.reports.cli", *map(str, args)], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=timeout)
    if check and r.returncode != 0:
        raise AssertionError(f"secplan {' '.join(map(str, args))}: exit {r.returncode}\n"
                             f"stdout:\n{r.stdout}\nstderr:\n{r.stderr}")
    return r
