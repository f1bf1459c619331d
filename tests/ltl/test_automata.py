"""DFA construction: the paper's counts, the transition tables of phi1 and phi2, language == holds."""
import itertools
import math
import random

import networkx as nx
import pytest
from hypothesis import given, settings, strategies as st

from labkit.errors import AutomatonError, NotCoSafeError
from labkit.paper import FIG3, FORMULAS, PHI1, PHI2, PHI2_OBJECTS, SIZES
from labkit.ltl import (
    DFA, Not, Prop, all_letters, all_words, conj, disj, from_edges, holds, minimize, neg,
    parse, random_formula, to_dfa,
)
from labkit.ltl.syntax import And, Or

SHORT = {"pmh": "meat@heat", "psp": "salad@pers", "pmp": "meat@pers", "pob": "book@book"}
OBJECTS = PHI2_OBJECTS

# The transition tables of phi1 and phi2, worked out by hand from the formulas (accepting last); Spot,
# MONA and a progression construction all give these automata (short names: pmh = meat@heat, ...)
TABLE1 = {(0, 0): "!pmh | !psp", (0, 1): "pmh & psp", (1, 1): "!pmp", (1, 2): "pmp", (2, 2): "true"}
TABLE2 = {
    (0, 0): "pmh | psp | !pob", (0, 1): "pob & !pmh & !psp",
    (1, 1): "!pob", (1, 2): "pob & !pmh", (1, 3): "pob & pmh",
    (2, 2): "!pmh & (!pob | !psp)", (2, 3): "pmh & (!pob | !psp)", (2, 4): "pob & psp & !pmh",
    (2, 5): "pob & psp & pmh",
    (3, 3): "!pob | !psp", (3, 5): "pob & psp",
    (4, 4): "!pmh & (!pmp | !psp)", (4, 5): "pmh & (!pmp | !psp)", (4, 6): "pmp & psp & !pmh",
    (4, 7): "pmh & pmp & psp",
    (5, 5): "!pmp | !psp", (5, 7): "pmp & psp", (6, 6): "!pmh", (6, 7): "pmh", (7, 7): "true",
}


def rename(f):
    """The tables' short names -> the paper's obj@label propositions."""
    if isinstance(f, Prop):
        return Prop(SHORT.get(f.name, f.name))
    if isinstance(f, Not):
        return neg(rename(f.arg))
    if isinstance(f, (And, Or)):
        return (conj if isinstance(f, And) else disj)(*(rename(a) for a in f.args))
    return f


def letter_set(guard, letters):
    return {a for a in letters if holds(guard, [a])}


def isomorphism(table, accepting, dfa):
    """Search a bijection table-state -> dfa-state that maps initial to initial and every
    edge to an edge with the same letters; None if there is none."""
    states = sorted({s for pair in table for s in pair})
    letters = all_letters(dfa.ap)
    guards = {pair: rename(parse(g)) for pair, g in table.items()}
    if len(states) != dfa.n_states or len(table) != dfa.n_edges:
        return None

    def extend(h, todo):
        if not todo:
            return h
        q = todo[0]
        for (src, dst), g in guards.items():
            if src != q:
                continue
            for a in letter_set(g, letters):
                target = dfa.step(h[q], a)
                if dst in h and h[dst] != target:
                    return None
                if dst not in h:
                    if target in h.values():
                        return None
                    h = {**h, dst: target}
                    todo = todo + [dst]
        return extend(h, todo[1:])

    h = extend({0: dfa.initial}, [0])
    if h is None or len(h) != len(states):
        return None
    if {h[s] for s in accepting} != set(dfa.accepting):
        return None
    for (src, dst), g in guards.items():
        if letter_set(g, letters) != letter_set(dfa.edges.get((h[src], h[dst]), parse("false")), letters):
            return None
    return h


@pytest.mark.parametrize("formula, exclusive, states, edges", [
    (*FORMULAS[name], *SIZES[name]) for name in FORMULAS] + [
    ("a U b", None, 3, 5), ("F a", None, 2, 3), ("true", None, 2, 2), ("false", None, 1, 1),
])
def test_state_and_edge_counts(formula, exclusive, states, edges):
    dfa = to_dfa(formula, exclusive=exclusive)
    assert (dfa.n_states, dfa.n_edges) == (states, edges)
    assert len(dfa.edges) == edges


@pytest.mark.parametrize("formula, table, accepting", [(PHI1, TABLE1, [2]), (PHI2, TABLE2, [7])])
def test_isomorphic_to_the_design_tables(formula, table, accepting):
    h = isomorphism(table, accepting, to_dfa(formula))
    assert h is not None and sorted(h.values()) == list(range(len(h)))


