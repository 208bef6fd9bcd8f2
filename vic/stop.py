"""Stopping a run by signal: SIGINT, SIGTERM and SIGHUP all stop it the same way.

`timeout`, CI cancellation, systemd, `docker stop`, batch schedulers and Dask's nanny send
SIGTERM, a closed terminal SIGHUP, Ctrl-C SIGINT. Inside `stop_on_signals()` the first of
them raises Stopped at once, unless a run's loop is under way (`request.deferred`): then the
loop sees `request.signum` at its next step boundary, so every step either is logged whole
or did not happen, and the log is finished. Later signals are ignored while the log is
being finished. vic-run then exits with 128 + the signal's number (130, 143, 129).

Outside those blocks vic-run stops at once (`stopping_at_once`), from its first import on
(`hold_early_signals`): every command ends with one line and 128 + N, and what it was
writing is removed by the writers' own clean-up (vic.outputs).
"""

from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Stopped(BaseException):
    """A signal stopped the run (a BaseException, as KeyboardInterrupt: no `except
    Exception` swallows it)."""

    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum


class StopRequest:
    def __init__(self):
        self.signum = 0  # the first stopping signal received, or 0
        self.deferred = False  # a loop polls `signum`: do not raise from the handler

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    def handle(self, signum, frame) -> None:
        if self.signum:
            return  # stopping already
        self.signum = signum
        if not self.deferred:
            raise Stopped(signum)


def stopped_within(exc: BaseException) -> Stopped | None:
    """The Stopped that `exc` was raised from, if any: a signal handler's exception raised
    inside a C extension's callback (CasADi's DM -> numpy) comes out as that extension's
    own error (SystemError) with the Stopped as its cause."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Stopped):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


_held: list[int] = []  # a signal received before stopping_at_once() began


def _hold(signum, frame) -> None:
    if not _held:
        _held.append(signum)


def _raise(signum, frame) -> None:
    raise Stopped(signum)


def hold_early_signals() -> None:
    """Keep a stopping signal received from now on, for stopping_at_once() to raise (the
    command line's imports cannot be interrupted cleanly)."""
    if threading.current_thread() is threading.main_thread():
        for s in SIGNALS:
            signal.signal(s, _hold)


def ignore_signals() -> None:
    """Ignore the stopping signals from now on (a process about to exit)."""
    if threading.current_thread() is threading.main_thread():
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)


@contextlib.contextmanager
def stopping_at_once():
    """A stopping signal raises Stopped at once (a signal held since hold_early_signals():
    on entry); the handlers before are restored on the way out."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in SIGNALS}
    try:
        if _held:
            raise Stopped(_held.pop())
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def stop_on_signals():
    """Handle SIGINT, SIGTERM and SIGHUP as a request to stop (main thread only; elsewhere
    the request is never set). Yields the StopRequest."""
    request = StopRequest()
    if threading.current_thread() is not threading.main_thread():
        yield request
        return
    previous = {s: signal.signal(s, request.handle) for s in SIGNALS}
    try:
        yield request
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
