"""Shared test configuration: the optional-backend markers (docs/style.md §10), hypothesis profiles.

``@pytest.mark.requires_spot`` / ``@pytest.mark.requires_stormpy`` mark a test that needs an
optional backend; it is skipped here when the backend is not installed, and ``-m "not
requires_stormpy"`` deselects it. Shared helpers live in ``tests/helpers/secplan_testkit`` (on
``sys.path`` through ``pythonpath`` in ``pyproject.toml``); test modules never import each other
or this file."""

import importlib.util
import os

import pytest
from hypothesis import HealthCheck, settings

from secplan_testkit.data import data_file

BACKENDS = {
    "requires_spot": ("spot", "Spot (PyPI spottl) is not installed"),
    "requires_stormpy": ("stormpy", "stormpy is not installed"),
}
MISSING = {marker: reason for marker, (module, reason) in BACKENDS.items() if importlib.util.find_spec(module) is None}


def pytest_collection_modifyitems(config, items):
    for item in items:
        for marker, reason in MISSING.items():
            if item.get_closest_marker(marker) is not None:
                item.add_marker(pytest.mark.skip(reason=reason))


@pytest.fixture()
def tiny_spec(tmp_path):
    """A copy of ``tests/models/data/tiny_1x2.toml`` (the hand-solved 1 x 2 grid) in ``tmp_path``."""
    spec = tmp_path / "tiny.toml"
    spec.write_text(data_file("tiny_1x2.toml").read_text())
    return spec


# "ci" (the default) draws the same examples on every run (derandomize), so a red CI run
# reproduces; "dev" (HYPOTHESIS_PROFILE=dev) draws fresh random examples, fewer of them.
settings.register_profile("ci", deadline=None, max_examples=100, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
os.environ.setdefault("MPLBACKEND", "Agg")
