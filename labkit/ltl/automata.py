"""The minimal DFA of a co-safe formula (paper §3.2, "Deterministic Finite Automaton").

Construction, in three steps:

1. **Progression** (:mod:`labkit.ltl.progression`). A state is a pair (ψ, b): ψ the
   formula the rest of the word must satisfy, b whether the word read so far satisfies
   the formula. The initial state is (NNF(φ), False) — the empty word satisfies nothing.
2. **Symbolic letters.** The transitions of a state are found without listing the
   2^|AP| letters: ψ is unrolled once (``F a = a | X F a``, ...), then split on one
   proposition at a time (Shannon expansion, propositions in sorted order). Each
   branch that no longer depends on any proposition is a *letter class* leading to one
   successor. The splits form a reduced ordered decision diagram per state whose
   leaves are successor states (a multi-terminal BDD), canonical for the transition
   function; with an *exclusive* alphabet, setting a proposition true sets the other
   propositions of its group false, so impossible letters never appear. A *capacity*
   group (at most k of its propositions true, k ≥ 2: k objects fit at a label with k
   locations) is applied afterwards: every diagram is composed with the projection π
   that reads a letter as its largest prefix, in AP order, within the capacities
   (:func:`_project`). π is the identity on possible letters and maps every letter to a
   possible one, so the composed diagram depends only on what the state does with
   possible letters: canonical again, and the states reached only through impossible
   letters drop out.
3. **Minimisation** by Moore partition refinement on those diagrams (relabel leaves by
   block, compare canonical diagrams), then states renumbered breadth-first from the
   initial state.

Guards are computed last: the letters of each (source, target) pair are merged into one
small Boolean formula (Quine–McCluskey prime implicants, greedy cover, common literals
factored out), as Spot prints them. Letters that the exclusive alphabet forbids are
don't-cares, so ``p0 & !p1 & !p2`` becomes ``p0`` when p0, p1, p2 are exclusive.

State counts follow Spot's complete automata: every state of the complete minimal DFA
is counted, including a rejecting sink if the language needs one (e.g. ``a U b``: 3
states). The paper's φ1, φ2 and Figure 3 have no sink. ``is_sink`` tells which state it
is; Spot's default (incomplete) output has ``n_states - 1`` states in that case.

>>> dfa = to_dfa(parse("E(meat@heat & salad@pers & X E meat@pers)"))
>>> dfa.n_states, dfa.n_edges, dfa.initial, sorted(dfa.accepting)
(3, 5, 0, [2])
>>> for (src, dst), guard in dfa.edges.items():
...     print(src, dst, guard)
0 0 !meat@heat | !salad@pers
0 1 meat@heat & salad@pers
1 1 !meat@pers
1 2 meat@pers
2 2 true
>>> dfa.run([{"meat@heat", "salad@pers"}, {"meat@pers"}])
[0, 1, 2]
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from functools import cached_property

from labkit.errors import AutomatonError
from labkit.ltl.cosafe import check_cosafe, nnf
from labkit.ltl.guards import diagram_guard, minimal_guard
from labkit.ltl.progression import normal_form as _normal
from labkit.ltl.semantics import as_letter
from labkit.ltl.syntax import (
    FALSE, TRUE, And, Const, Equiv, Finally, Formula, Implies, Next, Not, Or, Prop,
    StrongRelease, Until, Xor, conj, disj, neg, parse,
)

__all__ = ["DFA", "to_dfa", "minimize", "from_edges", "MAX_STATES"]

MAX_STATES = 200_000   # progression states explored by to_dfa before it gives up


# --------------------------------------------------------------------------- decision diagrams
class _Store:
    """Hash-consed decision-diagram nodes ``(var, lo, hi)``; a leaf ``~s`` is state s.

    ``mates[v]`` are the variables set false whenever v is true (exclusive alphabet).
    A node is skipped when its hi branch equals its lo branch with v's mates set false:
    that keeps the diagram of every function on the possible letters unique.
    """

    def __init__(self, nodes=(), mates=None):
        self.nodes = list(nodes)
        self.unique = {n: i for i, n in enumerate(self.nodes)}
        self.mates = mates or {}
        self._zero = {}

    def mk(self, var: int, lo: int, hi: int) -> int:
        if lo == hi:
            return lo
        m = self.mates.get(var)
        if m and self.zero(lo, m) == hi:
            return lo
        key = (var, lo, hi)
        i = self.unique.get(key)
        if i is None:
            i = self.unique[key] = len(self.nodes)
            self.nodes.append(key)
        return i

    def zero(self, n: int, vars_: tuple) -> int:
        """The diagram ``n`` with the (sorted) variables ``vars_`` set false."""
        if n < 0 or self.nodes[n][0] > vars_[-1]:
            return n
        key = (n, vars_)
        r = self._zero.get(key)
        if r is None:
            var, lo, hi = self.nodes[n]
            if var in vars_:
                r = self.zero(lo, vars_)
            else:
                r = self.mk(var, self.zero(lo, vars_), self.zero(hi, vars_))
            self._zero[key] = r
        return r


def _leaves(nodes, root: int) -> list:
    """The states at the leaves of a diagram, in first-visit order (lo before hi)."""
    out, seen, stack = [], set(), [root]
    while stack:
        n = stack.pop()
        if n in seen:
            continue
        seen.add(n)
        if n < 0:
            out.append(~n)
        else:
            _, lo, hi = nodes[n]
            stack.append(hi)
            stack.append(lo)
    return out


def _paths(nodes, root: int, mask=0, value=0):
    """Yield ``(mask, value, state)``: each path is a cube over the tested variables."""
    if root < 0:
        yield mask, value, ~root
        return
    var, lo, hi = nodes[root]
    bit = 1 << var
    yield from _paths(nodes, lo, mask | bit, value)
    yield from _paths(nodes, hi, mask | bit, value | bit)


def _relabel(store: _Store, roots, label) -> list:
    """The diagrams of ``roots`` with every leaf s replaced by ``label[s]``."""
    memo = {}

    def go(n):
        if n < 0:
            return ~label[~n]
        r = memo.get(n)
        if r is None:
            var, lo, hi = store.nodes[n]
            r = memo[n] = store.mk(var, go(lo), go(hi))
        return r

    return [go(r) for r in roots]


def _compact(store: _Store, roots):
    """Keep only the nodes reachable from ``roots``; return ``(nodes, roots)``."""
    new, memo = _Store(), {}

    def go(n):
        if n < 0:
            return n
        r = memo.get(n)
        if r is None:
            var, lo, hi = store.nodes[n]
            r = memo[n] = new.mk(var, go(lo), go(hi))
        return r

    out = [go(r) for r in roots]
    return tuple(new.nodes), tuple(out)


# --------------------------------------------------------------------------- cofactors
class _Cofactors:
    """Shannon cofactors of Boolean combinations of literals and ``X`` terms.

    Only literals outside ``X`` are *present*; ``X ψ`` is an opaque obligation for the
    next letter. ``index`` maps proposition names to variable numbers (sorted AP order).
    """

    def __init__(self, index: dict, mates: dict):
        self.index, self.mates = index, mates
        self._present, self._cof = {}, {}

    def present(self, f: Formula) -> frozenset:
        r = self._present.get(f)
        if r is None:
            t = type(f)
            if t is Prop:
                r = frozenset((self.index[f.name],))
            elif t is Not:
                r = self.present(f.arg)
            elif t is And or t is Or:
                r = frozenset().union(*(self.present(a) for a in f.args))
            else:
                r = frozenset()
            self._present[f] = r
        return r

    def cofactor(self, f: Formula, var: int, val: bool) -> Formula:
        if var not in self.present(f):
            return f
        key = (f, var, val)
        r = self._cof.get(key)
        if r is None:
            t = type(f)
            if t is Prop:
                r = TRUE if val else FALSE
            elif t is Not:
                r = neg(self.cofactor(f.arg, var, val))
            elif t is And:
                r = conj(*(self.cofactor(a, var, val) for a in f.args))
            else:
                r = disj(*(self.cofactor(a, var, val) for a in f.args))
            self._cof[key] = r
        return r

    def split(self, f: Formula, var: int):
        """``(f[var:=0], f[var:=1])``; in the 1-branch the var's exclusive mates are 0."""
        hi = self.cofactor(f, var, True)
        for m in self.mates.get(var, ()):
            hi = self.cofactor(hi, m, False)
        return self.cofactor(f, var, False), hi


