"""TOML grid specs: a grid world, its formulas and learning parameters in one file.

Schema (every key not listed here is an error)::

    name = "surveillance"              # optional; default: the file name without .toml
    description = "..."                # optional
    paper_case = "surveillance"        # optional: the paper's case study this grid reproduces
                                       # ("surveillance" or "sequence"): its claims and figures

    [grid]
    shape = [7, 9]                     # rows, columns (required)
    slip = 0.2                         # optional, default 0.2
    initial = [2, 3]                   # optional, default [0, 0]; row 0 is the top row
    obstacles = [[1, 1], [1, 2]]       # optional: cells that cannot be entered
    absorbing = [[6, 8]]               # optional: cells where every action stays

    [labels]                           # optional; a label name is a lower-case identifier
    b = [[2, 3]]                       # the cells that carry label b
    d = { except = [[0, 0], [3, 5]] }  # every non-obstacle cell except these

    [formulas]
    task = "GF b & GF c & FG d"        # phi_task (required)
    ids = "F(anomaly & X anomaly)"     # phi_ids, used for both variants ...
    # ... or one formula per variant:
    # [formulas.ids]
    # paper = "..."
    # reference = "..."

    [hyper]                            # optional; the fields of Hyperparameters
    gamma = 0.999
    episodes = 524288

Formulas use Spot's syntax over the labels and the round letters ``attack`` and ``anomaly``
(docs/semantics.md §2, §3). A lower-case identifier in a formula that is neither a label nor a round letter
is reported here; the full check of a formula's atoms against the game's propositions is the
formula parser's (:mod:`verify`), which gets the place from ``CaseStudy.origins``.

Every error is a :class:`SpecError` whose message names the file, the key (``labels.b[0]``) and
the line where that key is written; TOML syntax errors carry tomllib's line and column.

References
----------
TOML v1.0.0 (https://toml.io/en/v1.0.0); Python's :mod:`tomllib`; tomli-w for quoting values.
"""

from __future__ import annotations

import bisect
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import tomli_w

from secplan.errors import InputError
from secplan.models.casestudies import IDS_VARIANTS, PAPER_CASES, CaseStudy, Hyperparameters
from secplan.models.game import GameValidationError
from secplan.models.grid import ANOMALY, ATTACK, GridWorld
from secplan.files import write_atomic

__all__ = ["SpecError", "SpecContext", "kind_name", "load_spec", "dump_spec", "loads_spec", "dumps_spec"]

_LABEL_RE = re.compile(r"[a-z_][a-z0-9_]*\Z")
_RESERVED = {"true", "false", "xor", ATTACK, ANOMALY}
MAX_GRID_CELLS = 2**20
"""Largest grid a spec may describe (about 22 million game states; the product with the
automaton is larger still and is checked against ``--max-states`` before it is built)."""
GAME_STATES_PER_CELL = 21
"""Game states per free cell (1 controller, 4 attacker, 16 nature states; secplan.models.grid)."""

_TOP_KEYS = {"name", "description", "paper_case", "grid", "labels", "formulas", "hyper"}
_GRID_KEYS = {"shape", "slip", "initial", "obstacles", "absorbing"}
_FORMULA_KEYS = {"task", "ids"}
_HYPER_FIELDS = {f.name: f.type for f in fields(Hyperparameters)}
_INT_HYPER = {"episodes", "steps"}


class SpecError(InputError):
    """A grid spec is malformed; ``file``, ``key`` and ``line`` say where (when known)."""

    def __init__(self, file: str, key: str | None, line: int | None, message: str) -> None:
        self.file, self.key, self.line, self.reason = file, key, line, message
        where = file
        if line is not None:
            where += f" line {line}"
        if key:
            where += f" ({key})"
        super().__init__(f"{where}: {message}")


# -- where keys are written ------------------------------------------------------------------


