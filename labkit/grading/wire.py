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
import re
import sys

MAX_REPR = 200
MAX_ARRAY_BYTES = 64 * 2**20


@dataclasses.dataclass(frozen=True, repr=False)
class Opaque:
    """A value of a class the grader does not rebuild: its class path and ``repr``
    (which is also how it prints in feedback)."""

    cls: str
    repr: str

    def __repr__(self) -> str:
        return self.repr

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


def _labkit_class(path: str, imports: bool):
    """The labkit class ``module:qualname``, else None; its module is imported only if
    ``imports`` (otherwise it must be imported already)."""
    module, _, qualname = str(path).partition(":")
    if module.split(".")[0] != "labkit" or module.split(".")[-1] == "__main__":
        return None
    if module not in sys.modules:
        if not imports:
            return None
        try:
            importlib.import_module(module)
        except ImportError:
            return None
    obj = sys.modules[module]
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
    return obj if isinstance(obj, type) else None


_DTYPE = re.compile(r"[<>|=]?(b1|\?|[iu][1248]|f(2|4|8|16)|c(8|16|32)|[US][1-9][0-9]{0,3})")


def _dtype(text):
    """A plain numeric, bool or short-string dtype; anything else (structured,
    subarray, object, datetime dtypes, strings longer than 9999) is refused."""
    import numpy

    if not isinstance(text, str) or not _DTYPE.fullmatch(text):
        raise ValueError(f"array dtype {str(text)[:40]!r} is not accepted")
    dt = numpy.dtype(text)
    if dt.shape != () or dt.fields is not None or dt.hasobject:
        raise ValueError(f"array dtype {text!r} is not accepted")
    return dt


def _shape(shape, itemsize: int) -> tuple:
    if not isinstance(shape, list) or len(shape) > 32 or not all(type(n) is int and 0 <= n < 2**31 for n in shape):
        raise ValueError("array shape is not a list of at most 32 sizes below 2**31")
    if math.prod(shape) * max(1, itemsize) > MAX_ARRAY_BYTES:
        raise ValueError(f"array of shape {tuple(shape)} is larger than {MAX_ARRAY_BYTES >> 20} MiB")
    return tuple(shape)


def _fields(data, key: str) -> dict:
    value = data.get(key)
    if not isinstance(value, dict):
        raise ValueError(f"{key} is not an object")
    return value


def decode(data, imports: bool = False):
    """The value that :func:`encode` turned into ``data``.

    Data from a sandbox is untrusted: anything malformed, nested deeper than 200 levels,
    or an array of another dtype than :func:`encode` makes of numbers, bools and short
    strings, or larger than ``MAX_ARRAY_BYTES``, raises ValueError; classes are rebuilt
    only if they are labkit's, and their modules imported only with ``imports=True``
    (for data the grader made itself), never by a value from a sandbox.
    """
    return _decode(data, 0, imports)


