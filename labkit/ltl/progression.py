"""Formula progression (Bacchus & Kabanza 1998): the formula the rest of a word must satisfy.

``progress(φ, A)`` rewrites φ after reading the letter A so that, for every nonempty
word u, ``A·u`` satisfies φ exactly when u satisfies ``progress(φ, A)``. Reading a
whole word letter by letter gives the states of the DFA (:func:`labkit.ltl.to_dfa`).
The rules follow the expansion laws ``F φ = φ | X F φ`` and
``φ U ψ = ψ | (φ & X(φ U ψ))``; the result is put in a disjunctive normal form over
subformulas (:func:`normal_form`), which keeps the set of reachable formulas finite.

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

__all__ = ["progress", "progress_word", "normal_form"]


def progress(formula: Formula, letter) -> Formula:
    """Progress ``formula`` through one letter (an iterable of the true names).

    Parameters
    ----------
    formula : Formula or str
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
    if isinstance(formula, str):
        formula = parse(formula)
    return normal_form(_prog(formula, as_letter(letter)))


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


def _dnf(f: Formula, memo: dict) -> frozenset:
    """``f`` as a set of clauses (frozensets of non-Boolean subformulas), absorbed."""
    r = memo.get(f)
    if r is not None:
        return r
    t = type(f)
    if t is Const:
        r = frozenset((frozenset(),)) if f.value else frozenset()
    elif t is Or:
        r = _absorb(set().union(*(_dnf(a, memo) for a in f.args)))
    elif t is And:
        clauses = {frozenset()}
        for a in f.args:
            clauses = _absorb({c | d for c in clauses for d in _dnf(a, memo)})
        r = frozenset(clauses)
    else:
        r = frozenset((frozenset((f,)),))
    memo[f] = r
    return r


def _absorb(clauses) -> frozenset:
    """Drop contradictory clauses (``a`` with ``!a``) and clauses that contain another."""
    keep = []
    for c in sorted(clauses, key=len):
        if any(isinstance(x, Not) and x.arg in c for x in c):
            continue
        if not any(d <= c for d in keep):
            keep.append(c)
    return frozenset(keep)


def normal_form(f: Formula, memo: dict | None = None) -> Formula:
    """A canonical disjunctive normal form over the non-Boolean subformulas (absorbed).

    Progressed formulas are Boolean combinations of subformulas of the original one
    (and of their ``X`` arguments); in this normal form there are finitely many of them,
    so exploring by progression terminates.

    >>> print(normal_form(parse("(F a | b) & (F a | c) & F a")))
    F a
    """
    return disj(*(conj(*c) for c in _dnf(f, {} if memo is None else memo)))
