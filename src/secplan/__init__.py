"""secplan: security-aware robot planning against stealthy actuation attacks.

The library lives in four layers that import only downward:
``secplan.models`` <- ``secplan.verify`` <- ``secplan.learning`` <- ``secplan.reports``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("secplan")
except PackageNotFoundError:  # pragma: no cover - running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
