"""LTL formulas: immutable syntax trees, a parser for Spot's syntax, printers (paper §2.1).

A formula is a tree of small frozen dataclasses (:class:`Prop`, :class:`Not`,
:class:`And`, :class:`Until`, ...). Nodes are hashable, compare equal when they are
the same tree, and are totally ordered (so they can be sorted). :func:`parse` reads
Spot's syntax plus the paper's ``E`` (an alias of ``F``), the Unicode forms
``◇ □ ○ ¬ ∧ ∨ → ↔`` and manipulation propositions ``object@label``; ``str(f)``
prints it back so that ``parse(str(f)) == f`` for every tree.

Precedence, loosest first (as in Spot): ``-> <->`` (right-associative), ``xor``,
``|``, ``&``, ``U R W M`` (right-associative), then the prefix operators
``! X F G E``. As in Spot, a word that starts with the letters ``F G X E`` is read as
that chain of prefix operators when it is made only of them (``GF``, ``XE``) or when a
lowercase letter or ``_`` follows (``GFa`` is ``G F a``, ``Emeat@heat`` is
``E meat@heat``); a proposition with such a name must be quoted (``"Fa"``).

Every object name a scene file accepts (letters, digits, ``_`` and ``-``, not starting
with a digit or ``-``) can be written in a formula: bare, ``cup-1@heat`` (a ``-`` may
occur inside the object of ``object@label``, where it cannot be read as ``->``), or
quoted when it starts like a run of prefix operators, ``"Fork@heat"``. ``str(f)``
quotes exactly the names that need it.

>>> f = parse("E(meat@heat & salad@pers & X E meat@pers)")
>>> print(f)
F(meat@heat & salad@pers & X F meat@pers)
>>> sorted(f.aps)
['meat@heat', 'meat@pers', 'salad@pers']
>>> parse(str(f)) == f
True
>>> print(parse("◇ a ∧ □ ¬b → ○ c"))
F a & G !b -> X c
"""
from __future__ import annotations

import re
from dataclasses import dataclass, fields

from labkit.errors import LTLSyntaxError

__all__ = [
    "Formula", "Const", "Prop", "Not", "And", "Or", "Xor", "Implies", "Equiv",
    "Next", "Finally", "Globally", "Until", "Release", "WeakUntil", "StrongRelease",
    "TRUE", "FALSE", "parse", "to_latex", "to_spot", "conj", "disj", "neg",
]


_INTERN: dict = {}


class Formula:
    """Base class of every formula node (immutable, hashable, ordered).

    Nodes are hash-consed: building a tree equal to an existing one returns that same
    object, so equality is identity and hashing is constant time.
    """

    _RANK = 0
    _FIELDS: tuple = ()

    def _vals(self) -> tuple:
        return tuple(getattr(self, f) for f in self._FIELDS)

    def __hash__(self) -> int:
        return self._h

    def __eq__(self, other) -> bool:
        return self is other

    def __ne__(self, other) -> bool:
        return self is not other

    def __reduce__(self):
        return type(self), self._v

    def _key(self) -> tuple:
        k = self.__dict__.get("_k")
        if k is None:
            parts = []
            for v in self._vals():
                if isinstance(v, Formula):
                    parts.append(v._key())
                elif isinstance(v, tuple):
                    parts.append(tuple(c._key() for c in v))
                else:
                    parts.append(v)
            k = (self._RANK, tuple(parts))
            object.__setattr__(self, "_k", k)
        return k

    def __lt__(self, other):
        return self._key() < other._key()

    def __le__(self, other):
        return self._key() <= other._key()

    def __gt__(self, other):
        return self._key() > other._key()

    def __ge__(self, other):
        return self._key() >= other._key()

    @property
    def children(self) -> tuple:
        """The direct subformulas, left to right."""
        out = []
        for v in self._vals():
            if isinstance(v, Formula):
                out.append(v)
            elif isinstance(v, tuple):
                out.extend(v)
        return tuple(out)

    @property
    def aps(self) -> frozenset:
        """The names of the atomic propositions that occur in the formula."""
        a = self.__dict__.get("_aps")
        if a is None:
            a = frozenset().union(*(c.aps for c in self.children))
            object.__setattr__(self, "_aps", a)
        return a

    def subformulas(self):
        """Every subformula, the formula itself first (pre-order, repeats kept)."""
        yield self
        for c in self.children:
            yield from c.subformulas()

    def __str__(self) -> str:
        return _fmt(self, 0, quote=_quote_labkit)

    def __repr__(self) -> str:
        return f"parse({str(self)!r})"

    def _repr_latex_(self) -> str:
        return f"${to_latex(self)}$"


