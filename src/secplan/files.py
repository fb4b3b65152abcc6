"""Atomic file writes: an interrupted run never leaves a half-written file behind."""

from __future__ import annotations

import errno
import math
import os
import tempfile

__all__ = ["write_atomic", "package_versions", "json_number"]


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
