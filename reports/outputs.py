"""Output folders: refuse to write into a folder that holds another run unless told to.

:func:`check_writable` is called by every command that writes, before any work: a regular file
on the path of ``--out`` is refused, and so is a folder where no file can be created (a probe
file is created and removed; no folder is created). :func:`prepare_output_dir` is called by
``secplan learn`` and ``secplan reproduce``: when the folder already holds files of a secplan run
or report it refuses (exit code 2, naming what is there and the options that allow it) unless
``force`` (the old run's files are then removed, so the folder never mixes two runs) or
``resume`` (``learn`` continues the run). :func:`prepare_sweep_dir` is the same for ``secplan
sweep``, which also refuses files it did not write and continues only a sweep of the same plan
(:func:`secplan.reports.studies.plan_digest`).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from secplan.errors import InputError
from secplan.learning.run import RUN_FILES

__all__ = ["LEARN_RUN_FILES", "REPORT_FILES", "SWEEP_FILES", "check_writable", "prepare_output_dir",
           "prepare_sweep_dir", "first_missing", "undo_start"]

LEARN_RUN_FILES: tuple[str, ...] = RUN_FILES
"""What ``secplan learn`` writes into its ``--out`` folder (``secplan.learning.run.RUN_FILES``)."""

REPORT_FILES: tuple[str, ...] = ("index.html", "index.md", "results.csv", "manifest.json", "figures", "runs")
"""What ``secplan reproduce`` writes into its ``--out`` folder (``figures`` and ``runs`` are folders)."""

SWEEP_FILES: tuple[str, ...] = ("plan.json", "results.csv", "index.html", "index.md", "manifest.json", "figures",
                                "runs", "exact")
"""What ``secplan sweep`` writes into its ``--out`` folder (``figures``, ``runs`` and ``exact`` are folders)."""


def _blocking_file(path: Path) -> Path | None:
    """The first existing path on the way to ``path`` (itself included) that is not a folder."""
    p = Path(os.path.abspath(path))
    for q in [*reversed(p.parents), p]:
        if q.exists() and not q.is_dir():
            return q
    return None


def first_missing(path: str | os.PathLike[str]) -> Path | None:
    """The outermost folder on the way to ``path`` (itself included) that does not exist: what
    writing into ``path`` creates; None when ``path`` exists."""
    p = Path(os.path.abspath(path))
    for q in [*reversed(p.parents), p]:
        if not q.exists():
            return q
    return None


def check_writable(out: str | os.PathLike[str], *, option: str = "--out", folder: bool = True) -> Path:
    """Check, before any work, that files can be written at ``out`` (a folder, or a file when
    ``folder`` is false) and return it as a :class:`Path`. A probe file is created and removed
    in ``out`` or, when it does not exist yet, in its nearest existing parent; nothing else is
    created (an unwritable place is found whoever runs: permissions, a read-only file system,
    ``/proc``).

    Raises
    ------
    InputError
        A regular file on the path (or ``out`` itself, for a folder), a folder where a file is
        asked, or no file can be created there; the message names ``option`` and ``out``.
    """
    out = Path(out)
    block = _blocking_file(out if folder else out.parent)
    if block is not None:
        where = "is" if block == Path(os.path.abspath(out)) else f"is inside {block}, which is"
        raise InputError(f"{option} {out}: {where} a file, not a folder")
    if not folder and out.is_dir():
        raise InputError(f"{option} {out}: is a folder, not a file")
    missing = first_missing(out if folder else out.parent)
    base = missing.parent if missing is not None else (out if folder else out.parent)
    try:
        fd, probe = tempfile.mkstemp(dir=base, prefix=".secplan-probe-")
    except OSError as exc:
        inside = "in it" if base == out else f"in {base}"
        raise InputError(f"{option} {out}: cannot be written: no file can be created {inside} "
                         f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(probe)
    return out


def _remove(out: Path, names: Sequence[str]) -> None:
    """Remove the files and folders ``names`` of ``out`` (a secplan run's own)."""
    for name in names:
        p = out / name
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()


def prepare_output_dir(out: str | os.PathLike[str], run_files: Sequence[str], *, option: str = "--out",
                       force: bool = False, resume: bool = False, what: str = "a run",
                       allow: str = "--force to replace it") -> Path:
    """Check ``out`` before anything is computed and return it as a :class:`Path`.

    Raises
    ------
    InputError
        ``out`` is not writable (:func:`check_writable`); or ``out`` holds some of ``run_files``
        and neither ``force`` nor ``resume`` is set (the message lists them and ``allow``).
    """
    out = check_writable(out, option=option)
    if resume or not out.is_dir():
        return out
    present = sorted(n for n in run_files if (out / n).exists())
    if not present:
        return out
    if not force:
        held = _another_kind(out, run_files) or f"{what} ({', '.join(present)})"
        raise InputError(f"{option} {out}: holds {held}; use {allow}, or choose an empty folder")
    _remove(out, present)
    return out


def _listed(names: Sequence[str], k: int = 6) -> str:
    names = list(names)
    return ", ".join(names[:k]) + (f", ... ({len(names)} in all)" if len(names) > k else "")


def _read_json(path: Path) -> Any:
    """The JSON document at ``path``, or None (missing, unreadable, not JSON)."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _digest_of(doc: Any, plan_digest: Callable[[Any], str]) -> str | None:
    """The ``plan_digest`` of a ``plan.json`` document, or None when it is not one."""
    try:
        return plan_digest(doc)
    except (KeyError, TypeError, AttributeError):
        return None


def _other_run(out: Path, ours: Sequence[str]) -> str:
    """What a folder without a ``plan.json`` holds of secplan's (``ours``: the names there that
    secplan writes), in words."""
    shown = _listed(ours)
    if any(n in ours for n in ("checkpoint.json", "checkpoint.npz", "strategy.npz")):
        return f"a learning run ({shown})"
    manifest = _read_json(out / "manifest.json") if "manifest.json" in ours else None
    if isinstance(manifest, dict) and manifest.get("kind") == "sweep":
        return f"a sweep report without its plan.json ({shown})"
    if "manifest.json" in ours or "index.html" in ours:
        return f"a reproduce report ({shown})"
    return f"secplan outputs of no sweep plan ({shown})"


def _another_kind(out: Path, run_files: Sequence[str]) -> str | None:
    """The run of another command in ``out`` (not the kind whose files are ``run_files``), in
    words, or None."""
    ours = sorted(n for n in os.listdir(out) if n in set(SWEEP_FILES) | set(REPORT_FILES) | set(LEARN_RUN_FILES))
    if "plan.json" in ours and "plan.json" not in run_files:
        return f"a sweep ({_listed(ours)})"
    if "checkpoint.json" in ours and "checkpoint.json" not in run_files:
        return f"a learning run ({_listed(ours)})"
    if "index.html" in ours and "index.html" not in run_files:
        return f"a reproduce report ({_listed(ours)})"
    return None


def prepare_sweep_dir(out: str | os.PathLike[str], plan: Mapping[str, Any], plan_digest: Callable[[Any], str], *,
                      option: str = "--out", force: bool = False, resume: bool = False) -> Path:
    """Check the ``--out`` of ``secplan sweep`` against the sweep's plan document
    (:func:`secplan.reports.studies.plan_document`) and return it as a :class:`Path`;
    ``plan_digest`` is :func:`secplan.reports.studies.plan_digest` (passed in: this module is
    imported by commands that do not load Dask).

    An empty or new folder is used as it is. A folder that holds anything else is refused, the
    message naming what is there (a sweep of another spec, a learning run, a reproduce report,
    files that ``secplan sweep`` does not write), unless ``resume`` and it holds a sweep of the
    same plan (the same :func:`secplan.reports.studies.plan_digest`) or of a plan that this one
    extends (every task and exact solve there is in this plan: more seeds, budgets or models) --
    the finished tasks are then skipped -- or ``force``: whatever secplan wrote there is removed
    first, other files are kept.

    Raises
    ------
    InputError
        What is described above, and ``force`` with ``resume``.
    """
    out = Path(out)
    if force and resume:
        raise InputError("--force and --resume: choose one (--resume continues the sweep in --out, "
                         "--force replaces what is there)")
    entries = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    known = set(SWEEP_FILES) | set(REPORT_FILES) | set(LEARN_RUN_FILES)
    ours = [n for n in entries if n in known]
    foreign = [n for n in entries if n not in known]
    if force:
        _remove(out, ours)
        return out
    if "plan.json" in ours:
        doc = _read_json(out / "plan.json")
        digest = _digest_of(doc, plan_digest)
        if digest is None:
            there = "a plan.json that is not a secplan sweep plan"
        else:
            name = doc.get("name") if isinstance(doc.get("name"), str) else "?"
            spec = f", {doc['spec']}" if isinstance(doc.get("spec"), str) else ""
            if digest == plan["digest"]:
                if resume:
                    return out
                runs = [t.get("run_dir") for t in doc["tasks"] if isinstance(t, dict)]
                done = sum(isinstance(r, str) and (out / r / "result.json").is_file() for r in runs)
                raise InputError(f"{option} {out}: holds this sweep (spec {name!r}{spec}; plan.json, {done} of "
                                 f"{len(runs)} tasks finished); use --resume to continue it or --force to replace it")
            theirs = {str(t.get("digest")) for t in doc["tasks"] if isinstance(t, dict)}
            mine = {str(t["digest"]) for t in plan["tasks"]}
            solved = {str(x.get("problem")) for x in doc["exact"] if isinstance(x, dict)}
            if theirs <= mine and solved <= {str(x["problem"]) for x in plan["exact"]}:
                # this spec extends that one (more seeds, budgets, models): nothing there is lost
                if resume:
                    return out
                raise InputError(f"{option} {out}: holds a sweep of spec {name!r}{spec} (plan.json: {len(theirs)} "
                                 f"tasks, all among the {len(mine)} of this spec); use --resume to extend it "
                                 "or --force to replace it")
            there = (f"a sweep of spec {name!r}{spec} (plan.json: {len(theirs)} tasks, {len(theirs & mine)} of them "
                     f"among the {len(mine)} of this spec)")
        if resume:
            raise InputError(f"--resume: {option} {out} holds {there}, not this sweep; choose its folder, "
                             "or use --force to replace it")
        raise InputError(f"{option} {out}: holds {there}; use --force to replace it, or choose an empty folder")
    parts = []
    if ours:
        parts.append(_other_run(out, ours))
    if foreign:
        parts.append(f"{len(foreign)} file{'s' if len(foreign) > 1 else ''} not written by secplan sweep "
                     f"({_listed(foreign)})")
    if resume:
        held = f"; it holds {' and '.join(parts)}" if parts else ""
        raise InputError(f"--resume: {option} {out} holds no sweep to continue (no plan.json){held}")
    if parts:
        allow = "--force to replace it" if ours else "--force to write there anyway (they are kept)"
        raise InputError(f"{option} {out}: holds {' and '.join(parts)}; use {allow}, or choose an empty folder")
    return out


def undo_start(out: str | os.PathLike[str], written: Sequence[str], created: Path | None) -> None:
    """Undo the start of a run that failed before it computed anything: remove the files
    ``written`` into ``out`` and, when ``created`` (:func:`first_missing` before the start) is
    not None, the folders from ``out`` up to ``created`` that are empty."""
    out = Path(os.path.abspath(out))
    for name in written:
        (out / name).unlink(missing_ok=True)
    if created is None:
        return
    for q in [out, *out.parents]:
        try:
            q.rmdir()
        except OSError:  # not empty (or gone): what is left is not ours
            return
        if q == created:
            return