def _node(rank):
    def wrap(cls):
        cls = dataclass(frozen=True, eq=False, repr=False)(cls)
        cls._RANK = rank
        cls._FIELDS = tuple(f.name for f in fields(cls))
        init = cls.__init__

        def __new__(c, *args, **kwargs):
            obj = object.__new__(c)
            init(obj, *args, **kwargs)
            v = obj._vals()
            key = (c, v)
            found = _INTERN.get(key)
            if found is not None:
                return found
            object.__setattr__(obj, "_v", v)
            object.__setattr__(obj, "_h", hash((rank, v)))
            _INTERN[key] = obj
            return obj

        def __init__(self, *args, **kwargs):
            pass

        cls.__new__, cls.__init__ = __new__, __init__
        return cls
    return wrap


@_node(0)
class Const(Formula):
    """``true`` or ``false``."""
    value: bool

    def __post_init__(self):
        if not isinstance(self.value, bool):
            raise TypeError(f"Const needs True or False, not {self.value!r}")

    @property
    def aps(self):
        return frozenset()


@_node(1)
class Prop(Formula):
    """An atomic proposition, e.g. ``Prop("meat@heat")`` (object meat at label heat)."""
    name: str

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError("a proposition needs a non-empty name")

    @property
    def aps(self):
        return frozenset((self.name,))


class _Unary(Formula):
    def __post_init__(self):
        if not isinstance(self.arg, Formula):
            raise TypeError(f"{type(self).__name__} needs a formula, not {self.arg!r}")


class _Binary(Formula):
    def __post_init__(self):
        for side in (self.left, self.right):
            if not isinstance(side, Formula):
                raise TypeError(f"{type(self).__name__} needs formulas, not {side!r}")


@_node(2)
class Not(_Unary):
    """Negation ``!arg``."""
    arg: Formula


@_node(3)
class Next(_Unary):
    """Strong next ``X arg``: there is a next letter and ``arg`` holds from it."""
    arg: Formula


@_node(4)
class Finally(_Unary):
    """Eventually ``F arg`` (the paper's ``E``)."""
    arg: Formula


@_node(5)
class Globally(_Unary):
    """Always ``G arg`` (up to the end of a finite word)."""
    arg: Formula


class _NAry(Formula):
    def __post_init__(self):
        if not isinstance(self.args, tuple) or len(self.args) < 2:
            raise ValueError(f"{type(self).__name__} needs a tuple of at least two operands")
        if not all(isinstance(a, Formula) for a in self.args):
            raise TypeError(f"{type(self).__name__} operands must be formulas")


@_node(6)
class And(_NAry):
    """Conjunction of two or more operands (``args`` is a tuple)."""
    args: tuple


@_node(7)
class Or(_NAry):
    """Disjunction of two or more operands (``args`` is a tuple)."""
    args: tuple


@_node(8)
class Xor(_Binary):
    """Exclusive or ``left xor right``."""
    left: Formula
    right: Formula


@_node(9)
class Implies(_Binary):
    """Implication ``left -> right``."""
    left: Formula
    right: Formula


@_node(10)
class Equiv(_Binary):
    """Equivalence ``left <-> right``."""
    left: Formula
    right: Formula


@_node(11)
class Until(_Binary):
    """``left U right``: right holds at some position, left at every one before it."""
    left: Formula
    right: Formula


@_node(12)
class Release(_Binary):
    """``left R right``: right holds up to and including the first left (or to the end)."""
    left: Formula
    right: Formula


@_node(13)
class WeakUntil(_Binary):
    """``left W right``: ``left U right`` or ``G left``."""
    left: Formula
    right: Formula


@_node(14)
class StrongRelease(_Binary):
    """``left M right``: ``left R right`` and left does happen (``right U (left & right)``)."""
    left: Formula
    right: Formula


TRUE = Const(True)
FALSE = Const(False)


# --------------------------------------------------------------------------- smart constructors
def neg(f: Formula) -> Formula:
    """``!f`` with constants folded and double negations removed."""
    if isinstance(f, Const):
        return FALSE if f.value else TRUE
    if isinstance(f, Not):
        return f.arg
    return Not(f)


