"""Helpers shared by the test modules (oracles, random structures, the CLI in a subprocess).

``tests/`` is not a package: pytest imports the test modules with ``--import-mode=importlib`` and
puts ``tests/helpers`` on ``sys.path`` (``pythonpath`` in ``pyproject.toml``), so test modules
import these helpers as ``secplan_testkit.<module>`` and never each other."""
