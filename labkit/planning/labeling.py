"""The labeling L(v) and the letter Π(L(v)) of paper §3.2.

A proposition ``p = (o_p, l_p)`` is written ``"o_p@l_p"``. For a node
``v = (α, loc, o, o_𝓛)``, 𝔓(v, p) is T iff the label of the location of o_p in o_𝓛 is
l_p (an object in the gripper is at ``inter``, which has no label, so all its
propositions are F). L(v) pairs every proposition of 𝔸 with 𝔓(v, p) — as in the paper's
worked example, which lists ``(p3, F)`` too — and Π(L) = {p : (p, T) ∈ L} is the letter
the DFA reads on entering v.

The paper's worked example (O = {o1, o2}, 𝓛 = {loc1, loc2, loc3}, 𝓛(loc1) = 𝓛(loc2) = l1,
𝓛(loc3) = l2, v = (MOVE, loc_inter, ∅, (loc1, loc2))):

>>> from labkit.planning.abstraction import Node
>>> labels = {"loc1": "l1", "loc2": "l1", "loc3": "l2"}
>>> aps = ["o1@l1", "o2@l1", "o2@l2"]                   # p1, p2, p3
>>> v = Node("MOVE", "inter", None, ("loc1", "loc2"))
>>> L = labeling(v, aps, ("o1", "o2"), labels)
>>> sorted(L)
[('o1@l1', True), ('o2@l1', True), ('o2@l2', False)]
>>> sorted(letter(L))
['o1@l1', 'o2@l1']
"""
from __future__ import annotations


def truth(v, p: str, objects, labels: dict) -> bool:
    """𝔓(v, p): does the object of ``p = "o@l"`` sit at a location labelled ``l`` in v?

    ``objects`` orders v's arrangement; ``labels`` maps location → label (𝓛: 𝓛 → Γ).
    """
    obj, _, lab = p.partition("@")
    return labels.get(v.arrangement[tuple(objects).index(obj)]) == lab


def labeling(v, aps, objects, labels: dict) -> frozenset:
    """L(v) = {(p, 𝔓(v, p)) : p ∈ 𝔸}, a frozenset of (proposition, bool) pairs."""
    return frozenset((p, truth(v, p, objects, labels)) for p in aps)


def letter(L) -> frozenset:
    """Π(L) = {p : (p, T) ∈ L}, the letter of a labeling."""
    return frozenset(p for p, value in L if value)


def letter_function(aps, objects, labels: dict):
    """A fast ``arrangement -> Π(L(v))`` for fixed 𝔸 (the letter depends only on o_𝓛).

    Equal to ``letter(labeling(v, aps, objects, labels))`` for every v; memoised.

    >>> f = letter_function(["o1@l1", "o2@l2"], ("o1", "o2"), {"a": "l1", "b": "l2"})
    >>> sorted(f(("a", "b"))), sorted(f(("b", "inter")))
    (['o1@l1', 'o2@l2'], [])
    """
    index = {o: i for i, o in enumerate(objects)}
    checks = tuple((index[p.partition("@")[0]], p.partition("@")[2], p) for p in sorted(aps))
    cache: dict = {}

    def of(arrangement) -> frozenset:
        got = cache.get(arrangement)
        if got is None:
            got = cache[arrangement] = frozenset(
                p for i, lab, p in checks if labels.get(arrangement[i]) == lab)
        return got

    return of