def test_isomorphism_search_can_fail():
    broken = dict(TABLE2)
    broken[(4, 6)], broken[(4, 7)] = "pmh & pmp & psp", "pmp & psp & !pmh"
    assert isomorphism(broken, [7], to_dfa(PHI2)) is None
    assert isomorphism(TABLE1, [2], to_dfa("F(meat@heat & salad@pers & F meat@pers)")) is None


def test_no_sink_in_the_paper_automata_and_one_accepting_state():
    for f in (PHI1, PHI2, FIG3):
        dfa = to_dfa(f)
        assert not any(dfa.is_sink(s) for s in range(dfa.n_states))
        assert len(dfa.accepting) == 1 and dfa.initial not in dfa.accepting


def check_language(formula, dfa, max_len=4, exclusive=()):
    for word in all_words(dfa.ap, max_len):
        if any(len(a & set(g)) > 1 for a in word for g in exclusive):
            continue
        assert dfa.accepts(word) == holds(formula, word), (str(formula), word)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(1, 9), st.sampled_from([("a", "b"), ("a", "b", "c")]))
def test_language_equals_finite_trace_semantics(rng, size, aps):
    f = random_formula(rng, aps=aps, size=size, cosafe=True)
    dfa = to_dfa(f)
    check_language(f, dfa, max_len=4)
    assert dfa.initial not in dfa.accepting


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32).map(random.Random), st.integers(1, 7))
def test_language_over_an_exclusive_alphabet(rng, size):
    f = random_formula(rng, aps=("a", "b", "c"), size=size, cosafe=True)
    groups = [["a", "b"]]
    dfa = to_dfa(f, exclusive=groups)
    check_language(f, dfa, max_len=3, exclusive=groups)
    assert dfa.n_states <= to_dfa(f).n_states


@pytest.mark.parametrize("formula", ["F(a & X F b)", "a U (b & X c)", "X X a | F(b & c)", "(a M b) & F c"])
def test_language_of_fixed_formulas_up_to_length_4(formula):
    check_language(parse(formula), to_dfa(formula), max_len=4)


def distinguishable(dfa):
    """Every pair of states told apart by some word (breadth-first over state pairs)."""
    letters = all_letters(dfa.ap)
    same = {(p, q) for p in range(dfa.n_states) for q in range(dfa.n_states)
            if (p in dfa.accepting) == (q in dfa.accepting)}
    changed = True
    while changed:   # greatest fixpoint of "agree now and after every letter"
        keep = {(p, q) for p, q in same
                if all((dfa.step(p, a), dfa.step(q, a)) in same for a in letters)}
        changed, same = keep != same, keep
    return all(p == q for p, q in same)


@pytest.mark.parametrize("formula, exclusive", [(PHI1, None), (PHI2, None), (FIG3, None),
                                                (PHI2, OBJECTS), ("a U (b U c)", None)])
def test_minimal(formula, exclusive):
    dfa = to_dfa(formula, exclusive=exclusive)
    if exclusive is None:
        assert distinguishable(dfa)
    again = minimize(dfa)
    assert (again.n_states, again.n_edges) == (dfa.n_states, dfa.n_edges)


def test_minimize_merges_equivalent_states():
    # two copies of "wait for a": states 0 and 1 are equivalent
    d = from_edges(["a"], 3, 0, [2], [(0, "!a", 1), (1, "!a", 0), (0, "a", 2), (1, "a", 2), (2, "true", 2)])
    m = minimize(d)
    assert (d.n_states, m.n_states) == (3, 2)
    for word in all_words(["a"], 4):
        assert d.accepts(word) == m.accepts(word)


@pytest.mark.parametrize("formula, exclusive", [(PHI1, None), (PHI2, None), (FIG3, None),
                                                (PHI2, OBJECTS), (FIG3, [["p0", "p1", "p2"]])])
def test_each_guard_denotes_exactly_the_letters_of_its_edge(formula, exclusive):
    dfa = to_dfa(formula, exclusive=exclusive)
    groups = [set(g) for g in exclusive or []]
    letters = [a for a in all_letters(dfa.ap) if all(len(a & g) <= 1 for g in groups)]
    for (src, dst), guard in dfa.edges.items():
        assert guard.aps <= set(dfa.ap)
        assert {a for a in letters if holds(guard, [a])} == {a for a in letters if dfa.step(src, a) == dst}


def test_guards_are_small():
    assert str(to_dfa("F(pmh & psp & X F pmp)").edges[(0, 0)]) == "!pmh | !psp"
    fig3 = to_dfa(FIG3, exclusive=[["p0", "p1", "p2"]])
    assert str(fig3.edges[(0, fig3.step(0, {"p1"}))]) == "p1"
    assert max(len(str(g)) for g in to_dfa(PHI2).edges.values()) <= 45


