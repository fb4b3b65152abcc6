r"""Parser for LTL formulas in Spot's syntax (docs/semantics.md §3).

Grammar
-------
::

    formula  := level1
    level1   := level2 (("->" | "=>" | "<->" | "<=>") level2)*     right-associative
    level2   := level3 (("|" | "||") level3)*                       n-ary Or
    level3   := level4 (("xor" | "^") level4)*                      left-associative
    level4   := level5 (("&" | "&&") level5)*                       n-ary And
    level5   := unary (("U" | "R" | "V" | "W" | "M") unary)*       right-associative
    unary    := ("!" | "~") unary
              | "X" ["[" NUM "]"] unary
              | ("F" | "G") ["[" NUM (".." | ":") [NUM | "$"] "]" | "<=" NUM] unary
              | primary
    primary  := "true" | "false" | "1" | "0" | IDENT | QUOTED | "(" formula ")"

Precedence, from loosest to tightest, is exactly Spot's (checked against ``spot.formula`` in
``tests/verify/ltl/test_ltl_parser.py``): ``->``/``<->`` (one level, right-associative:
``a -> b <-> c`` is ``a -> (b <-> c)``), then ``|``, ``xor`` (``a | b xor c`` is
``a | (b xor c)`` and ``a & b xor c`` is ``(a & b) xor c``), ``&``, the binary temporal
operators ``U R W M`` (one level, right-associative: ``a U b W c`` is ``a U (b W c)``), and
the prefix operators ``! X F G``, which bind tightest (``X a U b`` is ``(X a) U b``,
``F a & b`` is ``(F a) & b``).

Tokens
------
* Constants ``true``/``false``; Spot's alternatives ``1``/``0``, ``True``/``False``,
  ``TRUE``/``FALSE`` are accepted too.
* Alternatives accepted for compatibility with Spot and Spin: ``&&``, ``||``, ``=>``, ``<=>``,
  ``^`` (xor), ``~`` (not), ``V`` (release). Not accepted: Spin's ``[]``/``<>``, Spot's
  ``X[!]``, PSL/SERE syntax.
* Identifiers are ``[A-Za-z_][A-Za-z0-9_.]*`` other than a keyword (``true false True False
  TRUE FALSE xor U R V W M X F G``). As in Spot, an identifier that starts with ``F``, ``G`` or
  ``X`` followed by a letter or ``_`` is read as that operator applied to the rest:
  ``GFa`` is ``G F a`` and ``Foo`` is ``F oo``; write ``"Foo"`` for the proposition.
  Any other proposition name (spaces, keywords, leading digits) is written in double quotes.
* Bounded operators: ``X[n] f`` (n steps ahead), ``F[i..j] f`` and ``G[i..j] f`` (positions
  i..j ahead, both included; ``:`` may replace ``..``), ``F[i..] f`` = ``X[i] F f`` (also
  ``F[i..$]``), and the paper's ``F<=k f`` = ``F[0..k] f``, which **includes the present step**
  (docs/semantics.md §3). ``F[i..j]`` with i > j is rejected (Spot silently swaps the bounds). Bounds
  above ``max_bound`` are rejected.

A :class:`ParseError` names the 1-based column and what was expected.

References
----------
Spot, *Syntax of LTL formulas*, https://spot.lre.epita.fr/ioltl.html;
Bozkurt, Wang, Pajic, ICRA 2021, eq. (5)-(7) (the bounded eventually).

Examples
--------
>>> from secplan.verify.ltl.ast import Atom, And, Finally, Globally, BoundedFinally
>>> parse("GF b & GF c") == And((Globally(Finally(Atom("b"))), Globally(Finally(Atom("c")))))
True
>>> parse("F<=1 a") == BoundedFinally(0, 1, Atom("a"))
True
>>> parse("a & (b")
Traceback (most recent call last):
...
secplan.verify.ltl.parser.ParseError: column 7: expected ')' but found end of formula in 'a & (b'
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass

from secplan.errors import InputError
from secplan.verify.ltl.ast import (
    FALSE, TRUE, And, Atom, BoundedFinally, BoundedGlobally, Equiv, Finally, Formula,
    FormulaError, Globally, Implies, Next, NextN, Not, Or, Release, StrongRelease, Until,
    WeakUntil, Xor, children, subformulas,
)

__all__ = ["parse", "ParseError", "DEFAULT_MAX_BOUND", "DEFAULT_MAX_DEPTH", "DEFAULT_MAX_NESTING",
           "DEFAULT_MAX_LENGTH", "KEYWORDS", "nesting_depth", "excerpt"]

#: Largest number accepted in ``X[n]``, ``F[i..j]``, ``G[i..j]`` and ``F<=k``.
DEFAULT_MAX_BOUND = 10_000
#: Deepest parenthesis nesting accepted (the parser recurses about 5 frames per level).
DEFAULT_MAX_DEPTH = 1000
DEFAULT_MAX_NESTING = 300
"""Deepest operator nesting of the syntax tree (prefix operators included) the translators
accept: their passes recurse on the tree, and Python's stack holds about 500 levels."""
DEFAULT_MAX_LENGTH = 20_000
"""Longest formula text the translators accept, in characters (Spot crashes on some 100 KB
formulas)."""

