"""Shared test configuration: optional-backend markers (docs/style.md §10) and hypothesis profiles."""

import importlib.util
import os

import pytest
from hypothesis import HealthCheck, settings

HAS_SPOT = importlib.util.find_spec("spot") is not None
HAS_STORMPY = importlib.util.find_spec("stormpy") is not None

requires_spot = pytest.mark.skipif(not HAS_SPOT, reason="Spot (PyPI spottl) is not installed")
requires_stormpy = pytest.mark.skipif(not HAS_STORMPY, reason="stormpy is not installed")

settings.register_profile("ci", deadline=None, max_examples=100, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
os.environ.setdefault("MPLBACKEND", "Agg")