def _unroll(f: Formula) -> Formula:
    """Expose what the current letter must satisfy; the rest goes under ``X``."""
    t = type(f)
    if t is And:
        return conj(*(_unroll(a) for a in f.args))
    if t is Or:
        return disj(*(_unroll(a) for a in f.args))
    if t is Finally:
        return disj(_unroll(f.arg), Next(f))
    if t is Until:
        return disj(_unroll(f.right), conj(_unroll(f.left), Next(f)))
    if t is StrongRelease:
        return conj(_unroll(f.right), disj(_unroll(f.left), Next(f)))
    return f        # constants, literals and X terms


def _advance(f: Formula) -> Formula:
    """Discharge the ``X`` terms of a letter class: the successor formula."""
    t = type(f)
    if t is Next:
        return f.arg
    if t is And:
        return conj(*(_advance(a) for a in f.args))
    if t is Or:
        return disj(*(_advance(a) for a in f.args))
    return f


def _ends_here(f: Formula) -> bool:
    """Does a letter class satisfy the formula if the word ends with it (``X`` false)?"""
    t = type(f)
    if t is Const:
        return f.value
    if t is And:
        return all(_ends_here(a) for a in f.args)
    if t is Or:
        return any(_ends_here(a) for a in f.args)
    return False     # X terms (strong next)


