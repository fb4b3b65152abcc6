"""HOA v1 export and import of deterministic Rabin automata (docs/formats.md §6).

Export writes a complete, deterministic, transition-based automaton with ``acc-name: Rabin n``
and ``Acceptance: 2n (Fin(0)&Inf(1)) | (Fin(2)&Inf(3)) | ...`` (mark ``2i`` is C_i, ``2i+1`` is
B_i, as in :mod:`secplan.verify.automata.dra`).

Import reads one automaton, with explicit or implicit labels, aliases, state-based or
transition-based acceptance, and any acceptance condition whose disjunctive normal form has at
most one ``Inf`` atom per clause: every Rabin-like condition (Rabin, Büchi, co-Büchi, Streett
with one pair, ``t``, ``f``) and every parity condition (``parity min/max odd/even n``). Each DNF
clause ``Fin(x1) & ... & Fin(xk) & Inf(y)`` becomes one Rabin pair with C = x1 ∪ ... ∪ xk and
B = y (B = all edges when the clause has no ``Inf``). A missing edge is completed into a
rejecting sink. Rejected with a :class:`HoaError` naming the line: alternation (``Start: 0&1``
or a conjunction of destinations), several initial states, nondeterminism (two edges of one
state whose labels overlap), and acceptance conditions that need a generalized Rabin or Streett
pair (``Inf(0) & Inf(1)`` in one clause).

References
----------
Babiak, Blahoudek, Duret-Lutz, Klein, Křetínský, Müller, Parker, Strejček, *The Hanoi
Omega-Automata Format*, CAV 2015; the format specification v1, http://adl.github.io/hoaf/.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from secplan.errors import InputError
from secplan.files import write_atomic
from secplan.verify.automata.dra import (
    DRA,
    MAX_ENUM_AP,
    AutomatonError,
    Edge,
    fin_bit,
    inf_bit,
)
from secplan.verify.automata.cubes import edges_from_letter_sets

__all__ = ["HoaError", "guard_label", "to_hoa", "from_hoa", "load_hoa", "save_hoa", "MAX_PAIRS"]

#: Most Rabin pairs an imported acceptance condition may expand to.
MAX_PAIRS = 31


class HoaError(InputError):
    """A HOA text is malformed or describes an automaton that is not a DRA we can represent."""


# ---------------------------------------------------------------------------------------------
# export
# ---------------------------------------------------------------------------------------------
def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _cube_label(pos: int, neg: int, k: int) -> str:
    lits = [str(i) if pos >> i & 1 else f"!{i}" for i in range(k) if (pos | neg) >> i & 1]
    return "&".join(lits) if lits else "t"


def guard_label(guard: tuple[tuple[int, int], ...], k: int) -> str:
    """The HOA label of a guard (a disjunction of cubes) over ``k`` propositions: ``t``, ``f``
    or a disjunction of conjunctions of literals ``0``, ``!1``, ..."""
    if not guard:
        return "f"
    parts = [_cube_label(p, n, k) for p, n in guard]
    if "t" in parts:
        return "t"
    if len(parts) == 1:
        return parts[0]
    return " | ".join(f"({p})" if "&" in p else p for p in parts)


def acceptance_string(num_pairs: int) -> str:
    """The HOA ``Acceptance:`` value of ``num_pairs`` Rabin pairs.

    >>> acceptance_string(0), acceptance_string(1), acceptance_string(2)
    ('0 f', '2 Fin(0) & Inf(1)', '4 (Fin(0) & Inf(1)) | (Fin(2) & Inf(3))')
    """
    if num_pairs == 0:
        return "0 f"
    if num_pairs == 1:
        return "2 Fin(0) & Inf(1)"
    return f"{2 * num_pairs} " + " | ".join(f"(Fin({2 * i}) & Inf({2 * i + 1}))" for i in range(num_pairs))


def to_hoa(dra: DRA, name: str | None = None) -> str:
    """HOA v1 text of ``dra`` (complete, deterministic, transition-based Rabin acceptance).

    Examples
    --------
    >>> a = DRA(ap=("p",), initial=0, num_pairs=1,
    ...         edges=((Edge(((1, 0),), 0, inf_bit(0)), Edge(((0, 1),), 0, 0)),))
    >>> print(to_hoa(a))  # doctest: +NORMALIZE_WHITESPACE
    HOA: v1
    States: 1
    Start: 0
    AP: 1 "p"
    acc-name: Rabin 1
    Acceptance: 2 Fin(0) & Inf(1)
    properties: trans-labels explicit-labels trans-acc complete deterministic
    --BODY--
    State: 0
    [0] 0 {1}
    [!0] 0
    --END--
    >>> from_hoa(to_hoa(a)).step(0, {"p"})
    (0, 2)
    """
    k = len(dra.ap)
    lines = ["HOA: v1"]
    nm = dra.name if name is None else name
    if nm:
        lines.append(f"name: {_quote(nm)}")
    lines.append(f"States: {dra.num_states}")
    lines.append(f"Start: {dra.initial}")
    lines.append(f"AP: {k}" + "".join(" " + _quote(a) for a in dra.ap))
    lines.append(f"acc-name: Rabin {dra.num_pairs}" if dra.num_pairs else "acc-name: none")
    lines.append(f"Acceptance: {acceptance_string(dra.num_pairs)}")
    lines.append("properties: trans-labels explicit-labels trans-acc complete deterministic")
    lines.append("--BODY--")
    for q, es in enumerate(dra.edges):
        lines.append(f"State: {q}")
        for e in es:
            if not e.guard:
                continue
            marks = [str(b) for b in range(2 * dra.num_pairs) if e.marks >> b & 1]
            acc = " {" + " ".join(marks) + "}" if marks else ""
            lines.append(f"[{guard_label(e.guard, k)}] {e.dst}{acc}")
    lines.append("--END--")
    return "\n".join(lines) + "\n"


def save_hoa(dra: DRA, path: str | os.PathLike[str]) -> None:
    """Write ``to_hoa(dra)`` to ``path`` atomically (:func:`secplan.files.write_atomic`)."""
    write_atomic(path, to_hoa(dra))


# ---------------------------------------------------------------------------------------------
# tokenizer
# ---------------------------------------------------------------------------------------------
_TOKEN = re.compile(
    r"""
    (?P<ws>[ \t\r\n]+)
  | (?P<comment>/\*(?:.|\n)*?\*/)
  | (?P<header>[A-Za-z_][A-Za-z0-9_-]*:)
  | (?P<sep>--BODY--|--END--|--ABORT--)
  | (?P<string>"(?:[^"\\]|\\.)*")
  | (?P<int>[0-9]+)
  | (?P<alias>@[A-Za-z0-9_-]+)
  | (?P<ident>[A-Za-z_][A-Za-z0-9_-]*)
  | (?P<punct>[!&|()\[\]{}])
    """,
    re.VERBOSE,
)


@dataclass(frozen=True)
class _Tok:
    kind: str
    text: str
    line: int


def _tokenize(text: str) -> list[_Tok]:
    out: list[_Tok] = []
    pos, line = 0, 1
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise HoaError(f"HOA line {line}: unexpected character {text[pos]!r}")
        kind = m.lastgroup or ""
        tok = m.group()
        if kind not in ("ws", "comment"):
            out.append(_Tok(kind, tok, line))
        line += tok.count("\n")
        pos = m.end()
    return out


class _Stream:
    def __init__(self, toks: list[_Tok]) -> None:
        self.toks = toks
        self.i = 0

    def peek(self) -> _Tok | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def line(self) -> int:
        t = self.peek()
        return t.line if t else (self.toks[-1].line if self.toks else 1)

    def next(self, what: str) -> _Tok:
        t = self.peek()
        if t is None:
            raise HoaError(f"HOA line {self.line()}: unexpected end of input, expected {what}")
        self.i += 1
        return t

    def expect(self, kind: str, text: str | None = None, what: str = "") -> _Tok:
        t = self.next(what or (text or kind))
        if t.kind != kind or (text is not None and t.text != text):
            raise HoaError(f"HOA line {t.line}: expected {what or text or kind}, found {t.text!r}")
        return t

    def at(self, kind: str, text: str | None = None) -> bool:
        t = self.peek()
        return t is not None and t.kind == kind and (text is None or t.text == text)


# ---------------------------------------------------------------------------------------------
# label expressions -> boolean masks over letter codes
# ---------------------------------------------------------------------------------------------
class _Labels:
    """Parses label expressions into boolean masks over the 2^k letter codes."""

    def __init__(self, k: int, aliases: dict[str, list[_Tok]]) -> None:
        self.k = k
        self.aliases = aliases
        self.codes = np.arange(1 << k, dtype=np.int64)
        self.expanding: set[str] = set()

    def parse(self, s: _Stream) -> np.ndarray:
        m = self._and(s)
        while s.at("punct", "|"):
            s.next("|")
            m = m | self._and(s)
        return m

    def _and(self, s: _Stream) -> np.ndarray:
        m = self._atom(s)
        while s.at("punct", "&"):
            s.next("&")
            m = m & self._atom(s)
        return m

    def _atom(self, s: _Stream) -> np.ndarray:
        t = s.next("a label")
        if t.kind == "punct" and t.text == "!":
            return ~self._atom(s)
        if t.kind == "punct" and t.text == "(":
            m = self.parse(s)
            s.expect("punct", ")")
            return m
        if t.kind == "ident" and t.text in ("t", "f"):
            return np.full(1 << self.k, t.text == "t")
        if t.kind == "int":
            i = int(t.text)
            if i >= self.k:
                raise HoaError(f"HOA line {t.line}: atomic proposition {i} out of range (AP: {self.k})")
            return (self.codes >> i & 1).astype(bool)
        if t.kind == "alias":
            if t.text not in self.aliases:
                raise HoaError(f"HOA line {t.line}: undefined alias {t.text}")
            if t.text in self.expanding:
                raise HoaError(f"HOA line {t.line}: recursive alias {t.text}")
            self.expanding.add(t.text)
            sub = _Stream(self.aliases[t.text])
            m = self.parse(sub)
            if sub.peek() is not None:
                raise HoaError(f"HOA line {sub.line()}: junk after the definition of {t.text}")
            self.expanding.discard(t.text)
            return m
        raise HoaError(f"HOA line {t.line}: expected a label, found {t.text!r}")


# ---------------------------------------------------------------------------------------------
# acceptance conditions -> Rabin pairs
# ---------------------------------------------------------------------------------------------
# An acceptance literal is (set, negated); a DNF clause is (fins, infs) of frozensets of literals.
_Lit = tuple[int, bool]
_Clause = tuple[frozenset[_Lit], frozenset[_Lit]]


def _acc_parse(s: _Stream, nsets: int) -> list[_Clause]:
    def disj() -> list[_Clause]:
        d = conj()
        while s.at("punct", "|"):
            s.next("|")
            d = _dnf_or(d, conj())
        return d

    def conj() -> list[_Clause]:
        d = atom()
        while s.at("punct", "&"):
            s.next("&")
            d = _dnf_and(d, atom(), s.line())
        return d

    def atom() -> list[_Clause]:
        t = s.next("an acceptance condition")
        if t.kind == "punct" and t.text == "(":
            d = disj()
            s.expect("punct", ")")
            return d
        if t.kind == "ident" and t.text in ("t", "f"):
            return [(frozenset(), frozenset())] if t.text == "t" else []
        if t.kind == "ident" and t.text in ("Fin", "Inf"):
            s.expect("punct", "(", what="'(' after " + t.text)
            neg = False
            if s.at("punct", "!"):
                s.next("!")
                neg = True
            n = s.expect("int", what="an acceptance set number")
            if int(n.text) >= nsets:
                raise HoaError(f"HOA line {n.line}: acceptance set {n.text} out of range (Acceptance: {nsets})")
            s.expect("punct", ")")
            lit = (int(n.text), neg)
            if t.text == "Fin":
                return [(frozenset([lit]), frozenset())]
            return [(frozenset(), frozenset([lit]))]
        raise HoaError(f"HOA line {t.line}: expected Fin, Inf, t, f or '(', found {t.text!r}")

    return disj()


def _dnf_or(a: list[_Clause], b: list[_Clause]) -> list[_Clause]:
    out = list(a)
    for c in b:
        if c not in out:
            out.append(c)
    return out


def _dnf_and(a: list[_Clause], b: list[_Clause], line: int) -> list[_Clause]:
    out: list[_Clause] = []
    for fa, ia in a:
        for fb, ib in b:
            c = (fa | fb, ia | ib)
            if c not in out:
                out.append(c)
            if len(out) > 4 * MAX_PAIRS:
                raise HoaError(f"HOA line {line}: acceptance condition too large for {MAX_PAIRS} Rabin pairs")
    return out


def _clean_clauses(clauses: list[_Clause], line: int) -> list[_Clause]:
    """Drop unsatisfiable clauses (Fin(x) & Inf(x)) and clauses subsumed by another one."""
    kept = [c for c in clauses if not (c[0] & c[1])]
    out: list[_Clause] = []
    for c in kept:
        if any(o != c and o[0] <= c[0] and o[1] <= c[1] for o in kept):
            continue  # a weaker clause o (fewer constraints) already accepts every run c accepts
        if c not in out:
            out.append(c)
    for fins, infs in out:
        if len(infs) > 1:
            shown = " & ".join(f"Inf({'!' if ng else ''}{x})" for x, ng in sorted(infs))
            raise HoaError(
                f"HOA line {line}: acceptance clause with {shown} needs a generalized Rabin (or Streett) "
                "pair; only Rabin-like and parity acceptance can be imported"
            )
    if len(out) > MAX_PAIRS:
        raise HoaError(f"HOA line {line}: acceptance condition needs {len(out)} Rabin pairs (at most {MAX_PAIRS})")
    return out


def _lit_holds(lit: _Lit, sets: int) -> bool:
    x, neg = lit
    return bool(sets >> x & 1) != neg


# ---------------------------------------------------------------------------------------------
# import
# ---------------------------------------------------------------------------------------------
def from_hoa(text: str) -> DRA:
    """Parse one deterministic automaton in HOA v1 into a :class:`DRA`.

    Parameters
    ----------
    text : str
        HOA v1 text (one automaton; anything after its ``--END--`` is ignored).

    Returns
    -------
    DRA
        Complete (missing edges go to a rejecting sink, added only when needed), with one Rabin
        pair per clause of the acceptance condition's DNF; state numbers kept.

    Raises
    ------
    HoaError
        Malformed text, alternation, several initial states, nondeterminism, an acceptance
        condition that is neither Rabin-like nor parity, or more than ``MAX_ENUM_AP`` propositions.

    Examples
    --------
    A parity automaton with three colours becomes two Rabin pairs, (C={0}, B={1}) and
    (C={0, 2}, B=all edges):

    >>> a = from_hoa('''HOA: v1 States: 1 Start: 0 AP: 1 "p" acc-name: parity min odd 3
    ... Acceptance: 3 Fin(0) & (Inf(1) | Fin(2)) --BODY-- State: 0 [0] 0 {1} [!0] 0 {2} --END--''')
    >>> a.num_pairs, a.step(0, {"p"}), a.step(0, set())
    (2, (0, 10), (0, 12))
    """
    s = _Stream(_tokenize(text))
    h = _read_header(s)
    k, clauses = _check_header(h)
    body = _read_body(s, _Labels(k, h.aliases), h.n_sets, k)
    n_states, start = _states_and_start(h, body)
    edges = _complete_edges(body, n_states, h.ap, clauses)
    try:
        return DRA(ap=tuple(h.ap), initial=start, num_pairs=len(clauses), edges=edges, name=h.name)
    except AutomatonError as exc:  # pragma: no cover - the checks above should make this impossible
        raise HoaError(f"HOA: {exc}") from exc


@dataclass
class _Header:
    """What the header items before ``--BODY--`` say."""

    n_states: int | None = None
    starts: list[int] = field(default_factory=list)
    ap: list[str] = field(default_factory=list)
    aliases: dict[str, list[_Tok]] = field(default_factory=dict)
    acc_tokens: list[_Tok] | None = None
    n_sets: int = 0
    acc_line: int = 0
    name: str = ""
    body_line: int = 0


#: per state: its edges as (letter mask, destination, acceptance sets, line)
_Body = dict[int, list[tuple[np.ndarray, int, int, int]]]


def _values_until_next_item(s: _Stream, what: str) -> list[_Tok]:
    """The tokens of a header item's value: up to the next header item or separator."""
    toks = []
    while not (s.at("header") or s.at("sep")):
        toks.append(s.next(what))
    return toks


