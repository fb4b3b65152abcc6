"""The Examples sections of every module of the installed package run as doctests (docs/style.md §3).

Collected from the installed ``secplan`` package (not from the repository folders), so each
module is imported once, under its real name ``secplan.<layer>.<module>``. They run in the
repository's root, whatever the working directory of pytest, so an example may read the
repository's ``examples/`` as a user in the checkout would (the installed package does not
ship them).
"""

import doctest
import importlib
import pkgutil
from pathlib import Path

import pytest

LAYERS = ("models", "verify", "learning", "reports")
ROOT = Path(__file__).resolve().parents[1]


def _modules() -> list[str]:
    # walk each layer from its own __path__: under an editable install the layers are not
    # folders of secplan/ itself
    names = ["secplan"]
    for layer in LAYERS:
        package = importlib.import_module(f"secplan.{layer}")
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, f"{package.__name__}.")]
    return sorted(names)


MODULES = _modules()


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