def test_step_ignores_unknown_names_and_accepts_any_iterable():
    dfa = to_dfa(PHI1)
    a = frozenset({"meat@heat", "salad@pers", "robot@home"})
    assert dfa.step(0, a) == dfa.step(0, ["meat@heat", "salad@pers"]) == dfa.step(0, iter(a)) == 1
    assert dfa.step(0, a) == 1          # cached
    assert dfa.step(1, "meat@pers") == 2
    assert dfa.run([a, {"meat@pers"}]) == [0, 1, 2] and dfa.accepts([a, {"meat@pers"}])
    assert not dfa.accepts([]) and not dfa.accepts([a])


def test_step_refuses_impossible_letters_of_an_exclusive_alphabet():
    dfa = to_dfa(PHI2, exclusive=OBJECTS)
    with pytest.raises(AutomatonError, match="meat@heat, meat@pers"):
        dfa.step(0, {"meat@heat", "meat@pers"})


def test_distance_to_accepting_and_sinks():
    dfa = to_dfa(FIG3)
    d = dfa.distance_to_accepting()
    assert d[dfa.initial] == 1 and sorted(d.values()).count(0) == 1
    assert to_dfa(FIG3, exclusive=[["p0", "p1", "p2"]]).distance_to_accepting()[0] == 3
    u = to_dfa("a U X b")
    sinks = [s for s in range(u.n_states) if u.is_sink(s)]
    assert len(sinks) == 1 and u.distance_to_accepting()[sinks[0]] == math.inf
    # brute force: the fewest letters from the initial state
    shortest = min(len(w) for w in all_words(u.ap, 3) if holds("a U X b", w))
    assert u.distance_to_accepting()[u.initial] == shortest


def test_views():
    dfa = to_dfa(PHI1)
    j = dfa.to_json()
    assert (j["ap"], j["states"], j["edges"], j["initial"], j["accepting"]) == (
        ["meat@heat", "meat@pers", "salad@pers"], 3, 5, 0, [2])
    assert {"src": 0, "dst": 1, "guard": "meat@heat & salad@pers"} in j["transitions"]
    g = dfa.to_networkx()
    assert isinstance(g, nx.DiGraph) and g.number_of_edges() == 5
    assert g.nodes[2]["accepting"] and g.edges[1, 2]["guard"] == parse("meat@pers")
    text = dfa.describe()
    assert "3 states, 5 edges" in text and "0 -> 1  [meat@heat & salad@pers]" in text


def test_refuses_formulas_outside_the_fragment():
    with pytest.raises(NotCoSafeError, match="G"):
        to_dfa("F a & G b")


def test_from_edges_checks_its_input():
    with pytest.raises(AutomatonError, match="not deterministic"):
        from_edges(["a"], 2, 0, [1], [(0, "true", 0), (0, "a", 1), (1, "true", 1)])
    with pytest.raises(AutomatonError, match="no edge for letter"):
        from_edges(["a"], 2, 0, [1], [(0, "a", 1), (1, "true", 1)])
    with pytest.raises(AutomatonError, match="not Boolean"):
        from_edges(["a"], 1, 0, [0], [(0, "F a", 0)])
    d = from_edges(["a"], 2, 0, [1], [(0, "a", 1), (1, "true", 1)], complete=True)
    assert d.n_states == 3 and d.is_sink(2)


def test_wide_guards_are_read_off_the_diagram():
    # 14 propositions in one state's transitions: beyond exact minimisation (> 12)
    f = "F(" + " & ".join(f"a{i}" for i in range(7)) + ") & F(" + " | ".join(f"b{i}" for i in range(7)) + ")"
    dfa = to_dfa(f)
    rng = random.Random(1)
    for (src, dst), guard in dfa.edges.items():
        for _ in range(200):
            a = frozenset(x for x in dfa.ap if rng.random() < 0.6)
            assert holds(guard, [a]) == (dfa.step(src, a) == dst)
    wide = to_dfa("F(" + " & ".join(f"a{i}" for i in range(20)) + ")")
    assert str(wide.edges[(0, 0)]).count("|") == 19       # !a0 | ... | !a19, not 20 cubes


# --------------------------------------------------------------------------- capacity
def possible(letter, exclusive, capacity) -> bool:
    return (all(len(letter & set(g)) <= 1 for g in exclusive)
            and all(len(letter & set(g)) <= k for g, k in capacity))