KEYWORDS = frozenset({"true", "false", "True", "False", "TRUE", "FALSE", "xor",
                      "U", "R", "V", "W", "M", "X", "F", "G"})
_CONST = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}


class ParseError(InputError):
    """A formula text is not well formed.

    Attributes
    ----------
    text : str
        The formula text.
    column : int
        1-based column of the offending token (``len(text) + 1`` at the end).
    expected : str
        What the parser expected there.
    """

    def __init__(self, text: str, column: int, expected: str, found: str):
        self.text, self.column, self.expected, self.found = text, column, expected, found
        super().__init__(f"column {column}: expected {expected} but found {found} in {excerpt(text, column)}")


def excerpt(text: str, column: int = 1, width: int = 60) -> str:
    """``repr(text)``, or for a long text the part around ``column`` and its length.

    >>> excerpt("a" * 1000, 500)
    "...'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa'... (a formula of 1000 characters)"
    """
    if len(text) <= width + 20:
        return repr(text)
    lo = max(0, min(column - 1 - width // 2, len(text) - width))
    part = text[lo:lo + width]
    return (("..." if lo > 0 else "") + repr(part) + ("..." if lo + width < len(text) else "")
            + f" (a formula of {len(text)} characters)")


def nesting_depth(f: Formula) -> int:
    """Height of the syntax tree of ``f`` (an atom: 1), computed without recursion.

    >>> nesting_depth(parse("X X a & b"))
    4
    """
    memo: dict[Formula, int] = {}
    for g in subformulas(f):
        memo[g] = 1 + max((memo[c] for c in children(g)), default=0)
    return memo[f]


@dataclass(frozen=True)
class _Tok:
    kind: str   # "op", "ident", "quoted", "num", "end"
    value: str
    pos: int    # 0-based offset

    def describe(self) -> str:
        if self.kind == "end":
            return "end of formula"
        if self.kind == "quoted":
            return f'"{self.value}"'
        return repr(self.value)


_OPS = ["<->", "<=>", "->", "=>", "<=", "&&", "||", "..", "!", "~", "&", "|", "^", "(", ")",
        "[", "]", ":", "$"]
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_.]*")
_NUM = re.compile(r"[0-9]+")
_SPLIT = frozenset("FGX")


def _lex(text: str) -> list[_Tok]:
    toks: list[_Tok] = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        if ch.isspace():
            i += 1
            continue
        if ch == '"':
            j = text.find('"', i + 1)
            if j < 0:
                raise ParseError(text, i + 1, 'a closing \'"\'', "end of formula")
            name = text[i + 1:j]
            if not name or "\n" in name or "\r" in name:
                raise ParseError(text, i + 1, "a non-empty quoted proposition on one line", repr(text[i:j + 1]))
            toks.append(_Tok("quoted", name, i))
            i = j + 1
            continue
        m = _NUM.match(text, i)
        if m:
            toks.append(_Tok("num", m.group(), i))
            i = m.end()
            continue
        m = _IDENT.match(text, i)
        if m:
            word, pos = m.group(), i
            # Spot: "GFa" is G F a, "Foo" is F oo (an F/G/X prefix followed by a letter or _).
            while (word not in KEYWORDS and len(word) > 1 and word[0] in _SPLIT
                   and (word[1].isalpha() or word[1] == "_")):
                toks.append(_Tok("op", word[0], pos))
                word, pos = word[1:], pos + 1
            toks.append(_Tok("op" if word in KEYWORDS else "ident", word, pos))
            i = m.end()
            continue
        for op in _OPS:
            if text.startswith(op, i):
                toks.append(_Tok("op", op, i))
                i += len(op)
                break
        else:
            raise ParseError(text, i + 1, "an operator, a proposition or '('", repr(ch))
    toks.append(_Tok("end", "", n))
    return toks


# binary operator -> (level, constructor)
_BINARY = {
    "->": (1, Implies), "=>": (1, Implies), "<->": (1, Equiv), "<=>": (1, Equiv),
    "|": (2, Or), "||": (2, Or),
    "xor": (3, Xor), "^": (3, Xor),
    "&": (4, And), "&&": (4, And),
    "U": (5, Until), "R": (5, Release), "V": (5, Release), "W": (5, WeakUntil), "M": (5, StrongRelease),
}
_RIGHT_ASSOC = {1, 5}
_FORMULA = "a formula (proposition, constant, '(' or a prefix operator)"


class _Parser:
    def __init__(self, text: str, max_bound: int, max_depth: int):
        self.text, self.max_bound, self.max_depth = text, max_bound, max_depth
        self.toks = _lex(text)
        self.i = 0
        self.depth = 0

    # -- token helpers
    def peek(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        t = self.toks[self.i]
        self.i += 1
        return t

    def fail(self, expected: str, tok: _Tok | None = None) -> ParseError:
        tok = tok or self.peek()
        return ParseError(self.text, tok.pos + 1, expected, tok.describe())

    def expect(self, value: str) -> _Tok:
        t = self.peek()
        if t.kind != "op" or t.value != value:
            raise self.fail(repr(value))
        return self.take()

    def number(self) -> int:
        t = self.peek()
        if t.kind != "num":
            raise self.fail("a number")
        self.take()
        v = int(t.value)
        if v > self.max_bound:
            raise ParseError(self.text, t.pos + 1, f"a bound of at most {self.max_bound}", t.value)
        return v

    # -- grammar
    def formula(self) -> Formula:
        f = self.expr(1)
        t = self.peek()
        if t.kind != "end":
            raise self.fail("a binary operator or end of formula")
        return f

    def binop(self) -> tuple[int, type] | None:
        t = self.peek()
        if t.kind == "op" and t.value in _BINARY:
            return _BINARY[t.value]
        return None

    def expr(self, min_level: int) -> Formula:
        """Precedence climbing; chains at one level are folded iteratively (no deep recursion)."""
        left = self.unary()
        while True:
            op = self.binop()
            if op is None or op[0] < min_level:
                return left
            level = op[0]
            operands, ctors = [left], []
            while (op := self.binop()) is not None and op[0] == level:
                self.take()
                ctors.append(op[1])
                operands.append(self.expr(level + 1))
            if level in _RIGHT_ASSOC:
                acc = operands[-1]
                for ctor, g in zip(reversed(ctors), reversed(operands[:-1])):
                    acc = ctor(g, acc)
            elif level == 3:
                acc = operands[0]
                for ctor, g in zip(ctors, operands[1:]):
                    acc = ctor(acc, g)
            else:  # n-ary & and |
                acc = ctors[0](tuple(operands))
            left = acc

    def unary(self) -> Formula:
        prefix: list[tuple] = []
        while True:
            t = self.peek()
            if t.kind != "op":
                break
            if t.value in ("!", "~"):
                self.take()
                prefix.append(("not",))
            elif t.value == "X":
                self.take()
                if self.peek().kind == "op" and self.peek().value == "[":
                    self.take()
                    n = self.number()
                    self.expect("]")
                    prefix.append(("nextn", n))
                else:
                    prefix.append(("next",))
            elif t.value in ("F", "G"):
                self.take()
                prefix.append(self.bounds(t.value))
            else:
                break
        f = self.primary()
        for p in reversed(prefix):
            f = self.apply(p, f)
        return f

    def bounds(self, op: str) -> tuple:
        t = self.peek()
        if t.kind == "op" and t.value == "<=":
            self.take()
            return (op, 0, self.number())
        if not (t.kind == "op" and t.value == "["):
            return (op,)
        self.take()
        lo_tok = self.peek()
        lo = self.number()
        sep = self.peek()
        if not (sep.kind == "op" and sep.value in ("..", ":")):
            raise self.fail("'..' or ':'")
        self.take()
        end = self.peek()
        if end.kind == "op" and end.value in ("]", "$"):
            if end.value == "$":
                self.take()
            self.expect("]")
            return (op, lo, None)
        hi = self.number()
        self.expect("]")
        if lo > hi:
            raise ParseError(self.text, lo_tok.pos + 1, f"a lower bound of at most {hi}", str(lo))
        return (op, lo, hi)

    @staticmethod
    def apply(p: tuple, f: Formula) -> Formula:
        kind = p[0]
        if kind == "not":
            return Not(f)
        if kind == "next":
            return Next(f)
        if kind == "nextn":
            return NextN(p[1], f)
        unb, bnd = (Finally, BoundedFinally) if kind == "F" else (Globally, BoundedGlobally)
        if len(p) == 1:
            return unb(f)
        lo, hi = p[1], p[2]
        if hi is None:  # F[i..] f = X[i] F f
            return unb(f) if lo == 0 else NextN(lo, unb(f))
        return bnd(lo, hi, f)

    def primary(self) -> Formula:
        t = self.peek()
        if t.kind == "ident":
            self.take()
            return Atom(t.value)
        if t.kind == "quoted":
            self.take()
            return Atom(t.value)
        if t.kind == "num" and t.value in ("0", "1"):
            self.take()
            return TRUE if t.value == "1" else FALSE
        if t.kind == "op" and t.value in _CONST:
            self.take()
            return TRUE if _CONST[t.value] else FALSE
        if t.kind == "op" and t.value == "(":
            self.take()
            self.depth += 1
            if self.depth > self.max_depth:
                raise self.fail(f"at most {self.max_depth} nested parentheses", t)
            f = self.expr(1)
            self.expect(")")
            self.depth -= 1
            return f
        raise self.fail(_FORMULA)


def parse(text: str, *, max_bound: int = DEFAULT_MAX_BOUND, max_depth: int = DEFAULT_MAX_DEPTH,
          max_nesting: int | None = None, max_length: int | None = None) -> Formula:
    """Parse an LTL formula written in Spot's syntax (see the module docstring).

    Parameters
    ----------
    text : str
        The formula.
    max_bound : int
        Largest number accepted in a bounded operator.
    max_depth : int
        Deepest parenthesis nesting accepted.
    max_nesting : int, optional
        Deepest operator nesting of the result (:func:`nesting_depth`) accepted (default: any;
        the translator passes :data:`DEFAULT_MAX_NESTING`).
    max_length : int, optional
        Longest text accepted, in characters (default: any; the translator passes
        :data:`DEFAULT_MAX_LENGTH`).

    Returns
    -------
    Formula

    Raises
    ------
    ParseError
        With the 1-based column and what was expected there.

    Examples
    --------
    >>> from secplan.verify.ltl.ast import Atom, Until, Next
    >>> parse("X a U b") == Until(Next(Atom("a")), Atom("b"))
    True
    >>> parse("F[3..1] a")
    Traceback (most recent call last):
    ...
    secplan.verify.ltl.parser.ParseError: column 3: expected a lower bound of at most 1 but found 3 in 'F[3..1] a'
    """
    if not isinstance(text, str):
        raise TypeError(f"parse() needs a str, got {type(text).__name__}")
    if max_length is not None and len(text) > max_length:
        raise ParseError(text, max_length + 1, f"a formula of at most {max_length} characters",
                         f"{len(text)} characters")
    p = _Parser(text, max_bound, max_depth)
    old_limit = sys.getrecursionlimit()
    need = 8 * max_depth + 500  # Python 3.11 frames do not use the C stack, so this is safe
    try:
        if need > old_limit:
            sys.setrecursionlimit(need)
        f = p.formula()
    except RecursionError:  # pragma: no cover - the depth limit should catch this first
        raise ParseError(text, 1, "a less deeply nested formula", "too deep a nesting") from None
    except FormulaError as e:  # a node rejected its arguments
        raise ParseError(text, p.peek().pos + 1, "a well-formed formula", str(e)) from None
    finally:
        if need > old_limit:
            sys.setrecursionlimit(old_limit)
    if max_nesting is not None:
        d = nesting_depth(f)
        if d > max_nesting:
            raise ParseError(text, 1, f"operators nested at most {max_nesting} deep", f"{d} levels")
    return f
