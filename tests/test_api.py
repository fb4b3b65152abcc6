"""The short public API of ``secplan``: every name resolves to the object its module defines, the
names type checkers read (the ``TYPE_CHECKING`` block) are the names loaded at run time, and
importing a low layer does not load the high ones."""

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import secplan

INIT = Path(secplan.__file__)


def test_every_public_name_is_its_modules_object():
    for name, module in secplan._API.items():
        assert getattr(secplan, name) is getattr(importlib.import_module(module), name), name
    assert set(secplan.__all__) == {"__version__", *secplan._API}
    assert set(secplan._API) <= set(dir(secplan))


def test_the_type_checkers_names_are_the_run_time_names():
    tree = ast.parse(INIT.read_text())
    typed = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for imp in node.body:
                assert isinstance(imp, ast.ImportFrom)
                typed.update({a.name: imp.module for a in imp.names})
    assert typed == secplan._API


def test_unknown_names_raise_attribute_error():
    try:
        secplan.no_such_entry_point  # noqa: B018
    except AttributeError as exc:
        assert "no_such_entry_point" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("expected AttributeError")


def test_importing_models_loads_no_higher_layer():
    code = ("import sys, secplan.models; "
            "print(sorted({m.split('.')[1] for m in sys.modules if m.startswith('secplan.') and m.count('.') >= 1}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert "verify" not in out and "learning" not in out and "reports" not in out, out
