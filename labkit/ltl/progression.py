"""Formula progression (Bacchus & Kabanza 1998): the formula the rest of a word must satisfy.

``progress(φ, A)`` rewrites φ after reading the letter A so that, for every nonempty
word u, ``A·u`` satisfies φ exactly when u satisfies ``progress(φ, A)``. Reading a
whole word letter by letter gives the states of the DFA (:func:`labkit.ltl.to_dfa`).
The rules follow the expansion laws ``F φ = φ | X F φ`` and
``φ U ψ = ψ | (φ & X(φ U ψ))``; Boolean structure is simplified on the way (flattened,
sorted, ``true``/``false`` folded), which keeps the set of reachable formulas finite.

>>> phi1 = parse("F(pmh & psp & X F pmp)")
>>> print(progress(phi1, {"pmh"}))
F(pmh & psp & X F pmp)
>>> print(progress(phi1, {"pmh", "psp"}))
F pmp | F(pmh & psp & X F pmp)
>>> print(progress(progress(phi1, {"pmh", "psp"}), {"pmp"}))
true
"""
from __future__ import annotations

from labkit.ltl.semantics import as_letter
from labkit.ltl.syntax import (
    FALSE, TRUE, And, Const, Equiv, Finally, Formula, Globally, Implies, Next, Not, Or, Prop,
    Release, StrongRelease, Until, WeakUntil, Xor, conj, disj, neg, parse,
)

__all__ = ["progress", "progress_word"]


def progress(formula: Formula, letter) -> Formula:
    """Progress ``formula`` through one letter (an iterable of the true names).

    Parameters
    ----------
    formula : Formula
    letter : iterable of str
        The propositions true at this step; a bare string is a one-name letter.

    Returns
    -------
    Formula
        ψ such that ``A·u ⊨ formula`` iff ``u ⊨ ψ`` for every nonempty word u.

    Examples
    --------
    >>> print(progress(parse("a U b"), {"a"}), progress(parse("a U b"), {"b"}))
    a U b true
    >>> print(progress(parse("X c & F d"), set()))
    c & F d
    """
    return _prog(formula, as_letter(letter))


def progress_word(formula: Formula, word) -> Formula:
    """Progress through every letter of ``word`` in turn."""
    for letter in word:
        formula = progress(formula, letter)
    return formula


def _prog(f: Formula, a: frozenset) -> Formula:
    t = type(f)
    if t is Const:
        return f
    if t is Prop:
        return TRUE if f.name in a else FALSE
    if t is Not:
        return neg(_prog(f.arg, a))
    if t is And:
        return conj(*(_prog(g, a) for g in f.args))
    if t is Or:
        return disj(*(_prog(g, a) for g in f.args))
    if t is Next:
        return f.arg
    if t is Finally:
        return disj(_prog(f.arg, a), f)
    if t is Globally:
        return conj(_prog(f.arg, a), f)
    if t in (Implies, Equiv, Xor):
        left, right = _prog(f.left, a), _prog(f.right, a)
        if t is Implies:
            return disj(neg(left), right)
        if isinstance(left, Const) or isinstance(right, Const) or left == right:
            same = disj(conj(left, right), conj(neg(left), neg(right)))
            return same if t is Equiv else neg(same)
        return t(left, right)
    left, right = _prog(f.left, a), _prog(f.right, a)
    if t in (Until, WeakUntil):        # right now, or left now and the same again later
        return disj(right, conj(left, f))
    if t in (Release, StrongRelease):  # right now, and left now or the same again later
        return conj(right, disj(left, f))
    raise TypeError(f"not a formula node: {f!r}")