# --------------------------------------------------------------------------- the automaton
@dataclass(frozen=True, eq=False)
class DFA:
    """A complete deterministic finite automaton over the letters ``2^ap`` (immutable).

    Attributes
    ----------
    ap : tuple of str
        The proposition names, sorted; letter names outside ``ap`` are ignored.
    n_states : int
        States are ``0 .. n_states - 1`` (a rejecting sink counts, see the module doc).
    initial : int
    accepting : frozenset of int
    exclusive : tuple of frozenset
        Groups of names of which at most one is true in a letter (empty: all letters).
    capacity : tuple of (frozenset, int)
        Groups of names of which at most k ≥ 2 are true in a letter (k objects at a label
        with k locations); only groups the automaton's propositions can exceed.
    formula : Formula or None
        The formula the automaton was built from, if any.
    nodes, roots : tuple
        The transition function as decision diagrams: ``roots[s]`` is state s's diagram,
        ``nodes[i] = (var, lo, hi)`` tests ``ap[var]``; a negative ``n`` is the leaf of
        state ``~n``. Build a DFA with :func:`to_dfa`, :func:`from_edges` or
        :func:`labkit.ltl.from_hoa` rather than by hand.
    """

    ap: tuple
    n_states: int
    initial: int
    accepting: frozenset
    nodes: tuple
    roots: tuple
    exclusive: tuple = ()
    formula: Formula | None = None
    capacity: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "_index", {name: i for i, name in enumerate(self.ap)})
        object.__setattr__(self, "_rows", tuple({} for _ in range(self.n_states)))
        object.__setattr__(self, "_group_masks", tuple(
            sum(1 << self._index[n] for n in g) for g in self.exclusive))
        object.__setattr__(self, "_capacity_masks", tuple(
            (sum(1 << self._index[n] for n in g), k) for g, k in self.capacity))

    def __repr__(self):
        return f"<DFA {self.n_states} states, {self.n_edges} edges, ap={list(self.ap)}>"

    # ---------------------------------------------------------------- letters and runs
    def letter_mask(self, letter) -> int:
        """The bitmask of a letter restricted to ``ap`` (bit i = ``ap[i]`` true)."""
        index, mask = self._index, 0
        for name in as_letter(letter):
            i = index.get(name)
            if i is not None:
                mask |= 1 << i
        return mask

    def step_mask(self, state: int, mask: int) -> int:
        """The successor of ``state`` on the letter with bitmask ``mask``."""
        for g in self._group_masks:
            if (mask & g) & ((mask & g) - 1):
                names = [n for i, n in enumerate(self.ap) if mask & g & (1 << i)]
                raise AutomatonError(f"letter has {', '.join(names)} all true, but they are "
                                     f"mutually exclusive in this automaton's alphabet")
        for g, k in self._capacity_masks:
            if bin(mask & g).count("1") > k:
                names = [n for i, n in enumerate(self.ap) if mask & g & (1 << i)]
                raise AutomatonError(f"letter has {', '.join(names)} all true, but at most {k} "
                                     f"of them can be in this automaton's alphabet")
        nodes, n = self.nodes, self.roots[state]
        while n >= 0:
            var, lo, hi = nodes[n]
            n = hi if mask >> var & 1 else lo
        return ~n

    def step(self, state: int, letter) -> int:
        """The successor of ``state`` on ``letter`` (an iterable of the true names).

        Results are cached per state and letter object, so repeated letters cost one
        dict lookup: pass hashable letters (frozensets) for speed.
        """
        row = self._rows[state]
        try:
            return row[letter]
        except (KeyError, TypeError):
            pass
        dst = self.step_mask(state, self.letter_mask(letter))
        try:
            row[letter] = dst
        except TypeError:
            pass
        return dst

    def run(self, word) -> list:
        """The states visited on ``word``, the initial state first."""
        states = [self.initial]
        for letter in word:
            states.append(self.step(states[-1], letter))
        return states

    def accepts(self, word) -> bool:
        """Is the state reached after ``word`` accepting?"""
        s = self.initial
        for letter in word:
            s = self.step(s, letter)
        return s in self.accepting

    # ---------------------------------------------------------------- graph structure
    @cached_property
    def successors(self) -> tuple:
        """``successors[s]``: the states reachable from s in one letter, in order."""
        return tuple(tuple(sorted(_leaves(self.nodes, r))) for r in self.roots)

    @cached_property
    def n_letter_classes(self) -> int:
        """The disjoint letter cubes of all states' decision diagrams: the work of the
        construction per state, compared with ``2^len(ap)`` letters listed one by one."""
        return sum(1 for r in self.roots for _ in _paths(self.nodes, r))

    @property
    def n_edges(self) -> int:
        """The number of (source, target) pairs with at least one letter (Spot's edges)."""
        return sum(len(s) for s in self.successors)

    @cached_property
    def edges(self) -> dict:
        """``{(src, dst): guard}``: one Boolean formula per pair, all its letters merged."""
        out = {}
        lits = [(Not(Prop(a)), Prop(a)) for a in self.ap]
        for src, root in enumerate(self.roots):
            cubes = {}
            for mask, value, dst in _paths(self.nodes, root):
                cubes.setdefault(dst, []).append((mask, value))
            for dst in sorted(cubes):
                guard = minimal_guard(cubes[dst], lits, self._group_masks, self._capacity_masks)
                out[(src, dst)] = guard if guard is not None else \
                    diagram_guard(self.nodes, root, dst, lits)
        return out

    def is_sink(self, state: int) -> bool:
        """A rejecting state that every letter leads back to."""
        return state not in self.accepting and self.successors[state] == (state,)

    def distance_to_accepting(self) -> dict:
        """``{state: fewest letters to reach an accepting state}``; ``math.inf`` if never.

        A lower bound on the number of abstraction steps still needed, hence an
        admissible A* heuristic on the product graph.
        """
        pred = {s: [] for s in range(self.n_states)}
        for s, succ in enumerate(self.successors):
            for d in succ:
                pred[d].append(s)
        dist = {s: math.inf for s in range(self.n_states)}
        queue = deque(sorted(self.accepting))
        for s in queue:
            dist[s] = 0
        while queue:
            s = queue.popleft()
            for p in pred[s]:
                if dist[p] == math.inf:
                    dist[p] = dist[s] + 1
                    queue.append(p)
        return dist

    # ---------------------------------------------------------------- views
    def to_json(self) -> dict:
        """Plain data: ``ap``, ``states``, ``edges``, ``initial``, ``accepting``, ``transitions``."""
        return {
            "formula": None if self.formula is None else str(self.formula),
            "ap": list(self.ap),
            "states": self.n_states,
            "edges": self.n_edges,
            "initial": self.initial,
            "accepting": sorted(self.accepting),
            "sinks": [s for s in range(self.n_states) if self.is_sink(s)],
            "exclusive": [sorted(g) for g in self.exclusive],
            "capacity": [{"names": sorted(g), "at_most": k} for g, k in self.capacity],
            "transitions": [{"src": s, "dst": d, "guard": str(g)} for (s, d), g in self.edges.items()],
        }

    def to_networkx(self):
        """A ``networkx.DiGraph``: nodes carry ``initial``, ``accepting``, ``sink``; edges
        carry ``guard`` (a Formula) and ``label`` (its text)."""
        import networkx as nx

        g = nx.DiGraph(ap=self.ap)
        for s in range(self.n_states):
            g.add_node(s, initial=s == self.initial, accepting=s in self.accepting,
                       sink=self.is_sink(s))
        for (s, d), guard in self.edges.items():
            g.add_edge(s, d, guard=guard, label=str(guard))
        return g

    def describe(self) -> str:
        """A human-readable summary: counts, initial/accepting states, every edge."""
        head = f"DFA of {self.formula}" if self.formula is not None else "DFA"
        lines = [f"{head}: {self.n_states} states, {self.n_edges} edges",
                 f"AP: {', '.join(self.ap) or '(none)'}"]
        if self.exclusive:
            lines.append("exclusive: " + "; ".join(", ".join(sorted(g)) for g in self.exclusive))
        for g, k in self.capacity:
            lines.append(f"at most {k} of: {', '.join(sorted(g))}")
        sinks = [s for s in range(self.n_states) if self.is_sink(s)]
        lines.append(f"initial: {self.initial}   accepting: {sorted(self.accepting)}"
                     + (f"   sink: {sinks}" if sinks else ""))
        for (s, d), guard in self.edges.items():
            lines.append(f"  {s} -> {d}  [{guard}]")
        return "\n".join(lines)


