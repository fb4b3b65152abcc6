"""Output folders: refuse to write into a folder that holds another run unless told to.

:func:`prepare_output_dir` is called by ``secplan learn`` and ``secplan reproduce`` before any
work: it checks that ``--out`` can be a folder (no regular file on its path), and when the folder
already holds files of a secplan run or report it refuses (exit code 2, naming what is there and
the options that allow it) unless ``force`` (the old run's files are then removed, so the folder
never mixes two runs) or ``resume`` (``learn`` continues the run).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Sequence
from pathlib import Path

from secplan.errors import InputError
from secplan.learning.run import RUN_FILES

__all__ = ["LEARN_RUN_FILES", "REPORT_FILES", "prepare_output_dir"]

LEARN_RUN_FILES: tuple[str, ...] = RUN_FILES
"""What ``secplan learn`` writes into its ``--out`` folder (``secplan.learning.run.RUN_FILES``)."""

REPORT_FILES: tuple[str, ...] = ("index.html", "index.md", "results.csv", "manifest.json", "figures", "runs")
"""What ``secplan reproduce`` writes into its ``--out`` folder (``figures`` and ``runs`` are folders)."""


def _blocking_file(path: Path) -> Path | None:
    """The first existing path on the way to ``path`` (itself included) that is not a folder."""
    p = Path(os.path.abspath(path))
    for q in [*reversed(p.parents), p]:
        if q.exists() and not q.is_dir():
            return q
    return None


def prepare_output_dir(out: str | os.PathLike[str], run_files: Sequence[str], *, option: str = "--out",
                       force: bool = False, resume: bool = False, what: str = "a run",
                       allow: str = "--force to replace it") -> Path:
    """Check ``out`` before anything is computed and return it as a :class:`Path`.

    Raises
    ------
    ValueError
        ``out`` or one of its parents is a regular file; or ``out`` holds some of ``run_files``
        and neither ``force`` nor ``resume`` is set (the message lists them and ``allow``).
    """
    out = Path(out)
    block = _blocking_file(out)
    if block is not None:
        where = "is" if block == Path(os.path.abspath(out)) else f"is inside {block}, which is"
        raise InputError(f"{option} {out}: {where} a file, not a folder")
    if resume or not out.is_dir():
        return out
    present = sorted(n for n in run_files if (out / n).exists())
    if not present:
        return out
    if not force:
        shown = ", ".join(present)
        raise InputError(f"{option} {out}: holds {what} ({shown}); use {allow}, or choose an empty folder")
    for name in present:
        p = out / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()
    return out
