"""The modules of the installed ``secplan`` package, walked layer by layer (under an editable
install the layers are not folders of ``secplan/`` itself, so each layer is walked from its own
``__path__``)."""

import importlib
import pkgutil

LAYERS = ("models", "verify", "learning", "reports")


def installed_modules() -> list[str]:
    """``secplan`` and every module of its four layers, by their real names, sorted."""
    names = ["secplan"]
    for layer in LAYERS:
        package = importlib.import_module(f"secplan.{layer}")
        names.append(package.__name__)
        names += [m.name for m in pkgutil.walk_packages(package.__path__, f"{package.__name__}.")]
    return sorted(names)
