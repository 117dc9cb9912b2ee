"""Ctrl-C is an interrupt, whichever code it lands in.

CasADi checks for Ctrl-C inside its solvers and, when it sees one, *returns*: IPOPT reports
``NonIpopt_Exception_Thrown`` (or ``User_Requested_Stop``), sqpmethod a failed QP, a Function
under construction raises a ``RuntimeError`` — the KeyboardInterrupt Python raised in its
signal handler is consumed. A run that carried on would store the interrupted solve as a
failed step and report it in its verdict.

So every SIGINT is *counted* here (a handler that counts, then does what the handler before it
did — Python's default raises KeyboardInterrupt, which is also what makes CasADi stop the
solve at once), and the places where work is finished compare the count before and after:

* :func:`check` (``n0 = since(); …; check(n0)``): raises KeyboardInterrupt when a SIGINT arrived
  since ``n0`` (inside a run: since the run began) — called where every solver's solve returns (:func:`workbench.core.solvers.solve`
  and the prepared solvers), so an interrupted solve never becomes a result;
* :func:`interruptible` (a context manager and a decorator): the same around a block, which also
  turns any exception raised after a SIGINT (CasADi's ``RuntimeError``) into the KeyboardInterrupt
  it stands for — around every run the API starts, so nothing computed after a swallowed
  interrupt is saved.

The handler is installed when this module is imported in the main thread (and again by every
:func:`interruptible` block), in place of Python's default handler only — it does what that one
does, and counts; a worker process that ignores SIGINT stays so, a caller's own handler is left
alone. Code that installs its own handler for a while calls :func:`note` from it.
"""
from __future__ import annotations

import functools
import signal
import threading
from contextlib import contextmanager
from typing import Any, Callable, Iterator, TypeVar

__all__ = ["count", "since", "note", "check", "interruptible", "install", "INTERRUPTED"]

INTERRUPTED = "interrupted: nothing of the interrupted step was stored"
_state: dict[str, Any] = {"count": 0, "depth": 0, "start": 0}
F = TypeVar("F", bound=Callable[..., Any])


def count() -> int:
    """SIGINTs received so far in this process."""
    return _state["count"]


def since() -> int:
    """The count a finished step compares with: where the outermost :func:`interruptible` block
    began (a Ctrl-C swallowed anywhere in the run stops it at the next solve), else ``count()``."""
    return _state["start"] if _state["depth"] else _state["count"]


def note() -> None:
    """Count a SIGINT received by another handler (one installed for a while over this one)."""
    _state["count"] += 1


def check(since: int) -> None:
    """Raise KeyboardInterrupt if a SIGINT arrived after ``count()`` returned ``since``."""
    if _state["count"] != since:
        raise KeyboardInterrupt(INTERRUPTED)


def _handler(signum: int, frame: Any) -> None:  # noqa: ARG001
    _state["count"] += 1
    raise KeyboardInterrupt  # what Python's default handler does (and what makes CasADi stop the solve)


def install() -> bool:
    """Install the counting SIGINT handler in place of Python's default one (main thread only;
    any other handler — SIG_IGN in a worker, a handler of the caller's — is left alone). True if
    it is in place."""
    current = signal.getsignal(signal.SIGINT)
    if current is _handler:
        return True
    if current is not signal.default_int_handler or threading.current_thread() is not threading.main_thread():
        return False
    signal.signal(signal.SIGINT, _handler)
    return True


@contextmanager
def _block() -> Iterator[None]:
    install()
    n0 = _state["count"]
    if not _state["depth"]:
        _state["start"] = n0
    _state["depth"] += 1
    try:
        yield
    except KeyboardInterrupt:
        raise
    except BaseException as exc:
        if _state["count"] != n0:  # CasADi's RuntimeError (or any failure) caused by the interrupt
            raise KeyboardInterrupt(INTERRUPTED) from exc
        raise
    finally:
        _state["depth"] -= 1
    if _state["count"] != n0:
        raise KeyboardInterrupt(INTERRUPTED)


def interruptible(fn: F | None = None) -> Any:
    """``with interruptible(): …`` or ``@interruptible``: a SIGINT during the block ends it as a
    KeyboardInterrupt, whatever the code it landed in did with it (see the module docstring)."""
    if fn is None:
        return _block()

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with _block():
            return fn(*args, **kwargs)
    return wrapper


install()