class _KeyScanner:
    """Map every key path of a (valid) TOML text to the line where it is written.

    Paths look like ``grid.shape``, ``labels.b[0]``, ``labels.d.except[2]``, ``formulas.ids``.
    The text has already been accepted by tomllib, so this scanner is lenient.
    """

    def __init__(self, text: str) -> None:
        self.t = text
        self.i = 0
        self.newlines = [k for k, ch in enumerate(text) if ch == "\n"]
        self.lines: dict[str, int] = {}

    def line(self, i: int | None = None) -> int:
        return bisect.bisect_left(self.newlines, self.i if i is None else i) + 1

    def reg(self, path: str) -> None:
        self.lines.setdefault(path, self.line())

    def peek(self) -> str:
        return self.t[self.i] if self.i < len(self.t) else ""

    def ws(self, newlines: bool = True) -> None:
        t = self.t
        while self.i < len(t):
            ch = t[self.i]
            if ch in " \t\r" or (newlines and ch == "\n"):
                self.i += 1
            elif ch == "#":
                j = t.find("\n", self.i)
                self.i = len(t) if j < 0 else j
            else:
                break

    def string(self) -> str:
        t, q = self.t, self.t[self.i]
        if t.startswith(q * 3, self.i):
            j = t.find(q * 3, self.i + 3)
            while q == '"' and j > 0 and _escaped(t, j):
                j = t.find(q * 3, j + 1)
            j = len(t) if j < 0 else j
            while j + 3 < len(t) and t[j + 3] == q:  # up to two quotes may close the content
                j += 1
            s, self.i = t[self.i + 3 : j], j + 3
            return s
        j = self.i + 1
        while j < len(t) and t[j] != q:
            j += 2 if (q == '"' and t[j] == "\\") else 1
        s, self.i = t[self.i + 1 : j], j + 1
        return s

    def key(self) -> list[str]:
        parts = []
        while True:
            self.ws(False)
            if self.peek() in ("'", '"'):
                q = self.peek()
                raw = self.string()
                parts.append(tomllib.loads(f'k = "{raw}"')["k"] if q == '"' else raw)
            else:
                m = re.compile(r"[A-Za-z0-9_-]+").match(self.t, self.i)
                if not m:
                    break
                parts.append(m.group())
                self.i = m.end()
            self.ws(False)
            if self.peek() == ".":
                self.i += 1
                continue
            break
        return parts

    def value(self, path: str) -> None:
        ch = self.peek()
        if ch == "[":
            self.i += 1
            k = 0
            while True:
                self.ws()
                if self.peek() in ("]", ""):
                    self.i += 1
                    return
                sub = f"{path}[{k}]"
                self.reg(sub)
                self.value(sub)
                k += 1
                self.ws()
                if self.peek() == ",":
                    self.i += 1
        elif ch == "{":
            self.i += 1
            while True:
                self.ws()
                if self.peek() in ("}", ""):
                    self.i += 1
                    return
                parts = self.key()
                for k in range(1, len(parts) + 1):
                    self.reg(".".join([path] + parts[:k]))
                sub = ".".join([path] + parts)
                self.ws()
                if self.peek() == "=":
                    self.i += 1
                self.ws()
                self.value(sub)
                self.ws()
                if self.peek() == ",":
                    self.i += 1
        elif ch in ("'", '"'):
            self.string()
        else:
            m = re.compile(r"[^,\]}\n#]*").match(self.t, self.i)
            self.i = m.end() if m and m.end() > self.i else self.i + 1

    def document(self) -> dict[str, int]:
        table = ""
        aot_count: dict[str, int] = {}  # arrays of tables: elements seen so far
        aot_last: dict[str, str] = {}  # arrays of tables: path of the current element
        while True:
            self.ws()
            if self.i >= len(self.t):
                return self.lines
            if self.peek() == "[":
                double = self.t.startswith("[[", self.i)
                self.i += 2 if double else 1
                parts = self.key()
                path = ""
                for k, part in enumerate(parts):
                    path = f"{path}.{part}" if path else part
                    self.reg(path)  # implicit super-tables start here too
                    if k < len(parts) - 1 and path in aot_last:
                        path = aot_last[path]
                if double:
                    n = aot_count.get(path, 0)
                    aot_count[path] = n + 1
                    aot_last[path] = f"{path}[{n}]"
                    path = aot_last[path]
                    self.reg(path)
                table = path
                j = self.t.find("\n", self.i)
                self.i = len(self.t) if j < 0 else j
                continue
            parts = self.key()
            if not parts:  # not a key: skip the line (cannot happen in valid TOML)
                j = self.t.find("\n", self.i)
                self.i = len(self.t) if j < 0 else j
                continue
            prefix = f"{table}." if table else ""
            for k in range(1, len(parts) + 1):  # dotted keys define their prefixes here
                self.reg(prefix + ".".join(parts[:k]))
            path = prefix + ".".join(parts)
            self.ws(False)
            if self.peek() == "=":
                self.i += 1
            self.ws(False)
            self.value(path)


