"""The base classes of secplan's exceptions: bad input versus everything else.

Every layer may import this module (it imports no layer). The CLI decides an exit code by these
classes alone:

- :class:`InputError`: the input is wrong (a user's model, formula, file, option, configuration).
  It subclasses :class:`ValueError` as well, so ``except ValueError`` around library calls keeps
  working. The CLI prints its message and exits with code 2.
- :class:`MissingDependency`: an optional dependency is not installed
  (``secplan.verify.automata.spot.SpotUnavailable``). Not bad input and not a bug: the CLI prints its
  message (what to install) and exits with code 2 as well.
- Any other :class:`SecplanError`, such as ``secplan.verify.status.StatusError`` (a result asked with
  ``.require()`` for values its status does not vouch for: it did not converge or was not
  certified), is a failure the library reports on purpose but not bad input: exit code 1, one
  line that says so and the path of a file holding the traceback (docs/cli.md §2).
- Anything else, a plain ``ValueError`` from numpy included, is a bug: exit code 1, one line and
  the path of a file holding the traceback.

Examples
--------
>>> class SpecError(InputError):
...     pass
>>> isinstance(SpecError("x"), ValueError), isinstance(ValueError("x"), InputError)
(True, False)
"""

from __future__ import annotations

__all__ = ["SecplanError", "InputError", "MissingDependency"]


class SecplanError(Exception):
    """The base of every exception that secplan raises on purpose."""


class InputError(SecplanError, ValueError):
    """Bad input: a user's model, formula, file, option or configuration (CLI exit code 2)."""


class MissingDependency(SecplanError):
    """An optional dependency is not installed; the message says what to install (CLI exit code 2)."""
