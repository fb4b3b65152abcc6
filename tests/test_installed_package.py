"""The tests import only the installed package: the repository's folders (``models``, ``verify``,
``learning``, ``reports``) are not importable as top-level names inside the test session (pytest's
``--import-mode=importlib``, ``pytest`` rather than ``python -m pytest``), so there is one copy of
every class, the one ``pip install`` put in place."""

import importlib.metadata
import importlib.util
import json
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

import secplan.models


@pytest.mark.parametrize("name", ["models", "verify", "learning", "reports"])
def test_the_repository_folders_are_not_top_level_packages(name):
    assert importlib.util.find_spec(name) is None, f"{name!r} is importable from {importlib.util.find_spec(name).origin}"
    assert name not in sys.modules


def test_secplan_models_is_the_installed_one():
    dist = importlib.metadata.distribution("secplan")
    direct = json.loads(dist.read_text("direct_url.json") or "{}")
    if direct.get("dir_info", {}).get("editable", False):
        # pip install -e: the installed finder maps secplan.models to the checkout's models/
        expected = Path(unquote(urlparse(direct["url"]).path)) / "models" / "__init__.py"
    else:
        expected = Path(dist.locate_file("secplan/models/__init__.py"))
    assert Path(secplan.models.__file__).resolve() == expected.resolve()