def _junction(cls, unit, zero, fs):
    items = set()
    for f in fs:
        if isinstance(f, cls):
            items.update(f.args)
        elif f == zero:
            return zero
        elif f != unit:
            items.add(f)
    for f in items:
        if isinstance(f, Not) and f.arg in items:
            return zero
    if not items:
        return unit
    if len(items) == 1:
        return next(iter(items))
    return cls(tuple(sorted(items)))


def conj(*fs: Formula) -> Formula:
    """``f1 & f2 & ...`` flattened, sorted, without duplicates; ``a & !a`` is ``false``.

    >>> print(conj(parse("b"), TRUE, parse("a & b")))
    a & b
    """
    return _junction(And, TRUE, FALSE, fs)


def disj(*fs: Formula) -> Formula:
    """``f1 | f2 | ...`` flattened, sorted, without duplicates; ``a | !a`` is ``true``."""
    return _junction(Or, FALSE, TRUE, fs)


# --------------------------------------------------------------------------- printing
_UNARY = {Not: "!", Next: "X", Finally: "F", Globally: "G"}
_BINARY = {Xor: "xor", Implies: "->", Equiv: "<->", Until: "U", Release: "R",
           WeakUntil: "W", StrongRelease: "M"}
_LEVEL = {Implies: 1, Equiv: 1, Xor: 2, Or: 3, And: 4, Until: 5, Release: 5,
          WeakUntil: 5, StrongRelease: 5}
_RIGHT_ASSOC = {Implies, Equiv, Until, Release, WeakUntil, StrongRelease}
_KEYWORDS = {"true", "false", "xor", "U", "R", "W", "M"}
_BARE = re.compile(r"[A-Za-z_](?:[A-Za-z0-9_]*|[A-Za-z0-9_\-]*@[A-Za-z0-9_]+)\Z")
_SPOT_BARE = re.compile(r"[a-zA-Z_][a-zA-Z0-9_]*\Z")
_PREFIX_RUN = re.compile(r"[FGXE]+\Z")
_PREFIXED = re.compile(r"([FGXE]+)([a-z_].*)\Z", re.S)   # GFa is G F a, as in Spot


def _escape(name: str) -> str:
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _quote_labkit(name: str) -> str:
    if (_BARE.match(name) and name not in _KEYWORDS and not _PREFIX_RUN.match(name)
            and not _PREFIXED.match(name)):
        return name
    return _escape(name)


def _quote_spot(name: str) -> str:
    if (_SPOT_BARE.match(name) and name not in _KEYWORDS and not _PREFIX_RUN.match(name)
            and not _PREFIXED.match(name)):
        return name
    return _escape(name)


def _fmt(f: Formula, need: int, quote) -> str:
    """Print ``f``; wrap it in parentheses when its level is below ``need``."""
    if isinstance(f, Const):
        return "true" if f.value else "false"
    if isinstance(f, Prop):
        return quote(f.name)
    if type(f) in _UNARY:
        inner = _fmt(f.arg, 6, quote)
        op = _UNARY[type(f)]
        sep = "" if op == "!" or inner.startswith("(") else " "
        s, level = op + sep + inner, 6
    elif isinstance(f, (And, Or)):
        level = _LEVEL[type(f)]
        s = (" & " if isinstance(f, And) else " | ").join(_fmt(a, level + 1, quote) for a in f.args)
    else:
        level = _LEVEL[type(f)]
        if type(f) in _RIGHT_ASSOC:
            left, right = _fmt(f.left, level + 1, quote), _fmt(f.right, level, quote)
        else:
            left, right = _fmt(f.left, level, quote), _fmt(f.right, level + 1, quote)
        s = f"{left} {_BINARY[type(f)]} {right}"
    return f"({s})" if level < need else s


def to_spot(f: Formula) -> str:
    """The formula in Spot's own syntax: like ``str(f)``, with ``obj@label`` names quoted.

    >>> to_spot(parse("F meat@heat & p"))
    'F "meat@heat" & p'
    """
    return _fmt(f, 0, quote=_quote_spot)


_LATEX_UNARY = {Not: r"\neg ", Next: r"\mathcal{X} ", Finally: r"\mathcal{E} ", Globally: r"\mathcal{G} "}
_LATEX_BINARY = {Xor: r"\oplus", Implies: r"\rightarrow", Equiv: r"\leftrightarrow",
                 Until: r"\,\mathcal{U}\,", Release: r"\,\mathcal{R}\,",
                 WeakUntil: r"\,\mathcal{W}\,", StrongRelease: r"\,\mathcal{M}\,"}