def _read_header(s: _Stream) -> _Header:
    """Step 1: ``HOA: v1`` and the header items, through ``--BODY--``."""
    s.expect("header", "HOA:", what="'HOA: v1' at the start")
    v = s.expect("ident", what="a version after HOA:")
    if not v.text.startswith("v1"):
        raise HoaError(f"HOA line {v.line}: unsupported version {v.text!r} (expected v1)")
    h = _Header()
    while not s.at("sep", "--BODY--"):
        t = s.next("--BODY--")
        if t.kind != "header":
            raise HoaError(f"HOA line {t.line}: expected a header item or --BODY--, found {t.text!r}")
        if t.text == "States:":
            h.n_states = int(s.expect("int", what="a number of states").text)
        elif t.text == "Start:":
            first = int(s.expect("int", what="a start state").text)
            if s.at("punct", "&"):
                raise HoaError(f"HOA line {t.line}: conjunctive start states (alternation) are not supported")
            h.starts.append(first)
        elif t.text == "AP:":
            n = int(s.expect("int", what="a number of atomic propositions").text)
            h.ap = [_unquote(s.expect("string", what="an atomic proposition name in quotes").text) for _ in range(n)]
            if len(set(h.ap)) != len(h.ap):
                raise HoaError(f"HOA line {t.line}: duplicate atomic propositions {h.ap}")
        elif t.text == "Alias:":
            al = s.expect("alias", what="an alias name @...")
            h.aliases[al.text] = _values_until_next_item(s, "a label")
        elif t.text == "Acceptance:":
            h.acc_line = t.line
            h.n_sets = int(s.expect("int", what="a number of acceptance sets").text)
            h.acc_tokens = _values_until_next_item(s, "an acceptance condition")
        elif t.text == "name:":
            h.name = _unquote(s.expect("string", what="a name in quotes").text)
        else:
            # acc-name, tool, properties, controllable-AP and unknown headers: skip their values
            _values_until_next_item(s, "a header value")
    h.body_line = s.expect("sep", "--BODY--").line
    return h