# --------------------------------------------------------------------------- construction
def _groups(exclusive, ap) -> tuple:
    if exclusive is None:
        return ()
    names = set(ap)
    out = set()
    for g in exclusive:
        if isinstance(g, str):
            raise AutomatonError(f"exclusive must be an iterable of groups of names, got the string {g!r}")
        g = frozenset(g) & names
        if len(g) > 1:
            out.add(g)
    return tuple(sorted(out, key=sorted))


def _capacities(capacity, ap) -> tuple:
    """``(exclusive, capacity)``: the binding groups ``(names, k)`` restricted to ``ap``, those
    with k = 1 as exclusive groups, the others (k ≥ 2, or 0) as sorted ``(frozenset, k)``."""
    if capacity is None:
        return (), ()
    names = set(ap)
    exclusive, groups = set(), set()
    for item in capacity:
        try:
            g, k = item
        except (TypeError, ValueError):
            raise AutomatonError(f"capacity must hold (names, k) pairs, got {item!r}") from None
        if isinstance(g, str) or isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise AutomatonError(f"capacity must hold (names, k) pairs with k >= 0, got {item!r}")
        g = frozenset(g) & names
        if len(g) > k:
            (exclusive if k == 1 else groups).add(g if k == 1 else (g, k))
    return tuple(exclusive), tuple(sorted(groups, key=lambda t: (sorted(t[0]), t[1])))