@st.composite
def capacity_cases(draw):
    """A random co-safe formula over a-e, capacity groups (some k >= 2) and an exclusive group."""
    rng = random.Random(draw(st.integers(0, 10**6)))
    aps = ["a", "b", "c", "d", "e"]
    formula = random_formula(rng, aps, size=rng.randint(2, 7), cosafe=True)
    capacity = []
    for _ in range(rng.randint(1, 2)):
        group = rng.sample(aps, rng.randint(2, 4))
        capacity.append((group, rng.randint(0, len(group) - 1)))
    exclusive = [rng.sample(aps, 2)] if rng.random() < 0.5 else []
    return formula, exclusive, capacity


@settings(max_examples=80, deadline=None)
@given(capacity_cases())
def test_capacity_prunes_exactly_the_impossible_letters_and_stays_minimal(case):
    """Over the letters both constraints allow: the language is the formula's (words up to 3
    letters), every state is reachable, no two states are equivalent (Moore refinement on
    the possible letters, written here), and the successors are those of possible letters."""
    formula, exclusive, capacity = case
    dfa = to_dfa(formula, exclusive=exclusive, capacity=capacity)
    letters = [a for a in all_letters(formula.aps) if possible(a, exclusive, capacity)]
    for n in range(4):
        for word in itertools.product(letters, repeat=n):
            assert dfa.accepts(word) == holds(formula, list(word)), (formula, word)
    succ = {s: tuple(sorted({dfa.step(s, a) for a in letters})) for s in range(dfa.n_states)}
    assert all(succ[s] == dfa.successors[s] for s in range(dfa.n_states))
    reach, stack = {dfa.initial}, [dfa.initial]
    while stack:
        for t in succ[stack.pop()]:
            if t not in reach:
                reach.add(t)
                stack.append(t)
    block = {s: int(s in dfa.accepting) for s in range(dfa.n_states)}
    while True:
        sig = {s: (block[s],) + tuple(block[dfa.step(s, a)] for a in letters) for s in block}
        ids: dict = {}
        new = {s: ids.setdefault(sig[s], len(ids)) for s in block}
        if len(ids) == len(set(block.values())):
            break
        block = new
    assert len(reach) == dfa.n_states == len(set(block.values()))
    for (src, dst), guard in dfa.edges.items():          # guards agree on every possible letter
        assert all(holds(guard, [a]) == (dfa.step(src, a) == dst) for a in letters)


def test_capacity_examples_and_errors():
    two = to_dfa("F(a@t & b@t & c@t)", capacity=[(["a@t", "b@t", "c@t"], 2)])
    assert two.n_states == 1 and two.is_sink(0)                  # three objects never fit
    one = to_dfa("F(a@t & b@t) | F c", capacity=[(["a@t", "b@t", "c"], 1)])
    assert one.exclusive == (frozenset({"a@t", "b@t", "c"}),) and one.capacity == ()
    loose = to_dfa("F(a@t & b@t)", capacity=[(["a@t", "b@t", "x@t"], 2)])   # does not bind
    assert loose.capacity == () and loose.n_states == 2
    d = to_dfa("F(a & X F(b & c))", capacity=[(["a", "b", "c", "d"], 2)])   # never all three at once
    assert d.capacity == ((frozenset("abc"), 2),) and d.n_states == to_dfa("F(a & X F(b & c))").n_states
    e = to_dfa("F(a & b & c) | F(d & X a)", capacity=[(["a", "b", "c"], 2)])
    assert e.capacity == ((frozenset("abc"), 2),) and "at most 2 of: a, b, c" in e.describe()
    assert e.to_json()["capacity"] == [{"names": ["a", "b", "c"], "at_most": 2}]
    with pytest.raises(AutomatonError, match="at most 2 of them"):
        e.step(0, {"a", "b", "c"})
    for bad in ([("ab", 1)], [(["a"], -1)], [(["a"], 1.5)], [("a",)]):
        with pytest.raises(AutomatonError, match="capacity"):
            to_dfa("F a", capacity=bad)


def test_from_edges_with_capacity_needs_no_edge_for_impossible_letters():
    # {a, b, c} cannot happen: the guards a and b may both hold there, and no edge covers !a&!b
    edges = [(0, "a & !b", 1), (0, "b & !a", 2), (0, "a & b & !c", 1), (0, "!a & !b", 0),
             (1, "true", 1), (2, "true", 2)]
    d = from_edges(["a", "b", "c"], 3, 0, [1], edges, capacity=[(["a", "b", "c"], 2)])
    assert d.capacity == ((frozenset("abc"), 2),)
    assert d.step(0, {"a", "b"}) == 1 and d.step(0, {"b", "c"}) == 2
    with pytest.raises(AutomatonError, match="no edge for letter"):
        from_edges(["a", "b", "c"], 3, 0, [1], edges)
