"""Trials on a reused client are bitwise the trials of a fresh one; the reused client
is the thread's own, never id 0, fresh when nested, and goes with its thread."""

import gc
import threading

import numpy as np

from surrogate._pybullet import pybullet as p
from surrogate.sim import SimConfig, clients, validate_trial
from surrogate.sim.stepper import run_trial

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
    client, token = clients.acquire()
    try:
        assert client != 0 and p.isConnected(physicsClientId=client)
    finally:
        clients.release(client, token)


def test_a_nested_acquire_gets_a_fresh_client_and_gives_it_back():
    outer, token = clients.acquire()
    try:
        inner, inner_token = clients.acquire()
        assert inner != outer and inner_token is None
        clients.release(inner, inner_token)
        assert not p.isConnected(physicsClientId=inner)
    finally:
        clients.release(outer, token)
    again, token = clients.acquire()
    clients.release(again, token)
    assert again == outer


def test_each_thread_has_its_own_client_and_it_goes_with_the_thread():
    seen, both = {}, threading.Barrier(2)

    def grab(name):
        client, token = clients.acquire()
        clients.release(client, token)
        seen[name] = client
        both.wait()  # both threads hold their clients at once

    threads = [threading.Thread(target=grab, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    here, token = clients.acquire()
    clients.release(here, token)
    assert len({seen[0], seen[1], here}) == 3
    gc.collect()
    assert not any(p.isConnected(physicsClientId=seen[k]) for k in (0, 1))


def test_a_trial_that_raises_drops_the_client():
    client, token = clients.acquire()
    clients.release(client, token, failed=True)
    assert not p.isConnected(physicsClientId=client)
    again, token = clients.acquire()
    clients.release(again, token)
    assert p.isConnected(physicsClientId=again)
