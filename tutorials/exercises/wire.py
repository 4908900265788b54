"""The wire between the grader and a student's process: plain data as JSON lines, no pickle.

A value crosses as a JSON tree: numbers, strings, ``None`` and booleans as
themselves; arrays and NumPy scalars as their dtype, shape and bytes (base64);
lists, tuples, dicts, ``SimpleNamespace`` and random generators (their state)
as tagged nodes. Nothing that crosses can run code when it is read.

One student's process is a ``Session``: every object that crosses (both ways,
in the order it crosses, over all the calls of its functions) gets the next
number on both sides, so an object that crosses again, in the same call or a
later one, is sent as its number. That keeps what the checks test in the
student's own process true across the wire too:

- identity: a dict the function returns unchanged *is* the caller's dict, and an
  array it returns in two calls (a buffer kept between calls) is one array;
- views: an array that shares memory with one that crossed arrives as a view
  of it (same offset and strides), so a view where a copy is asked for still
  shares memory on the grader's side;
- changes in place: before each message a side sends the new contents of the
  objects it changed (``updates``), so the caller sees its arrays, dicts and
  generators as the function left them.

An object that is not plain data (a network, a callback) never crosses: the
grader sends a ``handle`` (its number) and the student's side calls it or reads
its public attributes by asking the grader. The student's side can send only
plain data and the numbers of objects it received.
"""

from __future__ import annotations

import base64
import builtins
import json
import os
import traceback
from types import SimpleNamespace

import numpy as np

NUMERIC_KINDS = "biufc"          # bool, int, uint, float, complex dtypes cross; objects do not
RNG_KINDS = ("PCG64", "PCG64DXSM")
NATIVE = (bool, int, float, str, type(None))


class NotPlainData(TypeError):
    """A value that cannot cross the wire (a function, an object array, a class instance)."""


class WireError(Exception):
    """A message that does not follow this format."""


def send(stream, message: dict) -> None:
    stream.write(json.dumps(message).encode("ascii") + b"\n")
    stream.flush()


def receive(stream) -> dict:
    """The next message; EOFError when the other side has closed the pipe."""
    line = stream.readline()
    if not line:
        raise EOFError
    try:
        message = json.loads(line)
    except (ValueError, RecursionError) as err:
        raise WireError(f"a message that is not JSON ({err})") from None
    if not isinstance(message, dict) or not isinstance(message.get("op"), str):
        raise WireError("a message without an 'op'")
    return message


def address(a: np.ndarray) -> int:
    return a.__array_interface__["data"][0]


KINDS = ((np.ndarray, "array"), (np.random.Generator, "rng"), (tuple, "tuple"), (list, "list"),
         (dict, "dict"), (SimpleNamespace, "ns"))
EXACT_KINDS = dict(KINDS)


def kind_of(value):
    """The kind of data ``value`` is, a subclass counting as its base (a namedtuple is a
    tuple); None for anything else."""
    return next((kind for cls, kind in KINDS if isinstance(value, cls)), None)


def exact_kind_of(value):
    """The kind of data ``value`` is, for these very types only (None for a subclass)."""
    return EXACT_KINDS.get(type(value))


