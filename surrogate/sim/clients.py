"""The DIRECT client a thread's trials reuse.

A connection costs 5-10 ms, a tenth of a short trial; every trial resets its
client (``resetSimulation``), so a trial on a reused client is bitwise the trial
on a fresh one. :func:`acquire` gives the thread's client, or a fresh one when the
thread's is already running a trial (a trial that simulates inside another);
:func:`release` gives it back. The client is never id 0, pybullet's default
``physicsClientId``: a user's own ``p.connect()`` still gets 0 and calls without
an id still reach the user's world. It is checked before each use (connected, in
this process, and, where the C API is known, still the same C handle: a user who
disconnected it and connected a world of their own under the same id gets
theirs left alone), dropped after a trial that raised, and disconnected with its
thread.
"""

from __future__ import annotations

import os
import threading

from surrogate._pybullet import pybullet as p
from surrogate.sim import _b3

__all__ = ["acquire", "release"]

_LOCAL = threading.local()


class _Client:
    """A DIRECT client of this thread and process, disconnected with its thread."""

    __slots__ = ("id", "pid", "handle", "busy")

    def __init__(self):
        first = p.connect(p.DIRECT)
        if first == 0:  # leave id 0 to the user
            self.id = p.connect(p.DIRECT)
            p.disconnect(physicsClientId=first)
        else:
            self.id = first
        self.pid = os.getpid()
        self.handle = _b3.client_handle(self.id)
        self.busy = False

    def alive(self) -> bool:
        if self.pid != os.getpid() or not p.isConnected(physicsClientId=self.id):
            return False
        handle = _b3.client_handle(self.id)  # 0 until the C API has been located
        if self.handle == 0:
            self.handle = handle
        return handle == self.handle

    def close(self) -> None:
        if self.alive():
            try:
                p.disconnect(physicsClientId=self.id)
            except p.error:
                pass

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may be gone
            pass


def acquire() -> tuple[int, object]:
    """``(client id, token)``: the thread's client, or a fresh one while it is busy."""
    own = getattr(_LOCAL, "client", None)
    if own is None or not own.alive():
        own = _LOCAL.client = _Client()
    if own.busy:
        return p.connect(p.DIRECT), None
    own.busy = True
    return own.id, own


def release(client: int, token, failed: bool = False) -> None:
    """Give back what :func:`acquire` gave; after a trial that raised the thread's client
    is dropped (the next trial connects afresh)."""
    if token is None:
        p.disconnect(physicsClientId=client)
        return
    token.busy = False
    if failed:
        token.close()
        if getattr(_LOCAL, "client", None) is token:
            _LOCAL.client = None