def _check_header(h: _Header) -> tuple[int, list[_Clause]]:
    """Step 2: the header's constraints; the number of propositions and the acceptance
    condition's DNF clauses (one Rabin pair each)."""
    if h.acc_tokens is None:
        raise HoaError(f"HOA line {h.body_line}: no Acceptance: header")
    if len(h.starts) > 1:
        raise HoaError(f"HOA line {h.body_line}: {len(h.starts)} initial states: the automaton is not deterministic")
    k = len(h.ap)
    if k > MAX_ENUM_AP:
        raise HoaError(f"HOA: {k} atomic propositions (at most {MAX_ENUM_AP} are supported)")
    if not h.acc_tokens:
        raise HoaError(f"HOA line {h.acc_line}: empty acceptance condition")
    acc_stream = _Stream(h.acc_tokens)
    clauses = _acc_parse(acc_stream, h.n_sets)
    junk = acc_stream.peek()
    if junk is not None:
        raise HoaError(f"HOA line {acc_stream.line()}: junk after the acceptance condition: {junk.text!r}")
    return k, _clean_clauses(clauses, h.acc_line)


def _read_body(s: _Stream, labels: _Labels, n_sets: int, k: int) -> _Body:
    """Step 3: the states and their edges, through ``--END--``."""
    body: _Body = {}
    while not s.at("sep", "--END--"):
        t = s.expect("header", "State:", what="State: or --END--")
        state_label = None
        if s.at("punct", "["):
            s.next("[")
            state_label = labels.parse(s)
            s.expect("punct", "]")
        q = int(s.expect("int", what="a state number").text)
        if q in body:
            raise HoaError(f"HOA line {t.line}: state {q} defined twice")
        if s.at("string"):
            s.next("a state name")
        state_sets = _read_sets(s, n_sets) if s.at("punct", "{") else 0
        body[q] = _read_edges(s, labels, state_label, state_sets, n_sets, k)
    s.expect("sep", "--END--")
    return body


