"""HOA v1 (the Hanoi Omega-Automata format) out and in, so automata travel to and from Spot.

A DFA is written as a deterministic, complete, state-based Büchi automaton with explicit
labels, one edge per (source, target) pair: for our co-safe automata the accepting state
loops on ``true``, so Büchi acceptance on infinite words and acceptance of a finite
prefix coincide (Spot's ``autfilt`` reads it). An exclusive alphabet is kept in a
tool-specific header ``labkit-exclusive:`` (a list of AP numbers per group, groups
separated by ``|``), capacities in ``labkit-capacity:`` (per group its k, then its AP
numbers), which other tools ignore.

:func:`from_hoa` reads what Spot prints (``ltl2tgba -D -B``, ``autfilt --sbacc``):
state-based acceptance ``Inf(0)`` (or ``t`` / ``f``), explicit labels, one initial
state. Letters without an edge go to a new rejecting sink (Spot drops that sink).

>>> from labkit.ltl import to_dfa
>>> text = to_hoa(to_dfa("F(a & X F b)"))
>>> print(text)
HOA: v1
name: "F(a & X F b)"
States: 3
Start: 0
AP: 2 "a" "b"
acc-name: Buchi
Acceptance: 1 Inf(0)
properties: trans-labels explicit-labels state-acc deterministic complete
--BODY--
State: 0
[!0] 0
[0] 1
State: 1
[!1] 1
[1] 2
State: 2 {0}
[t] 2
--END--
<BLANKLINE>
>>> from_hoa(text).n_edges
5
"""
from __future__ import annotations

import re

from labkit.errors import AutomatonError, LTLSyntaxError
from labkit.ltl.automata import from_edges
from labkit.ltl.syntax import FALSE, TRUE, And, Const, Formula, Not, Or, Prop, conj, disj, neg, parse

__all__ = ["to_hoa", "from_hoa"]


def _label(f: Formula, index: dict, need: int = 0) -> str:
    if isinstance(f, Const):
        return "t" if f.value else "f"
    if isinstance(f, Prop):
        return str(index[f.name])
    if isinstance(f, Not):
        return "!" + _label(f.arg, index, 3)
    if isinstance(f, And):
        s, level = " & ".join(_label(a, index, 2) for a in f.args), 2
    elif isinstance(f, Or):
        s, level = " | ".join(_label(a, index, 2) for a in f.args), 1
    else:
        raise AutomatonError(f"guard {f} is not a Boolean formula")
    return f"({s})" if level < need else s


