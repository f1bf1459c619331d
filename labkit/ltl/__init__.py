"""labkit.ltl — co-safe LTL on finite words and its minimal DFA (paper §2.1, §3.2).

From text to automaton::

    parse(text) -> Formula          syntax.py     (Spot's syntax, E = F, obj@label)
    nnf, is_cosafe, check_cosafe    cosafe.py     (the co-safe fragment)
    holds(formula, word)            semantics.py  (finite traces, strong next)
    progress(formula, letter)       progression.py
    to_dfa(formula, exclusive)      automata.py   (minimal DFA, guards)
    to_hoa(dfa), from_hoa(text)     hoa.py        (HOA v1, Spot-readable)
    all_words, difference           samples.py    (short words, semantic comparison)

Drawing lives in :mod:`labkit.ltl.draw` (imports matplotlib; not imported here).

>>> dfa = to_dfa(parse("E p0 & E p1 & E p2"))
>>> dfa.n_states, dfa.n_edges, holds("F p0", [{"p1"}, {"p0"}])
(8, 27, True)
"""
from labkit.ltl.automata import DFA, from_edges, minimize, to_dfa
from labkit.ltl.cosafe import check_cosafe, cosafe_violation, is_cosafe, nnf
from labkit.ltl.hoa import from_hoa, to_hoa
from labkit.ltl.progression import progress, progress_word
from labkit.ltl.samples import all_letters, all_words, difference, random_formula
from labkit.ltl.semantics import as_letter, holds
from labkit.ltl.syntax import (
    FALSE, TRUE, And, Const, Equiv, Finally, Formula, Globally, Implies, Next, Not, Or, Prop,
    Release, StrongRelease, Until, WeakUntil, Xor, conj, disj, neg, parse, to_latex, to_spot,
)

__all__ = [
    "parse", "Formula", "Const", "Prop", "Not", "And", "Or", "Xor", "Implies", "Equiv",
    "Next", "Finally", "Globally", "Until", "Release", "WeakUntil", "StrongRelease",
    "TRUE", "FALSE", "conj", "disj", "neg", "to_latex", "to_spot",
    "nnf", "is_cosafe", "check_cosafe", "cosafe_violation", "holds", "as_letter",
    "progress", "progress_word", "DFA", "to_dfa", "minimize", "from_edges",
    "to_hoa", "from_hoa", "all_letters", "all_words", "random_formula", "difference",
]
