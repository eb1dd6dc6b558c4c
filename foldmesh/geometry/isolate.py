"""Run a native call (Triangle) in a forked child, so that a crash inside it cannot take the caller down.

Triangle segfaults on some inputs that pass every check foldmesh can afford
(it also calls ``exit()`` on internal errors).  :func:`run_isolated` forks the
process (copy-on-write, a few milliseconds even for a large process), runs
the call in the child, and sends the result back through a pipe; a child
that dies by a signal or exits without an answer becomes the caller's
:class:`~foldmesh.errors.FoldmeshError`.  Where ``os.fork`` does not exist
(Windows), or with ``FOLDMESH_ISOLATE=0``, the call runs in the process
itself, after the same input validation.
"""

from __future__ import annotations

import faulthandler
import os
import pickle
import signal
from collections.abc import Callable

from foldmesh.errors import FoldmeshError

__all__ = ["run_isolated", "isolation_available"]

#: Exit code of a child whose call raised a Python exception (its message is sent back).
_RAISED = 3


def isolation_available() -> bool:
    """Whether native calls run in a forked child (POSIX, and not disabled with ``FOLDMESH_ISOLATE=0``)."""
    return hasattr(os, "fork") and os.environ.get("FOLDMESH_ISOLATE", "1") != "0"


def run_isolated(func: Callable, *args, fail: Callable[[str], Exception], **kwargs):
    """``func(*args, **kwargs)`` computed in a forked child; its (picklable) return value.

    Parameters
    ----------
    func : callable
    fail : callable
        ``fail(what_happened) -> Exception``: the error raised when the child
        dies by a signal, exits without an answer or raises; the text says
        which (e.g. ``"crashed with signal SIGSEGV"``).

    Raises
    ------
    Exception
        What ``fail`` returns.
    """
    if not isolation_available():
        return func(*args, **kwargs)
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: compute, answer, and leave without running the parent's exit handlers
        code = 0
        try:
            faulthandler.disable()  # a crash is reported by the parent, as one error; no dump from here
            os.close(read_end)
            try:
                payload = pickle.dumps((True, func(*args, **kwargs)), protocol=pickle.HIGHEST_PROTOCOL)
            except BaseException as exc:  # noqa: BLE001 - sent to the parent, which raises it (or `fail`)
                payload, code = _pickled_error(exc), _RAISED
            with os.fdopen(write_end, "wb") as pipe:
                pipe.write(payload)
        finally:
            os._exit(code)
    os.close(write_end)
    try:
        with os.fdopen(read_end, "rb") as pipe:
            payload = pipe.read()
        _, status = os.waitpid(pid, 0)
    except BaseException:
        # Interrupted (Ctrl-C) while the child works: do not leave it running.
        _kill(pid)
        raise
    if os.WIFSIGNALED(status):
        raise fail(f"crashed with signal {_signal_name(os.WTERMSIG(status))}")
    code = os.WEXITSTATUS(status)
    if code not in (0, _RAISED) or not payload:
        raise fail(f"exited with code {code} and no result")
    ok, value = pickle.loads(payload)
    if ok:
        return value
    if isinstance(value, FoldmeshError):
        raise value  # the call's own error (e.g. an InputError of a reader), as if it had run here
    raise fail(f"failed ({value})")


def _pickled_error(exc: BaseException) -> bytes:
    """A FoldmeshError itself (the parent re-raises it), anything else as its text."""
    if isinstance(exc, FoldmeshError):
        try:
            return pickle.dumps((False, exc))
        except Exception:  # noqa: BLE001 - an unpicklable error travels as text
            pass
    return pickle.dumps((False, f"{type(exc).__name__}: {exc}"))


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass


def _signal_name(number: int) -> str:
    try:
        return signal.Signals(number).name
    except ValueError:
        return str(number)