def _quote(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_hoa(dfa) -> str:
    """The automaton as HOA v1 text (state-based Büchi, deterministic, complete)."""
    index = {name: i for i, name in enumerate(dfa.ap)}
    lines = ["HOA: v1"]
    if dfa.formula is not None:
        lines.append(f"name: {_quote(str(dfa.formula))}")
    lines += [f"States: {dfa.n_states}", f"Start: {dfa.initial}",
              f"AP: {len(dfa.ap)}" + "".join(" " + _quote(a) for a in dfa.ap),
              "acc-name: Buchi", "Acceptance: 1 Inf(0)",
              "properties: trans-labels explicit-labels state-acc deterministic complete"]
    if dfa.exclusive:
        lines.append("labkit-exclusive: " + " | ".join(
            " ".join(str(index[n]) for n in sorted(g)) for g in dfa.exclusive))
    if dfa.capacity:
        lines.append("labkit-capacity: " + " | ".join(
            " ".join(str(x) for x in (k, *sorted(index[n] for n in g))) for g, k in dfa.capacity))
    lines.append("--BODY--")
    edges = dfa.edges
    for s in range(dfa.n_states):
        lines.append(f"State: {s}" + (" {0}" if s in dfa.accepting else ""))
        for d in dfa.successors[s]:
            lines.append(f"[{_label(edges[(s, d)], index)}] {d}")
    lines.append("--END--")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- reading
_TOKEN = re.compile(r'''
    (?P<ws>\s+) | (?P<comment>/\*.*?\*/) | (?P<string>"(?:[^"\\]|\\.)*") |
    (?P<header>[A-Za-z_][A-Za-z0-9_-]*:) | (?P<body>--BODY--|--END--|--ABORT--) |
    (?P<int>[0-9]+) | (?P<ident>[A-Za-z_][A-Za-z0-9_-]*) | (?P<alias>@[A-Za-z0-9_-]+) |
    (?P<punct>[\[\]{}()!&|])
''', re.VERBOSE | re.DOTALL)


def _lex(text: str):
    pos, line = 0, 1
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise AutomatonError(f"HOA line {line}: unexpected character {text[pos]!r}")
        kind, value = m.lastgroup, m.group()
        if kind not in ("ws", "comment"):
            yield kind, value, line
        line += value.count("\n")
        pos = m.end()
    yield "eof", "", line


class _Reader:
    def __init__(self, text):
        self.toks = list(_lex(text))
        self.i = 0

    @property
    def tok(self):
        return self.toks[self.i]

    def take(self, kind=None, what=None):
        k, v, line = self.toks[self.i]
        if kind is not None and k != kind and v != kind:
            self.fail(f"expected {what or kind}, found {v or 'the end of the text'!r}")
        self.i += 1
        return v

    def fail(self, msg, line=None):
        raise AutomatonError(f"HOA line {line or self.tok[2]}: {msg}")

    def int(self, what):
        return int(self.take("int", what))

    def string(self):
        v = self.take("string", "a quoted string")
        return re.sub(r"\\(.)", r"\1", v[1:-1])

    def label(self, aps, aliases):
        return self._or(aps, aliases)

    def _or(self, aps, aliases):
        items = [self._and(aps, aliases)]
        while self.tok[1] == "|":
            self.take()
            items.append(self._and(aps, aliases))
        return disj(*items)

    def _and(self, aps, aliases):
        items = [self._atom(aps, aliases)]
        while self.tok[1] == "&":
            self.take()
            items.append(self._atom(aps, aliases))
        return conj(*items)

    def _atom(self, aps, aliases):
        kind, v, _ = self.tok
        if v == "!":
            self.take()
            return neg(self._atom(aps, aliases))
        if v == "(":
            self.take()
            f = self._or(aps, aliases)
            self.take(")", "')'")
            return f
        if kind == "int":
            i = int(self.take())
            if i >= len(aps):
                self.fail(f"AP number {i} is out of range (AP: {len(aps)})")
            return Prop(aps[i])
        if kind == "ident" and v in ("t", "f"):
            self.take()
            return TRUE if v == "t" else FALSE
        if kind == "alias":
            self.take()
            if v not in aliases:
                self.fail(f"unknown alias {v}")
            return aliases[v]
        self.fail(f"expected a label expression, found {v or 'the end of the text'!r}")


def from_hoa(text: str):
    """Read a deterministic, state-based HOA v1 automaton into a :class:`DFA`.

    Parameters
    ----------
    text : str
        HOA v1, e.g. the output of ``ltl2tgba -D -B 'F(a & XF b)'`` or of :func:`to_hoa`.

    Returns
    -------
    DFA
        Accepting states are those in acceptance set 0 (``Acceptance: 1 Inf(0)``), all
        states for ``Acceptance: 0 t``, none for ``0 f``. Missing letters go to a sink.

    Raises
    ------
    AutomatonError
        Naming the line and the problem: a missing header, an unsupported feature
        (transition-based acceptance, implicit labels, alternation), a bad label,
        nondeterminism.

    Examples
    --------
    >>> from_hoa("HOA: v1\\nStates: 1\\n--BODY--\\n--END--")
    Traceback (most recent call last):
    ...
    labkit.errors.AutomatonError: HOA line 3: missing 'Start:' header
    """
    if not isinstance(text, str):
        raise AutomatonError("HOA input must be text")
    r = _Reader(text)
    if r.tok[1] != "HOA:":
        r.fail("a HOA automaton starts with 'HOA: v1'")
    r.take()
    line = r.tok[2]
    version = r.take("ident", "a version such as v1")
    if version != "v1":
        r.fail(f"unsupported HOA version {version}", line)
    n_states, start, aps, aliases, acceptance, name = None, [], None, {}, None, None
    groups = {"labkit-exclusive:": [], "labkit-capacity:": []}
    while r.tok[0] == "header":
        _, h, line = r.tok
        r.take()
        if h == "States:":
            n_states = r.int("a number of states")
        elif h == "Start:":
            start.append(r.int("a state number"))
            if r.tok[1] == "&":
                r.fail("alternating automata (conjunctive Start) are not supported")
        elif h == "AP:":
            n = r.int("the number of APs")
            aps = [r.string() for _ in range(n)]
            if len(set(aps)) != n:
                r.fail("AP names must be distinct")
        elif h == "Alias:":
            alias = r.take("alias", "an alias name")
            if aps is None:
                r.fail("Alias: must come after AP:")
            aliases[alias] = r.label(aps, aliases)
        elif h == "Acceptance:":
            n_sets = r.int("the number of acceptance sets")
            cond = []
            while r.tok[0] in ("ident", "int", "punct") and r.tok[1] not in ("[",):
                cond.append(r.take())
            acceptance = (n_sets, "".join(cond))
            if acceptance not in ((1, "Inf(0)"), (0, "t"), (0, "f")):
                raise AutomatonError(f"HOA line {line}: unsupported acceptance "
                                     f"'{n_sets} {' '.join(cond)}'; use a state-based Büchi "
                                     f"automaton (Acceptance: 1 Inf(0), e.g. autfilt --sbacc)")
        elif h == "name:":
            name = r.string()
        elif h in groups:
            group = []
            while r.tok[0] == "int" or r.tok[1] == "|":
                v = r.take()
                if v == "|":
                    groups[h].append(group)
                    group = []
                else:
                    group.append(int(v))
            groups[h].append(group)
        else:   # other headers (acc-name, properties, tool, ...): skip their values
            while r.tok[0] not in ("header", "body", "eof"):
                r.take()
    line = r.tok[2]
    if n_states is None:
        raise AutomatonError(f"HOA line {line}: missing 'States:' header")
    if len(start) != 1:
        raise AutomatonError(f"HOA line {line}: " + ("missing 'Start:' header" if not start
                                                      else "more than one initial state"))
    if acceptance is None:
        raise AutomatonError(f"HOA line {line}: missing 'Acceptance:' header")
    aps = aps or []
    if r.tok[1] != "--BODY--":
        r.fail("expected --BODY--")
    r.take()
    edges, accepting, seen = [], set(), set()
    while r.tok[1] == "State:":
        r.take()
        state_label = None
        if r.tok[1] == "[":
            r.take()
            state_label = r.label(aps, aliases)
            r.take("]", "']'")
        s = r.int("a state number")
        if not 0 <= s < n_states:
            r.fail(f"state {s} is out of range (States: {n_states})")
        if s in seen:
            r.fail(f"state {s} is defined twice")
        seen.add(s)
        if r.tok[0] == "string":
            r.string()
        if r.tok[1] == "{":
            r.take()
            marks = []
            while r.tok[0] == "int":
                marks.append(r.int("a set number"))
            r.take("}", "'}'")
            if acceptance == (1, "Inf(0)") and 0 in marks:
                accepting.add(s)
        if acceptance == (0, "t"):
            accepting.add(s)
        while r.tok[1] == "[" or r.tok[0] == "int":
            if r.tok[1] != "[" and state_label is None:
                r.fail(f"state {s}: implicit labels are not supported; use explicit [guards]")
            guard = state_label
            if r.tok[1] == "[":
                if state_label is not None:
                    r.fail(f"state {s}: a state label and edge labels together")
                r.take()
                guard = r.label(aps, aliases)
                r.take("]", "']'")
            dline = r.tok[2]
            d = r.int("a target state")
            if r.tok[1] == "&":
                r.fail("alternating automata (universal edges) are not supported")
            if not 0 <= d < n_states:
                r.fail(f"edge {s} -> {d}: state {d} is out of range (States: {n_states})", dline)
            if r.tok[1] == "{":
                r.fail(f"edge {s} -> {d}: transition-based acceptance is not supported; "
                       f"convert with autfilt --sbacc")
            edges.append((s, guard, d))
    if r.tok[1] != "--END--":
        r.fail(f"expected 'State:' or --END--, found {r.tok[1] or 'the end of the text'!r}")
    exclusive = [[aps[i] for i in g if i < len(aps)] for g in groups["labkit-exclusive:"]]
    capacity = [([aps[i] for i in g[1:] if i < len(aps)], g[0]) for g in groups["labkit-capacity:"] if g]
    try:
        return from_edges(aps, n_states, start[0], accepting, edges,
                          exclusive=exclusive or None, complete=True,
                          formula=_parse_name(name), capacity=capacity or None)
    except AutomatonError as exc:
        raise AutomatonError(f"HOA automaton: {exc}") from None


def _parse_name(name):
    if name is None:
        return None

    try:
        return parse(name)
    except LTLSyntaxError:
        return None