def _read_edges(s: _Stream, labels: _Labels, state_label, state_sets: int, n_sets: int, k: int):
    """The edges of one state, up to the next ``State:`` or separator."""
    edges: list[tuple[np.ndarray, int, int, int]] = []
    implicit = 0
    while not (s.at("header", "State:") or s.at("sep")):
        et = s.peek()
        if et is None:
            raise HoaError(f"HOA line {s.line()}: unexpected end of input, expected an edge, State: or --END--")
        if s.at("punct", "["):
            if state_label is not None:
                raise HoaError(f"HOA line {et.line}: edge label in a state that has a state label")
            s.next("[")
            mask = labels.parse(s)
            s.expect("punct", "]")
        elif state_label is not None:
            mask = state_label
        else:
            if implicit >= (1 << k):
                raise HoaError(f"HOA line {et.line}: more implicit edges than the {1 << k} letters")
            mask = np.zeros(1 << k, dtype=bool)
            mask[implicit] = True  # implicit labels enumerate letters with AP 0 least significant
            implicit += 1
        dt = s.expect("int", what="a destination state")
        if s.at("punct", "&"):
            raise HoaError(f"HOA line {dt.line}: conjunction of destinations (alternation) is not supported")
        sets = state_sets | (_read_sets(s, n_sets) if s.at("punct", "{") else 0)
        edges.append((mask, int(dt.text), sets, dt.line))
    return edges


