"""Values on the wire between the grader and a sandboxed exercise: tagged JSON.

The grader sends the arguments of every hidden case to the sandbox and receives the
values the student's function returned, both as JSON built by :func:`encode`. Plain
JSON types pass as they are; everything else becomes a one-key tagged object, so that
tuples, sets, dicts with any keys, numpy arrays, networkx graphs and labkit's own
value types (dataclasses and plain classes of ``labkit.*``) come back as the same
types. :func:`decode` rebuilds classes of ``labkit.*`` modules only; any other object
arrives as an :class:`Opaque` (its class name and ``repr``), never as live code.

Examples
--------
>>> import numpy as np
>>> text = dumps({"q": np.array([1.0, 2.0]), (1, 2): frozenset({"a"})})
>>> value = loads(text)
>>> value[(1, 2)], value["q"].dtype
(frozenset({'a'}), dtype('float64'))
"""
from __future__ import annotations

import base64
import dataclasses
import enum
import importlib
import json
import math
import sys

MAX_REPR = 200


@dataclasses.dataclass(frozen=True)
class Opaque:
    """A value of a class the grader does not rebuild: its class path and ``repr``."""

    cls: str
    repr: str

    def __str__(self) -> str:
        return f"<{self.cls} {self.repr}>"


@dataclasses.dataclass(frozen=True)
class Table:
    """A function given by its table, so that it can be sent to the sandbox as data:
    ``Table(mapping, default)(x)`` is ``mapping.get(x, default)``. Hidden checks pass it
    where an exercise takes a callable (a successor function, a goal test).

    >>> succ = Table({"a": [("b", 1.0)]}, default=[])
    >>> succ("a"), succ("z"), loads(dumps(succ))("a")
    ([('b', 1.0)], [], [('b', 1.0)])
    """

    mapping: dict
    default: object = None

    def __call__(self, x):
        return self.mapping.get(x, self.default)


def _path(cls) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _sort_key(encoded) -> str:
    return json.dumps(encoded, sort_keys=True, allow_nan=True)


def encode(value, _depth: int = 0):
    """``value`` as JSON-able data with type tags (see the module docstring)."""
    if _depth > 200:
        raise ValueError("value nested deeper than 200 levels")
    d = _depth + 1
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int) and not isinstance(value, enum.Enum):
        return int(value)
    if isinstance(value, float):
        return {"__float__": repr(float(value))} if not math.isfinite(value) else float(value)
    if isinstance(value, list):
        return [encode(v, d) for v in value]
    if isinstance(value, tuple) and not hasattr(value, "_fields"):
        return {"__tuple__": [encode(v, d) for v in value]}
    if isinstance(value, (set, frozenset)):
        items = sorted((encode(v, d) for v in value), key=_sort_key)
        return {"__frozenset__" if isinstance(value, frozenset) else "__set__": items}
    if isinstance(value, dict) and type(value) is dict:
        return {"__dict__": [[encode(k, d), encode(v, d)] for k, v in value.items()]}
    if isinstance(value, (bytes, bytearray)):
        return {"__bytes__": base64.b64encode(bytes(value)).decode()}
    if isinstance(value, complex):
        return {"__complex__": [encode(value.real, d), encode(value.imag, d)]}
    numpy = sys.modules.get("numpy")
    if numpy is not None:
        if isinstance(value, numpy.ndarray):
            if value.dtype == object:
                return {"__ndarray_object__": [encode(v, d) for v in value.ravel().tolist()],
                        "shape": list(value.shape)}
            return {"__ndarray__": encode(value.tolist(), d), "dtype": value.dtype.str,
                    "shape": list(value.shape)}
        if isinstance(value, numpy.generic):
            return encode(value.item(), d)
    nx = sys.modules.get("networkx")
    if nx is not None and isinstance(value, nx.Graph):
        return {"__graph__": type(value).__name__,
                "nodes": [[encode(n, d), encode(dict(a), d)] for n, a in value.nodes(data=True)],
                "edges": [[encode(u, d), encode(v, d), encode(dict(a), d)]
                          for u, v, a in value.edges(data=True)],
                "graph": encode(dict(value.graph), d)}
    if isinstance(value, enum.Enum):
        return {"__enum__": _path(type(value)), "name": value.name}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {f.name: encode(getattr(value, f.name), d) for f in dataclasses.fields(value)}
        return {"__dataclass__": _path(type(value)), "fields": fields}
    if isinstance(value, tuple):  # a namedtuple
        return {"__tuple__": [encode(v, d) for v in value]}
    if type(value).__module__.split(".")[0] == "labkit" and hasattr(value, "__dict__"):
        return {"__object__": _path(type(value)),
                "state": {k: encode(v, d) for k, v in vars(value).items()}}
    if isinstance(value, dict):  # a dict subclass such as OrderedDict/defaultdict
        return {"__dict__": [[encode(k, d), encode(v, d)] for k, v in value.items()]}
    try:
        text = repr(value)
    except Exception as exc:  # a broken __repr__ of a student's class
        text = f"<repr failed: {type(exc).__name__}>"
    return {"__opaque__": _path(type(value)), "repr": text[:MAX_REPR]}