def _escaped(t: str, j: int) -> bool:
    n = 0
    while j - 1 - n >= 0 and t[j - 1 - n] == "\\":
        n += 1
    return n % 2 == 1


def key_lines(text: str) -> dict[str, int]:
    """The line (1-based) of every key path in a TOML text.

    Examples
    --------
    >>> key_lines('[grid]\\nshape = [7, 9]\\n[labels]\\nb = [\\n  [2, 3],\\n  [4, 5],\\n]\\n')["labels.b[1]"]
    6
    """
    try:
        return _KeyScanner(text).document()
    except (IndexError, ValueError):  # pragma: no cover - the scanner is best effort
        return {}


class SpecContext:
    """Error factory for one TOML file (grid specs, sweep specs): finds the line of a key (or of
    its closest parent). ``lines`` (key path -> line, as :func:`key_lines` returns) replaces
    reading them from ``text``.

    Examples
    --------
    >>> SpecContext("s.toml", "[grid]\\nshape = 3\\n").error("grid.shape[0]", "bad").args[0]
    's.toml line 2 (grid.shape[0]): bad'
    """

    def __init__(self, file: str, text: str = "", lines: Mapping[str, int] | None = None) -> None:
        self.file = file
        self.lines = dict(lines) if lines is not None else key_lines(text)

    def line(self, key: str) -> int | None:
        k = key
        while k:
            if k in self.lines:
                return self.lines[k]
            cut = max(k.rfind("."), k.rfind("["))
            k = k[:cut] if cut > 0 else ""
        return None

    def where(self, key: str) -> str:
        line = self.line(key)
        return f"{self.file} line {line} ({key})" if line is not None else f"{self.file} ({key})"

    def error(self, key: str | None, message: str) -> SpecError:
        return SpecError(self.file, key, self.line(key) if key else None, message)


# -- reading ----------------------------------------------------------------------------------


