"""Atomic file writes: an interrupted run never leaves a half-written file behind; and the
versioned artefact of arrays plus manifest (``.npz`` and JSON, docs/style.md §14) that strategy files
and learning checkpoints share."""

from __future__ import annotations

import errno
import math
import io
import json
import os
import tempfile
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["write_atomic", "package_versions", "json_number", "write_archive", "read_manifest", "read_arrays"]


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then ``os.replace``).

    The file gets the permissions of a plain ``open(path, "w")``: ``0o666`` less the process's umask
    (``tempfile.mkstemp`` alone would leave every output ``0o600``, unreadable by colleagues).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "x.txt"
    >>> write_atomic(p, "hello"); p.read_text()
    'hello'
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix="-" + os.path.basename(path))
    except FileExistsError:  # a regular file where a folder must be
        raise NotADirectoryError(errno.ENOTDIR, "a file is in the way of this folder", folder) from None
    except OSError as exc:  # name the file the user asked for, not the temporary one
        raise type(exc)(exc.errno, exc.strerror, path) from None
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        _discard(tmp)
        raise type(exc)(exc.errno, exc.strerror, path) from None
    except BaseException:
        _discard(tmp)
        raise


def _discard(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass


def _umask() -> int:
    """The process's umask (read without changing it where Linux shows it, else set and restored)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    old = os.umask(0o022)
    os.umask(old)
    return old


def package_versions(*names: str) -> dict[str, str | None]:
    """Python's version and the installed versions of ``names`` (distribution names; ``None``
    when not installed), for run manifests.

    Examples
    --------
    >>> v = package_versions("numpy", "no-such-package-xyz")
    >>> sorted(v), v["no-such-package-xyz"] is None
    (['no-such-package-xyz', 'numpy', 'python'], True)
    """
    import platform
    from importlib import metadata

    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def json_number(x: float) -> float | None:
    """``x`` as a float for a JSON document, or None where it is NaN or infinite (JSON has neither).

    >>> json_number(0.25), json_number(float("nan")), json_number(float("inf"))
    (0.25, None, None)
    """
    x = float(x)
    return x if math.isfinite(x) else None


def write_archive(directory: str | os.PathLike[str], npz: str, arrays: Mapping[str, Any], manifest_name: str,
                  manifest: Mapping[str, Any]) -> Path:
    """Write ``arrays`` as the numpy archive ``directory/npz``, then ``manifest`` as the JSON
    file ``directory/manifest_name``, each atomically (the manifest last, so that a run killed
    in between leaves a manifest that does not describe the arrays); returns the directory.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = write_archive(pathlib.Path(tempfile.mkdtemp()) / "a", "a.npz", {"x": [1, 2]}, "a.json",
    ...                   {"schema": "demo", "schema_version": 1})
    >>> read_manifest(d / "a.json", "demo", 1, ValueError), read_arrays(d / "a.npz", ValueError)["x"].tolist()
    ({'schema': 'demo', 'schema_version': 1}, [1, 2])
    """
    import numpy as np

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    write_atomic(d / npz, buf.getvalue())
    write_atomic(d / manifest_name, json.dumps(manifest, indent=2) + "\n")
    return d


def read_manifest(path: Path, schema: str, version: int, error: type[Exception]) -> dict[str, Any]:
    """The JSON object in ``path``, checked to carry ``schema`` and ``schema_version``
    ``version``; anything else raises ``error`` naming the file and the field."""
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON: line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not valid JSON: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    if not isinstance(manifest, dict):
        raise error(f"{path}: must hold one JSON object")
    if manifest.get("schema") != schema:
        raise error(f"{path}: field 'schema' is {manifest.get('schema')!r}, expected {schema!r}")
    if manifest.get("schema_version") != version:
        raise error(f"{path}: field 'schema_version' is {manifest.get('schema_version')!r}; this secplan reads {version}")
    return manifest


def read_arrays(path: Path, error: type[Exception]) -> dict[str, Any]:
    """The arrays of the numpy archive ``path`` (``allow_pickle=False``); a truncated or
    corrupted archive raises ``error`` naming the file."""
    import numpy as np

    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except (ValueError, OSError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise error(f"{path}: not a readable numpy archive ({exc or type(exc).__name__})") from None