class Session:
    """The numbered objects of one call (see the module's docstring).

    ``kind(value)`` says what is data (kind_of or exact_kind_of). ``handle(session, obj)``
    decides what happens to an object that is not: on the grader's side it returns a
    handle node, on the student's side it raises NotPlainData. ``proxy(index, kind)``
    makes the student's side's stand-in for a handle; the grader's side refuses handle
    nodes."""

    def __init__(self, kind, handle, proxy):
        self.kind, self.handle, self.proxy = kind, handle, proxy
        self.objects, self.index = [], {}
        self.owners, self.view_owner = set(), {}      # ids of contiguous owners; view id → owner
        self.snapshots = {}                           # id → what the object held when last synced

    # --- numbering -------------------------------------------------------------
    def register(self, obj) -> int:
        self.index[id(obj)] = len(self.objects)
        self.objects.append(obj)          # kept alive, so an id is never reused in a session
        return len(self.objects) - 1

    def remember(self, obj) -> None:
        """Note what ``obj`` holds now, as both sides know it."""
        self.snapshots[id(obj)] = self.state(obj)

    def mark(self) -> int:
        return len(self.objects)

    def rollback(self, mark: int) -> None:
        """Forget the objects numbered after ``mark`` (a message that could not be sent)."""
        for obj in self.objects[mark:]:
            for table in (self.index, self.view_owner, self.snapshots):
                table.pop(id(obj), None)
            self.owners.discard(id(obj))
        del self.objects[mark:]

    def get(self, i):
        if not isinstance(i, int) or not 0 <= i < len(self.objects):
            raise WireError(f"no object number {i!r}")
        return self.objects[i]

    # --- encoding --------------------------------------------------------------
    def encode(self, value):
        if type(value) in NATIVE:
            return value
        if id(value) in self.index:
            return {"t": "ref", "i": self.index[id(value)]}
        if isinstance(value, np.generic):
            return self.scalar_node(value)
        kind = self.kind(value)
        if kind == "array":
            return self.array_node(value)
        if kind == "rng":
            return self.rng_node(value)
        if kind == "tuple":
            return {"t": "tuple", "v": [self.encode(v) for v in value]}
        if kind is None:
            return self.handle(self, value)
        self.register(value)
        self.remember(value)
        if kind == "list":
            return {"t": "list", "v": [self.encode(v) for v in value]}
        if kind == "dict":
            return {"t": "dict", "v": [[self.encode(k), self.encode(v)] for k, v in value.items()]}
        return {"t": "ns", "v": [[k, self.encode(v)] for k, v in vars(value).items()]}

    def scalar_node(self, x: np.generic) -> dict:
        if x.dtype.kind not in NUMERIC_KINDS:
            raise NotPlainData(f"a NumPy scalar of dtype {x.dtype}")
        return {"t": "scalar", "dtype": x.dtype.str, "data": base64.b64encode(x.tobytes()).decode()}

    def rng_node(self, rng: np.random.Generator) -> dict:
        state = rng.bit_generator.state
        if state.get("bit_generator") not in RNG_KINDS:
            raise NotPlainData(f"a generator on {state.get('bit_generator')} (only {RNG_KINDS})")
        self.register(rng)
        self.remember(rng)
        return {"t": "rng", "state": state}

    def array_node(self, a: np.ndarray) -> dict:
        if a.dtype.kind not in NUMERIC_KINDS:
            raise NotPlainData(f"an array of dtype {a.dtype}")
        owner = self.owner_of(a)
        if owner is not a and a.size and (id(owner) in self.owners or id(owner) not in self.index) \
                and owner.flags.c_contiguous and owner.dtype.kind in NUMERIC_KINDS:
            base = self.encode(owner)
            self.register(a)
            self.view_owner[id(a)] = owner
            return {"t": "view", "base": base, "dtype": a.dtype.str, "shape": list(a.shape),
                    "strides": list(a.strides), "offset": address(a) - address(owner),
                    "writeable": bool(a.flags.writeable)}
        self.register(a)
        self.remember(a)
        if a.flags.c_contiguous:
            self.owners.add(id(a))        # the other side may send views of it
        return {"t": "array", "dtype": a.dtype.str, "shape": list(a.shape),
                "data": base64.b64encode(self.snapshots[id(a)]).decode(),
                "writeable": bool(a.flags.writeable)}

    def owner_of(self, a: np.ndarray) -> np.ndarray:
        """The array whose memory ``a`` lies in: a numbered owner, or the end of its chain
        of bases."""
        x = a
        while True:
            if id(x) in self.view_owner:
                return self.view_owner[id(x)]
            if id(x) in self.owners or not isinstance(x.base, np.ndarray):
                return x
            x = x.base

    # --- decoding --------------------------------------------------------------
    def decode(self, node):
        if type(node) in NATIVE:
            return node
        if not isinstance(node, dict):
            raise WireError(f"not a value: {str(node)[:40]}")
        try:
            return self.decode_node(node["t"], node)
        except WireError:
            raise
        except Exception as err:  # noqa: BLE001  any malformed node: KeyError, ValueError, ...
            raise WireError(f"a malformed {node.get('t')!r} node ({type(err).__name__}: {err})") \
                from None

    def decode_node(self, kind: str, node: dict):
        if kind == "ref":
            return self.get(node["i"])
        if kind == "tuple":
            return tuple(self.decode(v) for v in node["v"])
        if kind == "scalar":
            return self.numbers(node["dtype"], node["data"], [])[()]
        if kind == "array":
            return self.decode_array(node)
        if kind == "view":
            return self.decode_view(node)
        if kind == "rng":
            if node["state"]["bit_generator"] not in RNG_KINDS:
                raise WireError(f"a generator on {node['state']['bit_generator']!r}")
            rng = np.random.Generator(getattr(np.random, node["state"]["bit_generator"])())
            rng.bit_generator.state = node["state"]
            self.register(rng)
            self.remember(rng)
            return rng
        if kind == "handle":
            proxy = self.proxy(len(self.objects), str(node["type"]))
            self.register(proxy)
            return proxy
        if kind not in ("list", "dict", "ns"):
            raise WireError(f"an unknown node {kind!r}")
        out = {"list": list, "dict": dict, "ns": SimpleNamespace}[kind]()
        self.register(out)                # before its items, as the sender numbered them
        if kind == "list":
            out.extend(self.decode(v) for v in node["v"])
        elif kind == "dict":
            out.update((self.decode(k), self.decode(v)) for k, v in node["v"])
        else:
            for k, v in node["v"]:
                setattr(out, str(k), self.decode(v))
        self.remember(out)
        return out

    @staticmethod
    def numbers(dtype: str, data: str, shape: list) -> np.ndarray:
        dt = np.dtype(dtype)
        if dt.kind not in NUMERIC_KINDS:
            raise WireError(f"dtype {dtype} does not cross")
        raw = base64.b64decode(data, validate=True)
        if len(raw) != dt.itemsize * int(np.prod(shape, dtype=np.int64)):
            raise WireError(f"{len(raw)} bytes for shape {shape} of {dtype}")
        return np.frombuffer(raw, dt).reshape(shape).copy()

    def decode_array(self, node) -> np.ndarray:
        a = self.numbers(node["dtype"], node["data"], node["shape"])
        a.flags.writeable = bool(node["writeable"])
        self.register(a)
        self.remember(a)
        self.owners.add(id(a))
        return a

    def decode_view(self, node) -> np.ndarray:
        owner = self.decode(node["base"])
        if not isinstance(owner, np.ndarray) or id(owner) not in self.owners:
            raise WireError("a view of something that is not an array that crossed")
        dt = np.dtype(node["dtype"])
        if dt.kind not in NUMERIC_KINDS:
            raise WireError(f"dtype {dt} does not cross")
        view = np.ndarray(tuple(node["shape"]), dt, buffer=owner, offset=int(node["offset"]),
                          strides=tuple(node["strides"]))
        if not node["writeable"]:
            view.flags.writeable = False
        self.register(view)
        self.view_owner[id(view)] = owner
        return view

    # --- changes in place ------------------------------------------------------
    def reachable(self, roots) -> list:
        """The numbered objects reachable from ``roots``, with the owners of their views."""
        seen, found, stack = set(), [], [roots]
        while stack:
            obj = stack.pop()
            if type(obj) in NATIVE or id(obj) in seen:
                continue
            seen.add(id(obj))
            if id(obj) in self.index:
                found.append(obj)
            if id(obj) in self.view_owner:
                stack.append(self.view_owner[id(obj)])
                continue
            kind = self.kind(obj)
            if kind in ("list", "tuple"):
                stack.extend(obj)
            elif kind == "dict":
                stack.extend(obj.values())
            elif kind == "ns":
                stack.extend(vars(obj).values())
        return found

    def state(self, obj):
        """What an object holds, to compare: bytes, the ids of its items, a generator's state."""
        kind = self.kind(obj)
        if kind == "array":
            return obj.tobytes()
        if kind == "list":
            return [id(v) for v in obj]
        if kind in ("dict", "ns"):
            return [(k, id(v)) for k, v in (obj if kind == "dict" else vars(obj)).items()]
        if kind == "rng":
            return obj.bit_generator.state
        return None

    def updates(self, roots, since: int) -> list:
        """[number, new contents] of each object reachable from ``roots``, numbered before
        ``since`` (the mark before this message's values) and changed since both sides last
        knew it; the new contents are encoded (numbering new objects) in the order listed."""
        out, known = [], {}
        for obj in self.reachable(roots):
            i, now = self.index[id(obj)], self.state(obj)
            if i >= since or id(obj) in self.view_owner or now == self.snapshots.get(id(obj)):
                continue
            known[id(obj)] = now
            kind = self.kind(obj)
            if kind == "array":
                out.append([i, base64.b64encode(now).decode()])
            elif kind == "list":
                out.append([i, [self.encode(v) for v in obj]])
            elif kind == "dict":
                out.append([i, [[self.encode(k), self.encode(v)] for k, v in obj.items()]])
            elif kind == "ns":
                out.append([i, [[k, self.encode(v)] for k, v in vars(obj).items()]])
            elif kind == "rng":
                out.append([i, now])
        self.snapshots.update(known)      # once all of it could be encoded
        return out

    def apply(self, updates) -> None:
        """Bring the objects listed by the other side's ``updates`` to their new contents,
        in place (an array keeps its memory, a dict stays the same dict)."""
        try:
            for i, new in updates:
                obj = self.get(i)
                self.change(obj, self.kind(obj), new)
                self.remember(obj)
        except WireError:
            raise
        except Exception as err:  # noqa: BLE001  malformed contents
            raise WireError(f"malformed updates ({type(err).__name__}: {err})") from None

    def change(self, obj, kind, new) -> None:
        if kind == "array":
            if obj.flags.writeable:
                obj[...] = self.numbers(obj.dtype.str, new, list(obj.shape))
        elif kind == "list":
            obj[:] = [self.decode(v) for v in new]
        elif kind in ("dict", "ns"):
            items = [(self.decode(k), self.decode(v)) for k, v in new]
            held = obj if kind == "dict" else vars(obj)
            held.clear()
            held.update(items if kind == "dict" else [(str(k), v) for k, v in items])
        elif kind == "rng":
            obj.bit_generator.state = new
        else:
            raise WireError("new contents for an object that is not data")

    # --- messages --------------------------------------------------------------
    def pack(self, roots, op: str, **values) -> dict:
        """The message ``op`` carrying ``values`` and the changes to what is reachable from
        ``roots`` (the call's arguments) and from the values; NotPlainData if a value cannot
        cross (then nothing of it is numbered)."""
        mark = self.mark()
        try:
            message = {key: self.encode(value) for key, value in values.items()}
            message["updates"] = self.updates((roots, tuple(values.values())), mark)
        except NotPlainData:
            self.rollback(mark)
            raise
        message["op"] = op
        return message

    def unpack(self, message: dict, *keys) -> list:
        """The values ``keys`` of a message, after applying its changes."""
        try:
            values = [self.decode(message[key]) for key in keys]
        except KeyError as err:
            raise WireError(f"a {message['op']!r} message without {err}") from None
        self.apply(message.get("updates", []))
        return values


