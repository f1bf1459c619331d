"""Hidden checks of notebook 02 (the DFA of a co-safe formula, paper §3.2): progression
through one letter (by meaning on nonempty words), the explicit DFA explored by
progression (exact language equivalence with :func:`labkit.ltl.to_dfa`, by a product
search), and minimisation (the minimal state count of :func:`labkit.ltl.minimize`, the
same language, breadth-first numbering)."""
from collections import deque

from labkit.grading.checks import case, describe, each, exercise, same_formula
from labkit.ltl import (FALSE, TRUE, And, Finally, Next, Not, Or, Prop, Until, all_letters, from_edges, holds,
                        minimize, parse, progress, to_dfa)
from labkit.paper import FIG3, PHI2

NOTEBOOK = "02_dfa_construction.ipynb"
PAPER = ["E(pmh & psp & X E pmp)", FIG3, "a U b", "X true", "X X a", "F a & !b U c"]
TASK2 = PHI2


def _word(word) -> str:
    return "[" + ", ".join("{" + ", ".join(sorted(a)) + "}" for a in word) + "]"


def cosafe_formula(rng, aps, size, p_true=0.03):
    """A random formula of the exercise's co-safe operators (negation on propositions only);
    a leaf is ``true`` with probability ``p_true`` (``X true`` tells a strong next from a weak one)."""
    if size <= 0:
        r = rng.random()
        if r < p_true + 0.03:
            return TRUE if r < p_true else FALSE
        p = Prop(aps[int(rng.integers(len(aps)))])
        return Not(p) if r < p_true + 0.32 else p
    kind = int(rng.integers(6))
    if kind < 2:
        return (Next, Finally)[kind](cosafe_formula(rng, aps, size - 1, p_true))
    k = int(rng.integers(size))
    left, right = cosafe_formula(rng, aps, k, p_true), cosafe_formula(rng, aps, size - 1 - k, p_true)
    if kind < 4:
        return (And, Or)[kind - 2]((left, right))
    return Until(left, right)


# --------------------------------------------------------------------------- progression
@exercise("02-progression", points=3, reference={"progress_one": "labkit.ltl.progression:progress"},
          forbid=["labkit.ltl.progression:progress_word", "labkit.ltl.progression:_prog"])
def progression(rng):
    f, cmp = "progress_one", same_formula(max_len=3, nonempty=True, max_words=5000)
    named = [(parse("X a"), frozenset()), (parse("a U b"), frozenset({"b"})), (parse("a U b"), frozenset({"a"})),
             (parse("a U b"), frozenset()), (parse("true"), frozenset({"a"})), (parse("F(a | false)"), frozenset()),
             (parse("E(pmh & psp & X E pmp)"), frozenset({"pmh", "psp"})), (parse("!a & F b"), frozenset({"a"})),
             (parse("F(a & X F b)"), frozenset({"a"})), (parse("F a & X b"), frozenset())]
    yield each("the notebook's formulas and letters", f, named, compare=cmp)
    aps = ("a", "b", "c")
    inputs = []
    for _ in range(120):
        g = cosafe_formula(rng, aps, int(rng.integers(1, 6)))
        inputs.append((g, frozenset(a for a in aps if rng.random() < 0.5)))
    yield each("120 random co-safe formulas and letters", f, inputs, compare=cmp, weight=2)


# --------------------------------------------------------------------------- explicit DFAs
def _explicit_problems(d) -> str | None:
    if not isinstance(d, dict):
        return f"returned {describe(d)}, not a dict"
    missing = [k for k in ("letters", "states", "initial", "accepting", "delta") if k not in d]
    if missing:
        return f"returned a dict without {', '.join(repr(k) for k in missing)}"
    if not isinstance(d["states"], int) or not isinstance(d["delta"], dict):
        return "returned 'states' that is not an int or 'delta' that is not a dict"
    letters = [frozenset(a) for a in d["letters"]]
    for s in range(d["states"]):
        for a in letters:
            t = d["delta"].get((s, a))
            if not isinstance(t, int) or not 0 <= t < d["states"]:
                return f"'delta' has no valid next state for (state {s}, letter {set(a) or '{}'})"
    if d["initial"] != 0:
        return f"returned initial state {d['initial']!r}, not 0"
    return None


def _equivalent(d, accepts_other, step_other, other_initial, letters) -> str | None:
    """Breadth-first over pairs of states: the first word on which they disagree."""
    start = (d["initial"], other_initial)
    seen, queue = {start: ()}, deque([start])
    accepting = set(d["accepting"])
    while queue:
        s, z = queue.popleft()
        if (s in accepting) != accepts_other(z):
            word = seen[(s, z)]
            return (f"returned an automaton that {'accepts' if s in accepting else 'rejects'} the word "
                    f"{_word(word)}, which is wrong")
        for a in letters:
            nxt = (d["delta"][(s, a)], step_other(z, a))
            if nxt not in seen:
                seen[nxt] = seen[(s, z)] + (a,)
                queue.append(nxt)
    return None


def same_language_as(got, formula):
    problem = _explicit_problems(got)
    if problem:
        return problem
    letters = all_letters(formula.aps)
    if sorted(map(sorted, (frozenset(a) for a in got["letters"]))) != sorted(map(sorted, letters)) \
            or len(got["letters"]) != len(letters):
        return "returned 'letters' that are not every letter over the formula's propositions"
    ref = to_dfa(formula)
    return _equivalent(got, lambda z: z in ref.accepting, ref.step, ref.initial, letters)