def _project(store: _Store, roots, groups, index) -> list:
    """Every diagram of ``roots`` composed with π, the capacity projection (module doc).

    π reads a letter's propositions in AP order and keeps a true one only while each of its
    groups ``(names, k)`` has kept fewer than k; it is the identity on possible letters.
    The result is built in ``store`` (exclusive mates included), so it is that store's
    canonical diagram of a function of the possible letters alone.
    """
    if not groups:
        return list(roots)
    member: dict = {}
    for j, (names, _) in enumerate(groups):
        for name in names:
            member.setdefault(index[name], []).append(j)
    order = sorted(member)
    left = [tuple(sum(1 for n in names if index[n] >= v) for names, _ in groups) for v in order]
    mates = {v: sum(1 << m for m in ms) for v, ms in store.mates.items()}
    memo: dict = {}

    def go(n, i, budget, forced):
        if n < 0:
            return n
        var, lo, hi = store.nodes[n]
        if i == len(order) or all(b >= c for b, c in zip(budget, left[i])):   # π keeps the rest
            vars_ = tuple(v for v in range(var, forced.bit_length()) if forced >> v & 1)
            return store.zero(n, vars_) if vars_ else n
        c = order[i]
        budget = tuple(min(b, m) for b, m in zip(budget, left[i]))
        forced &= ~((1 << min(var, c)) - 1)
        key = (n, i, budget, forced)
        r = memo.get(key)
        if r is not None:
            return r
        if var < c:                                   # a variable outside every capacity group
            if forced >> var & 1:
                r = go(lo, i, budget, forced)
            else:
                r = store.mk(var, go(lo, i, budget, forced), go(hi, i, budget, forced | mates.get(var, 0)))
        else:                                         # decide capacity variable c
            n0, n1 = (lo, hi) if var == c else (n, n)
            if forced >> c & 1 or any(budget[j] == 0 for j in member[c]):
                r = go(n0, i + 1, budget, forced)     # π drops it
            else:
                used = tuple(b - (j in member[c]) for j, b in enumerate(budget))
                r = store.mk(c, go(n0, i + 1, budget, forced), go(n1, i + 1, used, forced | mates.get(c, 0)))
        memo[key] = r
        return r

    return [go(r, 0, tuple(k for _, k in groups), 0) for r in roots]