def _labkit_class(path: str):
    module, _, qualname = path.partition(":")
    if module.split(".")[0] != "labkit":
        return None
    try:
        obj = importlib.import_module(module)
        for part in qualname.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        return None
    return obj if isinstance(obj, type) else None


def decode(data):
    """The value that :func:`encode` turned into ``data``."""
    if isinstance(data, list):
        return [decode(v) for v in data]
    if not isinstance(data, dict):
        return data
    if len(data) != 1 and not {"__ndarray__", "__ndarray_object__", "__graph__", "__enum__",
                               "__dataclass__", "__object__", "__opaque__"} & data.keys():
        raise ValueError(f"untagged object with keys {sorted(data)[:5]}")
    if "__float__" in data:
        return float(data["__float__"])
    if "__tuple__" in data:
        return tuple(decode(v) for v in data["__tuple__"])
    if "__set__" in data:
        return {decode(v) for v in data["__set__"]}
    if "__frozenset__" in data:
        return frozenset(decode(v) for v in data["__frozenset__"])
    if "__dict__" in data:
        return {decode(k): decode(v) for k, v in data["__dict__"]}
    if "__bytes__" in data:
        return base64.b64decode(data["__bytes__"])
    if "__complex__" in data:
        return complex(*(decode(v) for v in data["__complex__"]))
    if "__ndarray__" in data:
        import numpy

        return numpy.array(decode(data["__ndarray__"]), dtype=numpy.dtype(data["dtype"])).reshape(
            data["shape"])
    if "__ndarray_object__" in data:
        import numpy

        flat = [decode(v) for v in data["__ndarray_object__"]]
        out = numpy.empty(len(flat), dtype=object)
        out[:] = flat
        return out.reshape(data["shape"])
    if "__graph__" in data:
        import networkx

        kind = data["__graph__"]
        if kind not in ("Graph", "DiGraph", "MultiGraph", "MultiDiGraph"):
            return Opaque(f"networkx:{kind}", f"{len(data['nodes'])} nodes")
        g = getattr(networkx, kind)()
        g.graph.update(decode(data.get("graph", {"__dict__": []})))
        for n, attrs in data["nodes"]:
            g.add_node(decode(n), **decode(attrs))
        for u, v, attrs in data["edges"]:
            g.add_edge(decode(u), decode(v), **decode(attrs))
        return g
    if "__enum__" in data:
        cls = _labkit_class(data["__enum__"])
        return cls[data["name"]] if cls is not None else Opaque(data["__enum__"], data["name"])
    if "__dataclass__" in data:
        cls = _labkit_class(data["__dataclass__"])
        fields = {k: decode(v) for k, v in data["fields"].items()}
        if cls is None or not dataclasses.is_dataclass(cls):
            return Opaque(data["__dataclass__"], repr(fields)[:MAX_REPR])
        init = {f.name for f in dataclasses.fields(cls) if f.init}
        try:  # through the constructor: validation, interning, derived attributes
            obj = cls(**{k: v for k, v in fields.items() if k in init})
        except Exception:  # a value the class refuses: rebuilt as sent, compared as such
            obj = object.__new__(cls)
            init = set()
        for name, value in fields.items():
            if name not in init:
                object.__setattr__(obj, name, value)
        return obj
    if "__object__" in data:
        cls = _labkit_class(data["__object__"])
        state = {k: decode(v) for k, v in data["state"].items()}
        if cls is None:
            return Opaque(data["__object__"], repr(state)[:MAX_REPR])
        obj = object.__new__(cls)
        for name, value in state.items():
            object.__setattr__(obj, name, value)
        return obj
    if "__opaque__" in data:
        return Opaque(data["__opaque__"], str(data.get("repr", ""))[:MAX_REPR])
    raise ValueError(f"unknown tag {next(iter(data))!r}")


def dumps(value) -> str:
    """``value`` as one line of tagged JSON."""
    return json.dumps(encode(value), separators=(",", ":"), allow_nan=False)


def loads(text: str):
    """The value of one line of tagged JSON."""
    return decode(json.loads(text))
