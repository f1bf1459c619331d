"""Hidden checks of notebook 01 (co-safe LTL on finite words, paper §2.1): the
finite-trace semantics ``holds_at`` against :func:`labkit.ltl.holds`, and the five
specifications written for task statements, judged by meaning."""
from labkit.grading.checks import each, exercise, same_formula, value
from labkit.ltl import FALSE, TRUE, And, Finally, Globally, Next, Not, Or, Prop, Release, Until, holds, parse

NOTEBOOK = "01_ltl_semantics.ipynb"


def random_formula(rng, aps, size):
    """A random formula over the operators of the exercise (Const ... Release)."""
    if size <= 0:
        r = rng.random()
        return TRUE if r < 0.05 else FALSE if r < 0.1 else Prop(aps[int(rng.integers(len(aps)))])
    kind = int(rng.integers(9))
    if kind < 4:
        return (Not, Next, Finally, Globally)[kind](random_formula(rng, aps, size - 1))
    k = int(rng.integers(size))
    left, right = random_formula(rng, aps, k), random_formula(rng, aps, size - 1 - k)
    if kind < 6:
        return (And, Or)[kind - 4]((left, right))
    return (Until, Release, Until)[kind - 6](left, right)


def random_word(rng, aps, n):
    return [frozenset(a for a in aps if rng.random() < 0.5) for _ in range(n)]


def inputs_with_expected(items):
    inputs = [(f, w, i) for f, w, i in items]
    return inputs, [holds(f, w[i:]) for f, w, i in inputs]


@exercise("01-semantics", points=4, reference={"holds_at": "labkit.ltl.semantics:holds"},
          forbid=["labkit.ltl.progression:progress", "labkit.ltl.progression:progress_word",
                  "labkit.ltl.automata:to_dfa"])
def semantics(rng):
    sigma = [frozenset({"a0", "a1"}), frozenset({"a0"})] * 3
    paper = ["G a0", "F a2", "X X a1", "X a1", "X true", "a1 U !a1", "a2 R a0", "F(a0 & X F a1)",
             "!a1 U (a0 & !a1)", "G(a1 | X a1)", "a1 R a0", "a0 R a1", "a0 U a2", "G F a1", "F G a1", "false R a0"]
    inputs, want = inputs_with_expected((parse(t), sigma, i) for t in paper for i in range(len(sigma)))
    yield each("the notebook's word σ and formulas, every position", "holds_at", inputs, expect=want)
    edge = [(parse("X a"), [frozenset({"a"})], 0), (parse("G a"), [frozenset({"a"})], 0),
            (parse("a U b"), [frozenset({"a"})] * 3, 0), (parse("a R b"), [frozenset({"b"})] * 3, 1),
            (parse("!X true"), [frozenset()], 0), (parse("F false"), [frozenset()] * 2, 1),
            (parse("G false"), [frozenset()], 0), (parse("(a U b) U c"), [frozenset({"a"}), frozenset({"b"}),
                                                                          frozenset({"c"})], 0)]
    inputs, want = inputs_with_expected(edge)
    yield each("edge cases: the last position, strong next, until never met", "holds_at", inputs, expect=want)
    aps = ("a", "b", "c")
    items = []
    for _ in range(150):
        w = random_word(rng, aps, int(rng.integers(1, 7)))
        items.append((random_formula(rng, aps, int(rng.integers(1, 6))), w, int(rng.integers(len(w)))))
    inputs, want = inputs_with_expected(items)
    yield each("150 random formulas, words and positions", "holds_at", inputs, expect=want, weight=4)


SPECS = {
    "spec_a": ("eventually the cup is on the tray", "F cup@tray"),
    "spec_b": ("cup on the tray, the plate strictly later", "F(cup@tray & X F plate@tray)"),
    "spec_c": ("the book stays on the shelf until the cup is on the tray", "book@shelf U cup@tray"),
    "spec_d": ("cup and plate on the tray together", "F(cup@tray & plate@tray)"),
    "spec_e": ("cup on the tray, plate in the sink, book on the shelf, any order",
               "F cup@tray & F plate@sink & F book@shelf"),
}


@exercise("01-specs", points=5)
def specs(rng):
    for name, (statement, reference) in SPECS.items():
        yield value(f"{name}: {statement}", name, expect=parse(reference),
                    compare=same_formula(max_len=3, cosafe=True))
