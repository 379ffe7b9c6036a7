"""Trials on a reused client are bitwise the trials of a fresh one."""

import threading

import numpy as np

from surrogate._pybullet import pybullet as p
from surrogate.sim import SimConfig, validate_trial
from surrogate.sim.stepper import _thread_client, run_trial

WR = 0.0745
CASES = ((0.5, 9.0, 1.6, None), (1.0, 12.0, 3.2, None), (0.8, 15.0, 6.4, 0.9),
         (0.25, 6.0, 0.4, None))


def _fresh(trial, cfg):
    client = p.connect(p.DIRECT)
    try:
        return run_trial(trial, cfg, client=client)
    finally:
        p.disconnect(physicsClientId=client)


def test_reused_client_gives_the_fresh_clients_trajectories():
    cfg = SimConfig()
    trials = [validate_trial(h * WR, v, c, tau, cfg) for h, v, c, tau in CASES]
    fresh = [_fresh(t, cfg) for t in trials]
    for _ in range(2):  # twice through, in order, on the one client
        reused = [run_trial(t, cfg) for t in trials]
        for a, b in zip(fresh, reused, strict=True):
            assert np.array_equal(a.data, b.data)
            assert a.events == b.events and a.status == b.status
    assert p.isConnected(physicsClientId=_thread_client())


def test_each_thread_has_its_own_client():
    seen = {}

    def grab(name):
        seen[name] = _thread_client()

    threads = [threading.Thread(target=grab, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    here = _thread_client()
    assert len({seen[0], seen[1], here}) == 3
    assert _thread_client() == here
    for k in (0, 1):  # the threads are gone: their clients with them
        p.disconnect(physicsClientId=seen[k])