# --- exceptions ----------------------------------------------------------------

def error_node(err: BaseException, skip=()) -> dict:
    """An exception as data: its type's name, its arguments (or its message) and where it
    was raised (file name, line), the innermost frame outside the files in ``skip``."""
    args = list(err.args) if all(type(a) in NATIVE for a in err.args) else [str(err)]
    where = getattr(err, "raised_at", None)
    if where is None:
        frames = [f for f in traceback.extract_tb(err.__traceback__)
                  if os.path.basename(f.filename) not in skip]
        where = [os.path.basename(frames[-1].filename), frames[-1].lineno] if frames else None
    return {"type": type(err).__name__, "args": args, "where": where}


def rebuild(node) -> Exception:
    """The exception an ``error_node`` describes: the built-in type of that name, else a new
    Exception subclass with the name; ``raised_at`` says where it was raised."""
    try:
        name, args, where = str(node["type"]), list(node["args"]), node["where"]
    except (KeyError, TypeError) as err:
        raise WireError(f"a malformed error ({err})") from None
    cls = getattr(builtins, name, None)
    if not (isinstance(cls, type) and issubclass(cls, Exception)):
        cls = type(name, (Exception,), {})
    try:
        err = cls(*args)
    except Exception:  # noqa: BLE001  a built-in type that wants other arguments
        err = type(name, (Exception,), {})(*map(str, args))
    err.raised_at = (str(where[0]), int(where[1])) if where else None
    return err
