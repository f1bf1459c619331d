"""The grader <-> sandbox value encoding round-trips the types exercises use."""
import math

import networkx as nx
import numpy as np

from labkit.grading import wire
from labkit.robot.dh import DHJoint


def roundtrip(v):
    return wire.loads(wire.dumps(v))


def test_plain_and_container_types_round_trip_with_their_types():
    v = {"a": [1, 2.5, None, True], (1, "x"): {frozenset({1, 2}), frozenset()}, 3: b"\x00\xff",
         "c": 1 + 2j, "nan": math.inf}
    back = roundtrip(v)
    assert back == v
    assert type(back[(1, "x")]) is set and all(type(k) is frozenset for k in back[(1, "x")])
    assert isinstance(roundtrip((1, [2, (3,)])), tuple)
    assert math.isnan(roundtrip(float("nan")))


def test_arrays_keep_dtype_and_shape():
    for a in (np.arange(6, dtype=np.int32).reshape(2, 3), np.eye(4), np.zeros((0, 3)), np.array([True, False])):
        b = roundtrip(a)
        assert b.dtype == a.dtype and b.shape == a.shape and np.array_equal(a, b)
    assert roundtrip(np.float64(2.5)) == 2.5 and type(roundtrip(np.int64(3))) is int


def test_graphs_and_labkit_dataclasses_round_trip():
    g = nx.DiGraph()
    g.add_edge(("a", 1), ("b", 2), weight=0.5)
    g.add_node("lonely", label=frozenset({"p"}))
    back = roundtrip(g)
    assert isinstance(back, nx.DiGraph) and nx.utils.graphs_equal(g, back)
    j = DHJoint(0.1, 0.2, 0.3, offset=-1.0)
    assert roundtrip(j) == j and type(roundtrip(j)) is DHJoint


def test_foreign_objects_arrive_as_opaque_never_as_code():
    class Evil:
        def __repr__(self):
            return "evil" * 100

    back = roundtrip(Evil())
    assert isinstance(back, wire.Opaque) and back.cls.endswith("Evil") and len(back.repr) == wire.MAX_REPR
    forged = '{"__dataclass__": "os:system", "fields": {}}'
    assert isinstance(wire.loads(forged), wire.Opaque)


def test_formulas_and_dfas_round_trip_to_equal_values():
    from labkit.ltl import parse, to_dfa

    f = parse("E(pmh & psp & X E pmp)")
    back = roundtrip(f)
    assert back == f and str(back) == str(f)  # interned formulas: rebuilt through the constructor
    d = roundtrip(to_dfa(f))
    assert (d.n_states, d.n_edges, d.edges) == (3, 5, to_dfa(f).edges)
    assert d.run([{"pmh", "psp"}, {"pmp"}]) == [0, 1, 2]


def test_forged_arrays_and_malformed_values_are_refused():
    import pytest

    for forged in ['{"__ndarray__": [], "dtype": "(1000000000,)f8", "shape": [0]}',
                   '{"__ndarray__": [], "dtype": "V1000000", "shape": [0]}',
                   '{"__ndarray__": [], "dtype": "<U100000000", "shape": [0]}',
                   '{"__ndarray__": [], "dtype": "|O", "shape": [0]}',
                   '{"__ndarray__": [], "dtype": "<f8", "shape": [100000, 100000]}',
                   '{"__ndarray__": [], "dtype": "<f8", "shape": "big"}',
                   '{"__ndarray_object__": [], "shape": [10000000000]}',
                   '{"__float__": "1e308"}', '{"__tuple__": 5}', '{"__dict__": [[1]]}', '{"__complex__": ["a", 1]}',
                   '{"__graph__": "Graph", "nodes": [[1, 2]], "edges": []}', '{"__nope__": 1}',
                   "[" * 300 + "]" * 300]:
        with pytest.raises(ValueError):
            wire.loads(forged)


def test_a_value_from_a_sandbox_never_imports_a_module():
    import sys

    name = "labkit.sim.urdf"
    if name in sys.modules:
        return
    forged = '{"__dataclass__": "labkit.sim.urdf:Link", "fields": {}}'
    assert isinstance(wire.loads(forged), wire.Opaque) and name not in sys.modules
