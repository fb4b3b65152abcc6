"""The data files of the tests (``tests/models/data``: small grid specs, PRISM and SMG models)."""

from pathlib import Path

DATA = Path(__file__).resolve().parents[2] / "models" / "data"


def data_file(name: str) -> Path:
    """The path of ``tests/models/data/NAME``."""
    path = DATA / name
    if not path.is_file():
        raise FileNotFoundError(f"no test data file {name!r} in {DATA}")
    return path