def _tex_escape(w: str) -> str:
    w = w.replace("\\", "\x00")
    w = re.sub(r"([_{}$#%&])", r"\\\1", w).replace("\x00", r"\backslash{}")
    return w.replace("^", r"\^{}").replace("~", r"\~{}")


def _latex_name(name: str) -> str:
    if "@" in name:
        obj, label = name.split("@", 1)
        return rf"(\mathrm{{{_tex_escape(obj)}}}, \mathrm{{{_tex_escape(label)}}})"
    m = re.fullmatch(r"([A-Za-z])_?([0-9]+)", name)
    if m:
        return f"{m.group(1)}_{{{m.group(2)}}}"
    return name if len(name) == 1 and name.isalpha() else rf"\mathit{{{_tex_escape(name)}}}"


def to_latex(f: Formula) -> str:
    r"""LaTeX for a formula, in the paper's notation (``F`` is written :math:`\mathcal{E}`).

    ``obj@label`` becomes the pair :math:`(o, l)` of the paper (§3.2).

    >>> to_latex(parse("E(p0 & X E p1)"))
    '\\mathcal{E} (p_{0} \\wedge \\mathcal{X} \\mathcal{E} p_{1})'
    >>> to_latex(parse("meat@heat U !b"))
    '(\\mathrm{meat}, \\mathrm{heat}) \\,\\mathcal{U}\\, \\neg b'
    """
    return _latex(f, 0)


def _latex(f: Formula, need: int) -> str:
    if isinstance(f, Const):
        return r"\top" if f.value else r"\bot"
    if isinstance(f, Prop):
        return _latex_name(f.name)
    if type(f) in _UNARY:
        s, level = _LATEX_UNARY[type(f)] + _latex(f.arg, 6), 6
    elif isinstance(f, (And, Or)):
        level = _LEVEL[type(f)]
        s = (r" \wedge " if isinstance(f, And) else r" \vee ").join(_latex(a, level + 1) for a in f.args)
    else:
        level = _LEVEL[type(f)]
        r = type(f) in _RIGHT_ASSOC
        s = f"{_latex(f.left, level + r)} {_LATEX_BINARY[type(f)]} {_latex(f.right, level + (not r))}"
    return f"({s})" if level < need else s


# --------------------------------------------------------------------------- parsing
_SYMBOLS = [  # longest first
    ("<-->", "<->"), ("<=>", "<->"), ("<->", "<->"), ("-->", "->"), ("->", "->"), ("=>", "->"),
    ("&&", "&"), ("||", "|"), ("/\\", "&"), ("\\/", "|"), ("[]", "G"), ("<>", "F"), ("()", "X"),
    ("&", "&"), ("|", "|"), ("!", "!"), ("~", "!"), ("^", "xor"), ("(", "("), (")", ")"),
    ("¬", "!"), ("∧", "&"), ("∨", "|"), ("→", "->"), ("↔", "<->"), ("⊕", "xor"),
    ("◇", "F"), ("□", "G"), ("○", "X"), ("⊤", "true"), ("⊥", "false"),
]
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_OBJECT = re.compile(r"[A-Za-z_][A-Za-z0-9_\-]*(?=@)")     # cup-1 in cup-1@heat
_LABEL = re.compile(r"[A-Za-z0-9_]+")
_WORD_OPS = {"true": "true", "false": "false", "xor": "xor", "U": "U", "R": "R", "W": "W",
             "M": "M", "1": "true", "0": "false"}