def _decode(data, _depth: int, imports: bool):
    if _depth > 200:
        raise ValueError("value nested deeper than 200 levels")
    d = _depth + 1
    if isinstance(data, list):
        return [_decode(v, d, imports) for v in data]
    if not isinstance(data, dict):
        return data
    if len(data) != 1 and not {"__ndarray__", "__ndarray_object__", "__graph__", "__enum__",
                               "__dataclass__", "__object__", "__opaque__"} & data.keys():
        raise ValueError(f"untagged object with keys {sorted(data)[:5]}")
    if "__float__" in data:
        if data["__float__"] not in ("nan", "inf", "-inf"):
            raise ValueError("__float__ is not nan, inf or -inf")
        return float(data["__float__"])
    if "__tuple__" in data:
        return tuple(_decode(_list(data, "__tuple__"), d, imports))
    if "__set__" in data:
        return set(_decode(_list(data, "__set__"), d, imports))
    if "__frozenset__" in data:
        return frozenset(_decode(_list(data, "__frozenset__"), d, imports))
    if "__dict__" in data:
        pairs = _decode(_list(data, "__dict__"), d, imports)
        if not all(isinstance(p, list) and len(p) == 2 for p in pairs):
            raise ValueError("__dict__ is not a list of pairs")
        return {k: v for k, v in pairs}
    if "__bytes__" in data:
        if not isinstance(data["__bytes__"], str):
            raise ValueError("__bytes__ is not text")
        return base64.b64decode(data["__bytes__"], validate=True)
    if "__complex__" in data:
        parts = _decode(_list(data, "__complex__"), d, imports)
        if len(parts) != 2 or not all(isinstance(p, (int, float)) and not isinstance(p, bool) for p in parts):
            raise ValueError("__complex__ is not two numbers")
        return complex(*parts)
    if "__ndarray__" in data:
        import numpy

        dt = _dtype(data.get("dtype"))
        shape = _shape(data.get("shape"), dt.itemsize)
        return numpy.array(_decode(_list(data, "__ndarray__"), d, imports), dtype=dt).reshape(shape)
    if "__ndarray_object__" in data:
        import numpy

        shape = _shape(data.get("shape"), 8)
        flat = _decode(_list(data, "__ndarray_object__"), d, imports)
        out = numpy.empty(len(flat), dtype=object)
        out[:] = flat
        return out.reshape(shape)
    if "__graph__" in data:
        import networkx

        kind = data["__graph__"]
        nodes, edges = _list(data, "nodes"), _list(data, "edges")
        if kind not in ("Graph", "DiGraph", "MultiGraph", "MultiDiGraph"):
            return Opaque(f"networkx:{str(kind)[:40]}", f"{len(nodes)} nodes")
        g = getattr(networkx, kind)()
        attrs = _decode(data.get("graph", {"__dict__": []}), d, imports)
        if not isinstance(attrs, dict):
            raise ValueError("graph attributes are not a dict")
        g.graph.update(attrs)
        for item in nodes:
            n, a = _pair(item, 2, d, imports)
            g.add_node(n, **a)
        for item in edges:
            u, v, a = _pair(item, 3, d, imports)
            g.add_edge(u, v, **a)
        return g
    if "__enum__" in data:
        cls = _labkit_class(data["__enum__"], imports)
        name = data.get("name")
        if not isinstance(name, str):
            raise ValueError("enum name is not text")
        return cls[name] if cls is not None else Opaque(str(data["__enum__"])[:MAX_REPR], name[:MAX_REPR])
    if "__dataclass__" in data:
        cls = _labkit_class(data["__dataclass__"], imports)
        fields = {str(k): _decode(v, d, imports) for k, v in _fields(data, "fields").items()}
        if cls is None or not dataclasses.is_dataclass(cls):
            return Opaque(str(data["__dataclass__"])[:MAX_REPR], repr(fields)[:MAX_REPR])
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
        cls = _labkit_class(data["__object__"], imports)
        state = {str(k): _decode(v, d, imports) for k, v in _fields(data, "state").items()}
        if cls is None:
            return Opaque(str(data["__object__"])[:MAX_REPR], repr(state)[:MAX_REPR])
        obj = object.__new__(cls)
        for name, value in state.items():
            object.__setattr__(obj, name, value)
        return obj
    if "__opaque__" in data:
        return Opaque(str(data["__opaque__"])[:MAX_REPR], str(data.get("repr", ""))[:MAX_REPR])
    raise ValueError(f"unknown tag {str(next(iter(data)))[:40]!r}")


def _list(data: dict, key: str) -> list:
    value = data.get(key)
    if not isinstance(value, list):
        raise ValueError(f"{key} is not a list")
    return value


def _pair(item, n: int, depth: int, imports: bool) -> list:
    """A graph node ``[node, attrs]`` or edge ``[u, v, attrs]``, decoded."""
    if not isinstance(item, list) or len(item) != n:
        raise ValueError("a graph node or edge is malformed")
    values = [_decode(v, depth, imports) for v in item]
    if not isinstance(values[-1], dict) or not all(isinstance(k, str) for k in values[-1]):
        raise ValueError("graph attributes are not a dict with text keys")
    return values


def dumps(value) -> str:
    """``value`` as one line of tagged JSON."""
    return json.dumps(encode(value), separators=(",", ":"), allow_nan=False)


def loads(text: str, imports: bool = False):
    """The value of one line of tagged JSON (``imports``: as in :func:`decode`)."""
    return decode(json.loads(text), imports)