def _mates(groups, index) -> dict:
    mates = {}
    for g in groups:
        for a in g:
            mates.setdefault(index[a], set()).update(index[b] for b in g if b != a)
    return {v: tuple(sorted(m)) for v, m in mates.items()}


def to_dfa(formula, exclusive=None, capacity=None) -> DFA:
    """The minimal complete DFA of a co-safe formula (paper §3.2).

    Parameters
    ----------
    formula : Formula or str
        A co-safe formula (a string is parsed first).
    exclusive : iterable of iterables of str, optional
        Groups of propositions of which at most one is true in any letter, e.g. per
        object its ``obj@label`` propositions (an object is in one place). The
        automaton is then built and minimised over the possible letters only.
    capacity : iterable of (iterable of str, int), optional
        Groups ``(names, k)`` of which at most k are true in any letter, e.g. per label
        its ``obj@label`` propositions and its number of locations (k objects fit at a
        label with k locations). Letters beyond a capacity are impossible too: the
        automaton is minimal over the letters both constraints allow.

    Returns
    -------
    DFA
        Accepts exactly the words that satisfy the formula (:func:`labkit.ltl.holds`);
        the initial state is 0 and never accepting (the empty word satisfies nothing).
        ``n_states`` counts every state of the complete minimal automaton, a rejecting
        sink included when the language needs one (``a U b``: 3 states, one a sink, as
        Spot's complete output ``ltl2tgba -D -C``); the paper's automata have none.

    Raises
    ------
    NotCoSafeError
        If the formula is outside the co-safe fragment.

    Examples
    --------
    >>> fig3 = "E p0 & E p1 & E p2"
    >>> d = to_dfa(fig3)
    >>> d.n_states, d.n_edges
    (8, 27)
    >>> d = to_dfa(fig3, exclusive=[["p0", "p1", "p2"]])
    >>> d.n_states, d.n_edges, d.edges[(0, d.step(0, {"p0"}))]
    (8, 20, parse('p0'))
    >>> to_dfa("a U b").describe().splitlines()[2]
    'initial: 0   accepting: [2]   sink: [1]'

    Two objects at a label with one location, three at a label with two:

    >>> to_dfa("F(a@s & b@s)", capacity=[(["a@s", "b@s"], 1)]).n_states      # a rejecting sink
    1
    >>> to_dfa("F(a@t & b@t & c@t) | F d", capacity=[(["a@t", "b@t", "c@t"], 2)]).edges[(0, 1)]
    parse('d')
    """
    if isinstance(formula, str):
        formula = parse(formula)
    phi = check_cosafe(formula)
    ap = tuple(sorted(formula.aps))
    index = {name: i for i, name in enumerate(ap)}
    single, capacity = _capacities(capacity, ap)
    groups = _groups(tuple(exclusive or ()) + single, ap)
    mates = _mates(groups, index)
    cof = _Cofactors(index, mates)
    store = _Store(mates=mates)
    ids: dict = {}
    keys: list = []
    roots: list = []
    built: dict = {}
    dnf_memo: dict = {}

    def state(key):
        s = ids.get(key)
        if s is None:
            if len(keys) >= MAX_STATES:
                raise AutomatonError(f"{formula}: more than {MAX_STATES} states before "
                                     f"minimisation; the formula is too large to translate")
            s = ids[key] = len(keys)
            keys.append(key)
        return s

    def build(f):
        r = built.get(f)
        if r is None:
            present = cof.present(f)
            if not present:
                r = ~state((_normal(_advance(f), dnf_memo), _ends_here(f)))
            else:
                var = min(present)
                lo, hi = cof.split(f, var)
                r = store.mk(var, build(lo), build(hi))
            built[f] = r
        return r

    state((_normal(phi, dnf_memo), False))
    unrolled: dict = {}
    while len(roots) < len(keys):
        psi = keys[len(roots)][0]
        u = unrolled.get(psi)
        if u is None:
            u = unrolled[psi] = _unroll(psi)
        roots.append(build(u))
    accepting = frozenset(s for s, (_, b) in enumerate(keys) if b)
    nodes, roots = _compact(store, _project(store, roots, capacity, index))
    raw = DFA(ap, len(keys), 0, accepting, nodes, roots, groups, formula, capacity)
    return minimize(raw)


