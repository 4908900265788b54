"""The student's side of grading: import one student's file and answer calls of its functions.

Started by grade.py as ``python -E -s -B student_process.py FILE IN OUT PROTECTED...``:
it reads calls from the pipe IN and writes the answers to the pipe OUT, in the
format of wire.py. Nothing here decides a verdict: the grader's process holds
the check and the reference, and compares. What this process prints, and its
exit code, are not read.

Before the student's file is imported, an audit hook (PEP 578; a hook cannot
be removed) refuses to open any file under the PROTECTED folders (the shipped
checks, the lecturer's solutions, the hidden cases) and to start programs,
and tells the grader that it was tried. This keeps an answer from calling the
reference through Python's files and imports; it is not a sandbox.
"""

import importlib.util
import json
import os
import sys

# sys.path[0] is this folder (wire.py, checking.py); then the project root (mini_drlcma)
sys.path.insert(1, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from wire import (NotPlainData, Session, WireError, error_node, kind_of,  # noqa: E402
                  rebuild, receive, send)

OWN_FILES = ("student_process.py", "wire.py")   # left out of the frame a FAIL line names
STARTS_A_PROGRAM = ("subprocess.Popen", "os.system", "os.exec", "os.posix_spawn", "os.spawn",
                    "os.fork", "os.forkpty", "ctypes.dlopen")


class Link:
    """The pipes to the grader, the session (one for the process's life: what crossed in an
    earlier call is known by its number) and the roots of the call being answered."""

    def __init__(self, incoming, outgoing):
        self.incoming, self.outgoing = incoming, outgoing
        self.session = Session(kind_of, not_data, lambda i, kind: Handle(self, i, kind))
        self.roots = None

    def ask(self, index: int, how: str, *args, **kwargs):
        """Ask the grader to use its object ``index``: call it, read an attribute, ..."""
        message = self.session.pack(self.roots, "ask", i=index, how=how, args=args,
                                    kwargs=kwargs)
        send(self.outgoing, message)
        reply = receive(self.incoming)
        if reply["op"] == "raise":
            self.session.unpack(reply)
            raise rebuild(reply["error"])
        return self.session.unpack(reply, "value")[0]


class Handle:
    """The stand-in for one of the grader's objects (a network, a callback): calling it,
    reading a public attribute, ``len`` and indexing are answered by the grader."""

    def __init__(self, link: Link, index: int, kind: str):
        object.__setattr__(self, "_link", link)
        object.__setattr__(self, "_index", index)
        object.__setattr__(self, "_kind", kind)

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(f"'{self._kind}' object has no attribute '{name}'")
        return self._link.ask(self._index, "getattr", name)

    def __call__(self, *args, **kwargs):
        return self._link.ask(self._index, "call", *args, **kwargs)

    def __len__(self):
        return self._link.ask(self._index, "len")

    def __getitem__(self, key):
        return self._link.ask(self._index, "getitem", key)

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def __repr__(self):
        return f"<the check's {self._kind}>"


def not_data(session, value):
    raise NotPlainData(f"an object of type {type(value).__name__} (only arrays, numbers, "
                       "strings, lists, tuples, dicts and SimpleNamespace reach the check)")


def guard(protected: list, report) -> None:
    """Refuse (and report) opening files under ``protected`` and starting programs."""
    folders = [os.path.realpath(p) + os.sep for p in protected]

    def hook(event, args):
        if event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
            path = os.path.realpath(os.fsdecode(args[0]))
            if any((path + os.sep).startswith(folder) for folder in folders):
                report(f"opened {path}")
                raise PermissionError(f"the grader does not let an answer read {path}")
        elif event in STARTS_A_PROGRAM:
            report(f"started a program ({event})")
            raise PermissionError("the grader does not let an answer start programs")
    sys.addaudithook(hook)


def answer(link: Link, functions: dict, message: dict) -> dict:
    """Call the student's function a ``call`` message names; the message to send back."""
    args, kwargs = link.session.unpack(message, "args", "kwargs")
    link.roots = (args, kwargs)
    function = functions.get(message.get("name"))
    try:
        if function is None:
            raise NameError(f"the file defines no function {message.get('name')}")
        value = function(*args, **kwargs)
        return link.session.pack(link.roots, "return", value=value)
    except BaseException as err:  # noqa: BLE001  whatever the answer raises, SystemExit too
        try:
            updates = link.session.updates(link.roots, link.session.mark())
        except NotPlainData:
            updates = []
        return {"op": "raise", "error": error_node(err, OWN_FILES), "updates": updates}


def serve(path: str, incoming, outgoing) -> None:
    link = Link(incoming, outgoing)
    sys.path.append(os.path.dirname(os.path.abspath(path)))   # the student's own helpers, last
    try:
        spec = importlib.util.spec_from_file_location("student_answer", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except BaseException as err:  # noqa: BLE001  a syntax error, an exit at import, anything
        send(outgoing, {"op": "import_error", "error": error_node(err, OWN_FILES)})
        return
    functions = {name: value for name, value in vars(module).items() if callable(value)}
    send(outgoing, {"op": "ready", "defines": sorted(functions)})
    while True:
        try:
            message = receive(incoming)
        except EOFError:
            return
        if message["op"] == "call":
            send(outgoing, answer(link, functions, message))


def main() -> None:
    path, incoming, outgoing, *protected = sys.argv[1:]
    incoming, outgoing = os.fdopen(int(incoming), "rb"), os.fdopen(int(outgoing), "wb")
    fd = outgoing.fileno()

    def report(what):          # straight to the pipe: the answer cannot catch it first
        os.write(fd, (json.dumps({"op": "blocked", "what": what}) + "\n").encode())
    guard(protected, report)
    try:
        serve(path, incoming, outgoing)
    except (WireError, BrokenPipeError):
        pass


if __name__ == "__main__":
    main()