def _states_and_start(h: _Header, body: _Body) -> tuple[int, int]:
    """Step 4: the number of states (``States:`` or the largest number used) and the start."""
    n_states = h.n_states
    if n_states is None:
        n_states = 1 + max([*body, *h.starts, *(d for es in body.values() for _, d, _, _ in es)], default=0)
    if n_states == 0:
        raise HoaError("HOA: an automaton with no states has an empty language; give it a rejecting state")
    if not h.starts:
        raise HoaError(f"HOA line {h.body_line}: no Start: header (an automaton without initial state)")
    start = h.starts[0]
    if not 0 <= start < n_states:
        raise HoaError(f"HOA: start state {start} out of range 0..{n_states - 1}")
    return n_states, start


def _marks_of(clauses: list[_Clause], sets: int) -> int:
    """The Rabin marks of an edge in the acceptance ``sets`` (one pair per DNF clause)."""
    m = 0
    for i, (fins, infs) in enumerate(clauses):
        if any(_lit_holds(l, sets) for l in fins):
            m |= fin_bit(i)
        if not infs or any(_lit_holds(l, sets) for l in infs):
            m |= inf_bit(i)
    return m


def _complete_edges(body: _Body, n_states: int, ap: list[str], clauses: list[_Clause]) -> tuple[tuple[Edge, ...], ...]:
    """Step 5: per state, the edges grouped by (destination, marks) with cube guards; checks
    determinism and sends missing letters to a rejecting sink (added only when needed)."""
    k = len(ap)
    pairs = len(clauses)
    sink = n_states
    need_sink = False
    states: list[tuple[Edge, ...]] = []
    for q in range(n_states):
        covered = np.zeros(1 << k, dtype=bool)
        groups: dict[tuple[int, int], np.ndarray] = {}
        for mask, dst, sets, line in body.get(q, []):
            if not 0 <= dst < n_states:
                raise HoaError(f"HOA line {line}: destination {dst} out of range 0..{n_states - 1}")
            if (covered & mask).any():
                code = int(np.flatnonzero(covered & mask)[0])
                letter = sorted(a for i, a in enumerate(ap) if code >> i & 1)
                raise HoaError(
                    f"HOA line {line}: state {q} has two edges for the letter {{{', '.join(letter)}}}: "
                    "the automaton is not deterministic"
                )
            covered |= mask
            key = (dst, _marks_of(clauses, sets))
            groups[key] = groups[key] | mask if key in groups else mask
        if not covered.all():
            need_sink = True
            key = (sink, 0)
            groups[key] = groups[key] | ~covered if key in groups else ~covered
        states.append(edges_from_letter_sets(groups, k))
    if need_sink:
        all_fin = sum(fin_bit(i) for i in range(pairs))
        states.append((Edge(((0, 0),), sink, all_fin),))
    return tuple(states)


def _unquote(s: str) -> str:
    return re.sub(r"\\(.)", r"\1", s[1:-1])


def _read_sets(s: _Stream, n_sets: int) -> int:
    s.expect("punct", "{")
    sets = 0
    while not s.at("punct", "}"):
        t = s.expect("int", what="an acceptance set number or '}'")
        x = int(t.text)
        if x >= n_sets:
            raise HoaError(f"HOA line {t.line}: acceptance set {x} out of range (Acceptance: {n_sets})")
        sets |= 1 << x
    s.expect("punct", "}")
    return sets


def load_hoa(path: str | os.PathLike[str]) -> DRA:
    """Read a HOA v1 file (see :func:`from_hoa`); errors name the file."""
    text = Path(path).read_text(encoding="utf-8")
    try:
        return from_hoa(text)
    except HoaError as exc:
        raise HoaError(f"{path}: {exc}") from exc