def minimize(dfa: DFA) -> DFA:
    """The minimal DFA of the same language (Moore refinement on the letter diagrams).

    Unreachable states are dropped; states are renumbered breadth-first from the
    initial state, successors in order of their first letter.
    """
    # reachable states, breadth-first
    order, seen = [dfa.initial], {dfa.initial}
    for s in order:
        for d in _leaves(dfa.nodes, dfa.roots[s]):
            if d not in seen:
                seen.add(d)
                order.append(d)
    index = {name: i for i, name in enumerate(dfa.ap)}
    store = _Store(dfa.nodes, mates=_mates(dfa.exclusive, index))
    block = {s: int(s in dfa.accepting) for s in order}
    n_blocks = len(set(block.values()))
    while True:
        label = [0] * dfa.n_states
        for s in order:
            label[s] = block[s]
        sigs = _relabel(store, [dfa.roots[s] for s in order], label)
        keys: dict = {}
        new = {s: keys.setdefault((block[s], sig), len(keys)) for s, sig in zip(order, sigs)}
        block = new
        if len(keys) == n_blocks:
            break
        n_blocks = len(keys)
    # one representative per block, numbered breadth-first
    rep = {}
    for s in order:
        rep.setdefault(block[s], s)
    label = [0] * dfa.n_states
    for s in order:
        label[s] = block[s]
    number, queue = {block[dfa.initial]: 0}, [block[dfa.initial]]
    for b in queue:
        for d in _leaves(dfa.nodes, dfa.roots[rep[b]]):
            if label[d] not in number:
                number[label[d]] = len(number)
                queue.append(label[d])
    final = [0] * dfa.n_states
    for s in order:
        final[s] = number[block[s]]
    reps = sorted(rep.values(), key=lambda s: number[block[s]])
    roots = _relabel(store, [dfa.roots[s] for s in reps], final)
    nodes, roots = _compact(store, roots)
    accepting = frozenset(number[block[s]] for s in order if s in dfa.accepting)
    return DFA(dfa.ap, len(number), 0, accepting, nodes, roots, dfa.exclusive, dfa.formula, dfa.capacity)


