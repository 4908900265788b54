"""The grader's side of the wire: a student's file in a process of its own.

``StudentProcess(path, timeout, protected)`` starts student_process.py on the
file; ``function(name)`` is a callable whose calls cross the wire (wire.py)
and come back as plain data, so the shipped check runs here, in the grader's
process, on the student's functions as if they were local. An object the
check passes that is not data (a network, a callback) stays here: the
student's side gets a handle and its calls are served here, one message at a
time. A timer kills the process after ``timeout`` seconds; then, or when the
process ends, the call raises TimedOut or ProcessEnded (BaseExceptions: no
check can take them for a student's mistake).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
from collections import deque
from pathlib import Path

from wire import (NotPlainData, Session, WireError, error_node, exact_kind_of, rebuild,
                  receive, send)

RUNNER = Path(__file__).resolve().parent / "student_process.py"


class TimedOut(BaseException):
    """The student's process ran longer than the timeout and was stopped."""


class ProcessEnded(BaseException):
    """The student's process ended while the grader waited for it."""


class GraderError(BaseException):
    """The check passes a value that cannot cross the wire: a defect of the grader."""


def no_handles(index, kind):
    raise WireError("the student's process sent an object, not data")


class StudentProcess:
    def __init__(self, path: Path, timeout: float, protected: list):
        path = Path(path).resolve()
        from_grader, to_student = os.pipe()
        from_student, to_grader = os.pipe()
        self.process = subprocess.Popen(
            [sys.executable, "-E", "-s", "-B", str(RUNNER), str(path), str(from_grader),
             str(to_grader), *map(str, protected)],
            pass_fds=(from_grader, to_grader), cwd=path.parent, stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        os.close(from_grader)
        os.close(to_grader)
        self.outgoing, self.incoming = os.fdopen(to_student, "wb"), os.fdopen(from_student, "rb")
        self.stderr = deque(maxlen=5)           # the last lines, for a process that dies
        threading.Thread(target=self.stderr.extend, args=(self.process.stderr,),
                         daemon=True).start()
        self.timeout, self.timed_out, self.blocked = timeout, False, []
        # one session for the process's life: what crossed in one call is the same object in
        # the next (a buffer an answer returns twice arrives as the same array, changed)
        self.handles = set()
        self.session = Session(exact_kind_of, self.handle, no_handles)
        self.timer = threading.Timer(timeout, self.stop_for_time)
        self.timer.daemon = True
        self.timer.start()
        self.stage = "while its file was imported"
        try:
            first = self.receive()
            self.import_error = rebuild(first["error"]) if first["op"] == "import_error" else None
            defines = first.get("defines", [])
            if not isinstance(defines, list):
                raise WireError("a 'ready' message without a list of functions")
            self.defines = {str(name) for name in defines}
        except BaseException:
            self.close()
            raise
        self.stage = "during the check"

    # --- the process -----------------------------------------------------------
    def stop_for_time(self) -> None:
        self.timed_out = True
        self.kill()

    def kill(self) -> None:
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def close(self) -> None:
        self.timer.cancel()
        for stream in (self.outgoing, self.incoming):
            try:
                stream.close()
            except OSError:
                pass
        self.kill()
        self.process.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def ended(self) -> BaseException:
        if self.timed_out:
            return TimedOut()
        code = self.process.wait()
        last = [line.decode(errors="replace").strip() for line in self.stderr if line.strip()]
        return ProcessEnded(f"{self.stage} (exit code {code}"
                            + (f"; its last line on stderr {last[-1]!r})" if last else ")"))

    def send(self, message: dict) -> None:
        try:
            send(self.outgoing, message)
        except (BrokenPipeError, ValueError):      # ValueError: the pipe was closed here
            raise self.ended() from None

    def receive(self) -> dict:
        """The next message, after noting any the audit hook sent (``blocked``)."""
        while True:
            try:
                message = receive(self.incoming)
            except (EOFError, ValueError, OSError):
                raise self.ended() from None
            if message["op"] != "blocked":
                return message
            self.blocked.append(str(message.get("what")))

    # --- calls -----------------------------------------------------------------
    def function(self, name: str):
        def remote(*args, **kwargs):
            return self.call(name, args, kwargs)
        remote.__name__ = name
        return remote

    def handle(self, session: Session, value) -> dict:
        """The node of one of the check's objects that is not data: a handle, its number."""
        self.handles.add(id(value))
        return {"t": "handle", "i": session.register(value), "type": type(value).__name__}

    def call(self, name: str, args: tuple, kwargs: dict):
        """Call the student's function ``name``: send the arguments, serve what it asks of
        the check's objects, and return its value or raise its exception."""
        # data on the grader's side is of the very types (a subclass stays here, a handle)
        session, handles, roots = self.session, self.handles, (args, kwargs)
        try:
            self.send(session.pack(roots, "call", name=name, args=args, kwargs=kwargs))
        except NotPlainData as err:
            raise GraderError(f"the check passes {err}") from None
        while True:
            message = self.receive()
            if message["op"] == "return":
                return session.unpack(message, "value")[0]
            if message["op"] == "raise":
                session.unpack(message)
                raise rebuild(message["error"])
            if message["op"] != "ask":
                raise WireError(f"an unexpected message {message['op']!r}")
            self.send(self.serve(session, roots, handles, message))

    @staticmethod
    def serve(session: Session, roots, handles: set, message: dict) -> dict:
        """Use one of the check's objects as the student's side asks: call it, read a public
        attribute, its length or an item; the reply, or the exception it raised."""
        target = session.get(message.get("i"))
        if id(target) not in handles:
            raise WireError("asked to use an object that is data, not one of the check's")
        args, kwargs = session.unpack(message, "args", "kwargs")
        how = message.get("how")
        try:
            if how == "call":
                value = target(*args, **kwargs)
            elif how == "getattr" and len(args) == 1 and isinstance(args[0], str) \
                    and not args[0].startswith("_"):
                value = getattr(target, args[0])
            elif how == "len":
                value = len(target)
            elif how == "getitem" and len(args) == 1:
                value = target[args[0]]
            else:
                raise WireError(f"asked {how!r} of the check's object")
        except WireError:
            raise
        except Exception as err:  # noqa: BLE001  the check's object raised: the answer sees it
            updates = session.updates(roots, session.mark())
            return {"op": "raise", "error": error_node(err), "updates": updates}
        try:
            return session.pack(roots, "reply", value=value)
        except NotPlainData as err:
            raise GraderError(f"the check's {type(target).__name__} returns {err}") from None