@exercise("02-build", points=3, reference={"build_dfa": "labkit.ltl.automata:to_dfa"},
          forbid=["labkit.ltl.automata:minimize", "labkit.ltl.automata:from_edges"])
def build(rng):
    named = [parse(text) for text in PAPER + ["F(a & X true)", "X(a | X true)"]] + [parse(TASK2)]
    yield each("the paper's formulas, Task 2 (4 propositions) and X true", "build_dfa", [(g,) for g in named],
               expect=named, compare=same_language_as)
    randoms = [cosafe_formula(rng, ("a", "b", "c"), int(rng.integers(2, 7)), p_true=0.15) for _ in range(40)]
    yield each("40 random co-safe formulas", "build_dfa", [(g,) for g in randoms], expect=randoms,
               compare=same_language_as, weight=2)


# --------------------------------------------------------------------------- minimisation
def explore(formula):
    """The explicit (not minimal) DFA of the notebook's exploration by progression."""
    letters = all_letters(formula.aps)
    start = (formula, False)
    ids, todo, delta = {start: 0}, [start], {}
    while todo:
        state = todo.pop()
        for a in letters:
            nxt = (progress(state[0], a), holds(state[0], [a]))
            if nxt not in ids:
                ids[nxt] = len(ids)
                todo.append(nxt)
            delta[(ids[state], a)] = ids[nxt]
    return {"letters": letters, "states": len(ids), "initial": 0,
            "accepting": sorted(i for (psi, ok), i in ids.items() if ok), "delta": delta}


def doubled(formula):
    """Two copies of the minimal DFA that swap at every letter (every state has a twin)."""
    ref = to_dfa(formula)
    k, letters = ref.n_states, all_letters(ref.ap)
    delta = {(s + c * k, a): ref.step(s, a) + (1 - c) * k for s in range(k) for c in (0, 1) for a in letters}
    return {"letters": letters, "states": 2 * k, "initial": 0,
            "accepting": sorted(s + c * k for s in ref.accepting for c in (0, 1)), "delta": delta}


def random_dfa(rng, n, aps):
    letters = all_letters(aps)
    delta = {(s, a): int(rng.integers(n)) for s in range(n) for a in letters}
    accepting = sorted(int(s) for s in range(n) if rng.random() < 0.4)
    return {"letters": letters, "states": n, "initial": 0, "accepting": accepting, "delta": delta}


def minimal_states(d) -> int:
    """The state count of labkit's minimal DFA of an explicit DFA."""
    ap = sorted(set().union(*d["letters"])) if d["letters"] else []
    edges = [(s, " & ".join(p if p in a else f"!{p}" for p in ap) or "true", t) for (s, a), t in d["delta"].items()]
    return minimize(from_edges(ap, d["states"], d["initial"], d["accepting"], edges)).n_states


def minimal_of(got, problem):
    d, n_min = problem
    bad = _explicit_problems(got)
    if bad:
        return bad
    if got["states"] != n_min:
        return f"returned {got['states']} states, which is not the minimal number"
    letters = [frozenset(a) for a in d["letters"]]
    order, seen = [0], {0}
    for s in order:
        for a in letters:
            t = got["delta"][(s, a)]
            if t not in seen:
                seen.add(t)
                order.append(t)
    if order != list(range(got["states"])):
        return f"returned states numbered {order[:8]} in breadth-first order, not 0, 1, 2, ..."
    if list(got["accepting"]) != sorted(set(got["accepting"])):
        return "returned 'accepting' that is not a sorted list without repeats"
    return _equivalent(got, lambda z: z in set(d["accepting"]), lambda z, a: d["delta"][(z, a)], d["initial"], letters)


@exercise("02-minimise", points=3, reference={"minimise": "labkit.ltl.automata:minimize"},
          forbid=["labkit.ltl.automata:to_dfa", "labkit.ltl.automata:from_edges"])
def minimisation(rng):
    L = all_letters(["a"])
    two = {"letters": L, "states": 3, "initial": 0, "accepting": [2],
           "delta": {(0, L[0]): 1, (1, L[0]): 0, (0, L[1]): 2, (1, L[1]): 2, (2, L[0]): 2, (2, L[1]): 2}}
    stray = dict(two, states=4, delta={**two["delta"], (3, L[0]): 0, (3, L[1]): 3})  # state 3 unreachable
    named = [two, stray] + [make(parse(text)) for text in PAPER[:4] for make in (explore, doubled)]
    yield each("two copies of 'wait for a' (and an unreachable state); the paper's DFAs explored by progression "
               "and doubled", "minimise",
               [(d,) for d in named], expect=[(d, minimal_states(d)) for d in named], compare=minimal_of)
    randoms = [random_dfa(rng, int(rng.integers(4, 13)), ("a", "b")[: 1 + i % 2]) for i in range(24)]
    yield each("24 random DFAs with unreachable and equivalent states", "minimise", [(d,) for d in randoms],
               expect=[(d, minimal_states(d)) for d in randoms], compare=minimal_of, weight=2)