def load_spec(path: str | os.PathLike[str]) -> CaseStudy:
    """Read a TOML grid spec (schema in the module docstring).

    Raises
    ------
    SpecError
        With the file, the key and its line, for syntax errors, unknown keys, wrong types,
        cells outside the grid, labels on obstacles, unknown labels in formulas, ...
    OSError
        If the file cannot be read.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "tiny.toml"
    >>> _ = p.write_text('[grid]\\nshape = [2, 3]\\n[labels]\\ng = [[0, 2]]\\n[formulas]\\ntask = "F g"\\n')
    >>> cs = load_spec(p)
    >>> cs.name, cs.world.shape, dict(cs.world.labels), cs.phi_task, cs.phi_ids
    ('tiny', (2, 3), {(0, 2): frozenset({'g'})}, 'F g', {})
    """
    file = os.fspath(path)
    raw = Path(file).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(file, None, None, f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    return loads_spec(text, file=file, default_name=Path(file).stem)


def loads_spec(text: str, file: str = "<spec>", default_name: str = "spec") -> CaseStudy:
    """Read a grid spec from TOML text; ``file`` is the name used in error messages."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(file, None, None, f"TOML syntax error: {exc}") from None
    ctx = SpecContext(file, text)
    _no_unknown(ctx, doc, _TOP_KEYS, "")

    name = _string(ctx, doc, "name", default_name)
    description = _string(ctx, doc, "description", "")
    paper_case = _string(ctx, doc, "paper_case", "") or None
    if paper_case is not None and paper_case not in PAPER_CASES:
        raise ctx.error("paper_case", f"{paper_case!r}: expected one of {', '.join(PAPER_CASES)}")

    # [grid]
    grid = _table(ctx, doc, "grid", required=True)
    _no_unknown(ctx, grid, _GRID_KEYS, "grid")
    if "shape" not in grid:
        raise ctx.error("grid", "missing key 'shape' (rows, columns)")
    shape = _int_pair(ctx, grid["shape"], "grid.shape")
    if shape[0] < 1 or shape[1] < 1:
        raise ctx.error("grid.shape", f"shape {list(shape)} must be two positive integers")
    if shape[0] * shape[1] > MAX_GRID_CELLS:
        raise ctx.error("grid.shape", f"shape {list(shape)} has {shape[0] * shape[1]:,} cells, more than the "
                        f"{MAX_GRID_CELLS:,} a grid spec may have ({GAME_STATES_PER_CELL} game states per cell, "
                        "times the automaton's states in the product)")
    slip = _number(ctx, grid, "slip", "grid.slip", 0.2)
    if not 0.0 <= slip <= 1.0:
        raise ctx.error("grid.slip", f"slip {slip!r} must lie in [0, 1]")
    obstacles = _cells(ctx, grid.get("obstacles", []), "grid.obstacles", shape)
    absorbing = _cells(ctx, grid.get("absorbing", []), "grid.absorbing", shape)
    for k, c in enumerate(absorbing):
        if c in obstacles:
            raise ctx.error(f"grid.absorbing[{k}]", f"cell {list(c)} is also an obstacle")
    initial = _cell(ctx, grid["initial"], "grid.initial", shape) if "initial" in grid else (0, 0)
    if initial in obstacles:
        raise ctx.error("grid.initial" if "initial" in grid else "grid", f"initial cell {list(initial)} is an obstacle")
    free = [(r, c) for r in range(shape[0]) for c in range(shape[1]) if (r, c) not in obstacles]

    # [labels]
    labels = _table(ctx, doc, "labels", required=False)
    cell_labels: dict[tuple[int, int], set[str]] = {}
    for lab, val in labels.items():
        key = f"labels.{lab}"
        if not _LABEL_RE.match(lab) or lab in _RESERVED:
            why = "is reserved" if lab in _RESERVED else "must be a lower-case identifier ([a-z_][a-z0-9_]*)"
            raise ctx.error(key, f"label name {lab!r} {why}")
        if isinstance(val, dict):
            _no_unknown(ctx, val, {"except"}, key)
            if "except" not in val:
                raise ctx.error(key, "a label table needs the key 'except' (the cells without the label)")
            excluded = _cells(ctx, val["except"], f"{key}.except", shape)
            for k, c in enumerate(excluded):
                if c in obstacles:
                    raise ctx.error(f"{key}.except[{k}]", f"cell {list(c)} is an obstacle (obstacles never carry labels)")
            cells = [c for c in free if c not in excluded]
        else:
            cells = _cells(ctx, val, key, shape)
            for k, c in enumerate(cells):
                if c in obstacles:
                    raise ctx.error(f"{key}[{k}]", f"cell {list(c)} is an obstacle and cannot carry labels")
        if not cells:
            raise ctx.error(key, f"label {lab!r} is on no cell (a grid's propositions are the labels of its cells)")
        for c in cells:
            cell_labels.setdefault(c, set()).add(lab)
    label_names = set(labels)

    # [formulas]
    formulas = _table(ctx, doc, "formulas", required=True)
    _no_unknown(ctx, formulas, _FORMULA_KEYS, "formulas")
    if "task" not in formulas:
        raise ctx.error("formulas", "missing key 'task' (phi_task)")
    task = _formula(ctx, formulas["task"], "formulas.task", label_names)
    origins = {"task": ctx.where("formulas.task")}
    phi_ids: dict[str, str] = {}
    if "ids" in formulas:
        ids = formulas["ids"]
        if isinstance(ids, dict):
            _no_unknown(ctx, ids, set(IDS_VARIANTS), "formulas.ids")
            for v in IDS_VARIANTS:
                if v not in ids:
                    raise ctx.error("formulas.ids", f"missing variant {v!r} (give both {' and '.join(IDS_VARIANTS)}, or one string)")
                phi_ids[v] = _formula(ctx, ids[v], f"formulas.ids.{v}", label_names)
                origins[f"ids.{v}"] = ctx.where(f"formulas.ids.{v}")
        else:
            f = _formula(ctx, ids, "formulas.ids", label_names)
            for v in IDS_VARIANTS:
                phi_ids[v] = f
                origins[f"ids.{v}"] = ctx.where("formulas.ids")

    # [hyper]
    hyper_t = _table(ctx, doc, "hyper", required=False)
    _no_unknown(ctx, hyper_t, set(_HYPER_FIELDS), "hyper")
    hv: dict[str, Any] = {}
    for field, v in hyper_t.items():
        if field in _INT_HYPER:
            if isinstance(v, bool) or not isinstance(v, int):
                raise ctx.error(f"hyper.{field}", f"must be an integer, not {kind_name(v)}")
            hv[field] = v
        else:
            hv[field] = _number(ctx, hyper_t, field, f"hyper.{field}", 0.0)
    try:
        hyper = Hyperparameters(**hv)
    except ValueError as exc:
        bad = next((k for k in hv if k in str(exc)), None)
        raise ctx.error(f"hyper.{bad}" if bad else "hyper", str(exc)) from None

    try:
        world = GridWorld(
            shape,
            labels={c: frozenset(v) for c, v in cell_labels.items()},
            obstacles=frozenset(obstacles),
            absorbing=frozenset(absorbing),
            slip=slip,
            initial=initial,
        )
    except GameValidationError as exc:  # pragma: no cover - the checks above come first
        raise ctx.error("grid", str(exc)) from None
    if paper_case is not None:
        missing = PAPER_CASES[paper_case] - label_names
        if missing:
            raise ctx.error("paper_case", f"{paper_case!r} needs the labels {', '.join(sorted(missing))}, "
                            "which no cell carries")
    return CaseStudy(name, world, task, phi_ids, hyper, description, origins, paper_case)


def kind_name(v: object) -> str:
    """How an error names the TOML type of a value (``an integer``, ``an array``, ...)."""
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "an array", dict: "a table"}.get(
        type(v), type(v).__name__
    )


def _no_unknown(ctx: SpecContext, table: Mapping[str, Any], allowed: set[str], prefix: str) -> None:
    for k in table:
        if k not in allowed:
            key = f"{prefix}.{k}" if prefix else k
            raise ctx.error(key, f"unknown key {k!r}; allowed here: {', '.join(sorted(allowed))}")


def _table(ctx: SpecContext, doc: Mapping[str, Any], key: str, required: bool) -> dict[str, Any]:
    if key not in doc:
        if required:
            raise ctx.error(None, f"missing table [{key}]")
        return {}
    v = doc[key]
    if not isinstance(v, dict):
        raise ctx.error(key, f"must be a table, not {kind_name(v)}")
    return v


def _string(ctx: SpecContext, doc: Mapping[str, Any], key: str, default: str) -> str:
    v = doc.get(key, default)
    if not isinstance(v, str):
        raise ctx.error(key, f"must be a string, not {kind_name(v)}")
    return v


def _number(ctx: SpecContext, table: Mapping[str, Any], name: str, key: str, default: float) -> float:
    v = table.get(name, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ctx.error(key, f"must be a number, not {kind_name(v)}")
    if v != v:
        raise ctx.error(key, "must be a number, not NaN")
    return float(v)


def _int_pair(ctx: SpecContext, v: object, key: str) -> tuple[int, int]:
    if not isinstance(v, list) or len(v) != 2 or any(isinstance(x, bool) or not isinstance(x, int) for x in v):
        raise ctx.error(key, f"must be a pair of integers [row, column], not {v!r}")
    return int(v[0]), int(v[1])


def _cell(ctx: SpecContext, v: object, key: str, shape: tuple[int, int]) -> tuple[int, int]:
    c = _int_pair(ctx, v, key)
    if not (0 <= c[0] < shape[0] and 0 <= c[1] < shape[1]):
        raise ctx.error(key, f"cell {list(c)} lies outside the {shape[0]} x {shape[1]} grid")
    return c


def _cells(ctx: SpecContext, v: object, key: str, shape: tuple[int, int]) -> list[tuple[int, int]]:
    if not isinstance(v, list):
        raise ctx.error(key, f"must be an array of cells [[row, column], ...], not {kind_name(v)}")
    out: list[tuple[int, int]] = []
    seen: set[tuple[int, int]] = set()
    for k, item in enumerate(v):
        c = _cell(ctx, item, f"{key}[{k}]", shape)
        if c in seen:
            raise ctx.error(f"{key}[{k}]", f"cell {list(c)} is listed twice")
        seen.add(c)
        out.append(c)
    return out


_TOKEN = re.compile(r'"([^"]*)"|([A-Za-z_][A-Za-z0-9_]*)')
_NOT_ATOMS = {"true", "false", "xor"}


def formula_atoms(formula: str) -> list[str]:
    """The lower-case identifiers and double-quoted names of a formula, in order, once each.

    A lexical scan, not a parse: identifiers that start with an upper-case letter (the
    operators ``X F G U R W M`` and run-together forms such as ``GFb``) are left to the formula
    parser in :mod:`verify`.

    Examples
    --------
    >>> formula_atoms('F(anomaly & X F[0..1] attack) | GF b & "my cell" & G !a & true')
    ['anomaly', 'attack', 'b', 'my cell', 'a']
    """
    out: list[str] = []
    for m in _TOKEN.finditer(formula):
        if m.group(1) is not None:
            out.append(m.group(1))
        else:
            tok = m.group(2)
            if (tok[0].islower() or tok[0] == "_") and tok not in _NOT_ATOMS:
                out.append(tok)
    return list(dict.fromkeys(out))


def _check_brackets(ctx: SpecContext, formula: str, key: str) -> None:
    """Balanced ``()`` and ``[]`` and closed double quotes (a lexical check: the formula is joined
    into phi_win later, where an unbalanced part would be reported at a confusing column)."""
    stack: list[tuple[str, int]] = []
    pairs = {")": "(", "]": "["}
    k = 0
    while k < len(formula):
        ch = formula[k]
        if ch == '"':
            j = formula.find('"', k + 1)
            if j < 0:
                raise ctx.error(key, f"column {k + 1}: the quote is never closed in {formula!r}")
            k = j + 1
            continue
        if ch in "([":
            stack.append((ch, k))
        elif ch in ")]":
            if not stack or stack[-1][0] != pairs[ch]:
                raise ctx.error(key, f"column {k + 1}: {ch!r} closes nothing in {formula!r}")
            stack.pop()
        k += 1
    if stack:
        ch, k = stack[-1]
        raise ctx.error(key, f"column {k + 1}: {ch!r} is never closed in {formula!r}")


def _formula(ctx: SpecContext, v: object, key: str, labels: set[str]) -> str:
    if not isinstance(v, str):
        raise ctx.error(key, f"must be a string (an LTL formula), not {kind_name(v)}")
    if not v.strip():
        raise ctx.error(key, "the formula is empty")
    _check_brackets(ctx, v, key)
    known = labels | {ATTACK, ANOMALY}
    for a in formula_atoms(v):
        if a not in known:
            raise ctx.error(
                key,
                f"unknown label {a!r} in formula {v!r}; known propositions: {', '.join(sorted(labels) + [ATTACK, ANOMALY])}",
            )
    return v


# -- writing ----------------------------------------------------------------------------------


def _q(v: object) -> str:
    """One TOML value as tomli-w writes it (strings quoted and escaped)."""
    return tomli_w.dumps({"x": v})[len("x = ") :].rstrip("\n")


def _cells_text(cells: list[tuple[int, int]]) -> str:
    return "[" + ", ".join(f"[{r}, {c}]" for r, c in cells) + "]"


def dumps_spec(case: CaseStudy) -> str:
    """The TOML text of a case study (what :func:`dump_spec` writes).

    Examples
    --------
    >>> from secplan.models.casestudies import case_study
    >>> text = dumps_spec(case_study("sequence"))
    >>> loads_spec(text) == case_study("sequence")
    True
    """
    w = case.world
    out = [
        "# secplan grid spec (schema: models/spec.py)",
        f"name = {_q(case.name)}",
    ]
    if case.description:
        out.append(f"description = {_q(case.description)}")
    if case.paper_case:
        out.append(f"paper_case = {_q(case.paper_case)}")
    out += ["", "[grid]", f"shape = [{w.shape[0]}, {w.shape[1]}]", f"slip = {_q(float(w.slip))}",
            f"initial = [{w.initial[0]}, {w.initial[1]}]"]
    if w.obstacles:
        out.append(f"obstacles = {_cells_text(sorted(w.obstacles))}")
    if w.absorbing:
        out.append(f"absorbing = {_cells_text(sorted(w.absorbing))}")
    free = w.cells()
    if w.label_names:
        out += ["", "[labels]"]
        for lab in w.label_names:
            cells = [c for c in free if lab in w.label(c)]
            if 2 * len(cells) > len(free):
                excluded = [c for c in free if lab not in w.label(c)]
                out.append(f"{lab} = {{ except = {_cells_text(excluded)} }}")
            else:
                out.append(f"{lab} = {_cells_text(cells)}")
    out += ["", "[formulas]", f"task = {_q(case.phi_task)}"]
    if case.phi_ids:
        vals = [case.phi_ids.get(v) for v in IDS_VARIANTS]
        if set(case.phi_ids) != set(IDS_VARIANTS):
            raise ValueError(f"case study {case.name!r}: phi_ids must have the variants {', '.join(IDS_VARIANTS)}")
        if vals[0] == vals[1]:
            out.append(f"ids = {_q(vals[0])}")
        else:
            out += ["", "[formulas.ids]"] + [f"{v} = {_q(case.phi_ids[v])}" for v in IDS_VARIANTS]
    out += ["", "[hyper]"]
    for f in fields(Hyperparameters):
        val = getattr(case.hyper, f.name)
        out.append(f"{f.name} = {_q(val if f.name in _INT_HYPER else float(val))}")
    text = "\n".join(out) + "\n"
    tomllib.loads(text)  # what we write must parse
    return text


def dump_spec(case: CaseStudy, path: str | os.PathLike[str]) -> None:
    """Write ``case`` as a TOML grid spec to ``path`` (atomically); :func:`load_spec` reads it
    back to an equal :class:`CaseStudy`."""
    write_atomic(path, dumps_spec(case))