def _tokens(text: str):
    """Yield ``(kind, value, pos)``; kind is an operator, ``"ap"`` or ``"end"``."""
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c.isspace():
            i += 1
            continue
        for sym, kind in _SYMBOLS:
            if text.startswith(sym, i):
                yield kind, sym, i
                i += len(sym)
                break
        else:
            if c == '"':
                j, name = i + 1, []
                while j < n and text[j] != '"':
                    if text[j] == "\\" and j + 1 < n:
                        j += 1
                    name.append(text[j])
                    j += 1
                if j >= n:
                    raise LTLSyntaxError("unterminated quoted proposition", text, i)
                if not name:
                    raise LTLSyntaxError("empty proposition name", text, i)
                yield "ap", "".join(name), i
                i = j + 1
            elif c in "01" and not (i + 1 < n and (text[i + 1].isalnum() or text[i + 1] == "_")):
                yield _WORD_OPS[c], c, i
                i += 1
            elif (m := _WORD.match(text, i)) is not None:
                word, end = m.group(), m.end()
                if (obj := _OBJECT.match(text, i)) is not None:
                    end = obj.end()
                if end < n and text[end] == "@":
                    lab = _LABEL.match(text, end + 1)
                    if lab is None:
                        raise LTLSyntaxError("expected a location label after '@'", text, end + 1)
                    word, end = text[i:lab.end()], lab.end()
                split = _PREFIXED.match(word)
                if split:          # GFa -> G F a; Emeat@heat -> E meat@heat
                    for k, op in enumerate(split.group(1)):
                        yield ("F" if op == "E" else op), op, i + k
                    yield "ap", split.group(2), i + len(split.group(1))
                    i = end
                    continue
                if "@" in word:
                    yield "ap", word, i
                    i = end
                    continue
                if word in _WORD_OPS:
                    yield _WORD_OPS[word], word, i
                elif _PREFIX_RUN.match(word):
                    for k, op in enumerate(word):
                        yield ("F" if op == "E" else op), op, i + k
                else:
                    yield "ap", word, i
                i = end
            else:
                raise LTLSyntaxError(f"unexpected character {c!r}", text, i)
    yield "end", "", n


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.toks = list(_tokens(text))
        self.i = 0

    @property
    def tok(self):
        return self.toks[self.i]

    def take(self):
        t = self.toks[self.i]
        self.i += 1
        return t

    def fail(self, what: str):
        kind, value, pos = self.tok
        found = "the end of the formula" if kind == "end" else repr(value)
        raise LTLSyntaxError(f"expected {what}, found {found}", self.text, pos)

    def formula(self) -> Formula:
        if self.tok[0] == "end":
            self.fail("a formula")
        f = self.implication()
        if self.tok[0] != "end":
            self.fail("an operator or the end of the formula")
        return f

    def implication(self) -> Formula:
        left = self.xor()
        kind = self.tok[0]
        if kind in ("->", "<->"):
            self.take()
            right = self.implication()
            return Implies(left, right) if kind == "->" else Equiv(left, right)
        return left

    def xor(self) -> Formula:
        left = self.disjunction()
        while self.tok[0] == "xor":
            self.take()
            left = Xor(left, self.disjunction())
        return left

    def disjunction(self) -> Formula:
        items = [self.conjunction()]
        while self.tok[0] == "|":
            self.take()
            items.append(self.conjunction())
        return items[0] if len(items) == 1 else Or(tuple(items))

    def conjunction(self) -> Formula:
        items = [self.binary()]
        while self.tok[0] == "&":
            self.take()
            items.append(self.binary())
        return items[0] if len(items) == 1 else And(tuple(items))

    def binary(self) -> Formula:
        left = self.unary()
        kind = self.tok[0]
        cls = {"U": Until, "R": Release, "W": WeakUntil, "M": StrongRelease}.get(kind)
        if cls is None:
            return left
        self.take()
        return cls(left, self.binary())

    def unary(self) -> Formula:
        kind = self.tok[0]
        cls = {"!": Not, "X": Next, "F": Finally, "G": Globally}.get(kind)
        if cls is not None:
            self.take()
            return cls(self.unary())
        return self.primary()

    def primary(self) -> Formula:
        kind, value, pos = self.tok
        if kind == "ap":
            self.take()
            return Prop(value)
        if kind in ("true", "false"):
            self.take()
            return TRUE if kind == "true" else FALSE
        if kind == "(":
            self.take()
            f = self.implication()
            if self.tok[0] != ")":
                self.fail(f"')' to close the '(' at position {pos}")
            self.take()
            return f
        self.fail("a proposition, a constant, a prefix operator or '('")


def parse(text: str) -> Formula:
    """Parse an LTL formula written in Spot's syntax (paper §2.1, eq. 1).

    Parameters
    ----------
    text : str
        e.g. ``"E(meat@heat & salad@pers & X E meat@pers)"``.

    Returns
    -------
    Formula

    Raises
    ------
    LTLSyntaxError
        For any malformed input, with the 0-based position and a caret line.

    Examples
    --------
    >>> parse("a U b U c") == parse("a U (b U c)")
    True
    >>> parse("a & b | c")
    parse('a & b | c')
    >>> parse("a & (b")
    Traceback (most recent call last):
    ...
    labkit.errors.LTLSyntaxError: expected ')' to close the '(' at position 4, found the end of the formula at position 6
      a & (b
            ^
    """
    if not isinstance(text, str):
        raise LTLSyntaxError(f"a formula must be a string, not {type(text).__name__}")
    try:
        return _Parser(text).formula()
    except RecursionError:
        raise LTLSyntaxError("formula nested too deeply", text, 0) from None