def from_edges(ap, n_states: int, initial: int, accepting, edges, exclusive=None,
               formula=None, complete: bool = False, capacity=None) -> DFA:
    """A DFA from explicit edges ``(src, guard, dst)`` with Boolean guards over ``ap``.

    Parameters
    ----------
    ap : iterable of str
    n_states, initial : int
    accepting : iterable of int
    edges : iterable of (int, Formula or str, int)
        Guards may overlap only where they lead to the same state.
    exclusive : iterable of groups, optional
        As for :func:`to_dfa`; letters it forbids need no edge.
    complete : bool
        Send letters without an edge to a new rejecting sink instead of raising.
    capacity : iterable of (names, k), optional
        As for :func:`to_dfa`; letters beyond a capacity need no edge either.

    Raises
    ------
    AutomatonError
        On a guard that is not Boolean, an unknown state or proposition, two guards of
        one state that share a letter but lead to different states, or (unless
        ``complete``) a letter without an edge; the message names the state and letter.

    Examples
    --------
    >>> d = from_edges(["a"], 2, 0, [1], [(0, "!a", 0), (0, "a", 1), (1, "true", 1)])
    >>> d.accepts([set(), {"a"}]), d.n_edges
    (True, 3)
    """
    ap = tuple(sorted(set(ap)))
    index = {name: i for i, name in enumerate(ap)}
    single, capacity = _capacities(capacity, ap)
    groups = _groups(tuple(exclusive or ()) + single, ap)
    mates = _mates(groups, index)
    cof = _Cofactors(index, mates)
    limits = [({index[n] for n in g}, k) for g, k in capacity]
    out = [[] for _ in range(n_states)]
    if not 0 <= initial < n_states:
        raise AutomatonError(f"initial state {initial} is not among the {n_states} states")
    accepting = frozenset(accepting)
    for s in accepting:
        if not 0 <= s < n_states:
            raise AutomatonError(f"accepting state {s} is not among the {n_states} states")
    for src, guard, dst in edges:
        if isinstance(guard, str):
            guard = parse(guard)
        for s in (src, dst):
            if not (isinstance(s, int) and 0 <= s < n_states):
                raise AutomatonError(f"edge {src} -> {dst}: state {s} is not among the {n_states} states")
        for sub in guard.subformulas():
            if not isinstance(sub, (Const, Prop, Not, And, Or, Implies, Equiv, Xor)):
                raise AutomatonError(f"edge {src} -> {dst}: guard {guard} is not Boolean ({sub})")
        unknown = guard.aps - set(ap)
        if unknown:
            raise AutomatonError(f"edge {src} -> {dst}: guard {guard} uses {', '.join(sorted(unknown))}, not in AP")
        out[src].append((nnf(guard), dst))
    store = _Store(mates=mates)
    sink = [None]

    def build(src, items, path):
        items = tuple((g, d) for g, d in items if g != FALSE)
        present = frozenset().union(*(cof.present(g) for g, _ in items))
        if not present:
            targets = {d for _, d in items}
            if len(targets) > 1:
                raise AutomatonError(f"state {src} is not deterministic: letter {_show(path, ap)} "
                                     f"leads to states {sorted(targets)}")
            if not targets:
                if not complete:
                    raise AutomatonError(f"state {src} has no edge for letter {_show(path, ap)}")
                if sink[0] is None:
                    sink[0] = n_states
                return ~sink[0]
            return ~targets.pop()
        var = min(present)
        lo = tuple((cof.split(g, var)[0], d) for g, d in items)
        if any(var in g and sum(v in g for v, true in path if true) >= k for g, k in limits):
            return build(src, lo, path + ((var, False),))          # var cannot be true here
        hi = tuple((cof.split(g, var)[1], d) for g, d in items)
        return store.mk(var, build(src, lo, path + ((var, False),)),
                        build(src, hi, path + ((var, True),)))

    roots = [build(s, out[s], ()) for s in range(n_states)]
    n = n_states
    if sink[0] is not None:
        roots.append(~sink[0])
        n += 1
    nodes, roots = _compact(store, _project(store, roots, capacity, index))
    return DFA(ap, n, initial, accepting, nodes, roots, groups, formula, capacity)


def _show(path, ap) -> str:
    if not path:
        return "(any)"
    return "{" + ", ".join(("" if v else "!") + ap[i] for i, v in path) + "}"
