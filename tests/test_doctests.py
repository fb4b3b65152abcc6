"""The Examples sections of every module of the installed package run as doctests (docs/style.md §3).

Collected from the installed ``secplan`` package (not from the repository folders), so each
module is imported once, under its real name ``secplan.<layer>.<module>``. They run in the
repository's root, whatever the working directory of pytest, so an example may read the
repository's ``examples/`` as a user in the checkout would (the installed package does not
ship them).
"""

import doctest
import importlib
from pathlib import Path

import pytest
from secplan_testkit.modules import LAYERS, installed_modules

ROOT = Path(__file__).resolve().parents[1]
MODULES = installed_modules()


def test_every_layer_is_collected():
    layers = {name.split(".")[1] for name in MODULES if "." in name}
    assert set(LAYERS) <= layers
    assert len(MODULES) > 50


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False,
                             report=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} doctest examples failed in {name}"
